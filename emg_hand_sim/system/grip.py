"""Whether the hand grips the object, from its contacts (pure Python): the criterion that
the main job's summary and the tests call "held".

An object lying on the palm of an open hand is not held, though it stays where it is: the
hand is fixed palm up. It is gripped when it is pressed from two sides — by a digit and by
another digit or the palm — with digits pressing hard enough that friction on both sides
could carry its weight: a total normal force of the digits of at least m g / (2 mu).
"""
from __future__ import annotations

from emg_hand_sim.simulator.simulation import GRAVITY

OBJECT = "object"          # the object's body name in the hand's contacts
PALM = "palm"              # what a segment no digit moves belongs to


def grip_force_needed(mass: float, friction: float) -> float:
    """The digits' total normal force [N] whose friction on two sides carries ``mass``
    [kg] at the friction coefficient ``friction``: m g / (2 mu)."""
    return mass * GRAVITY / (2.0 * friction)


def digits_force(contacts, model) -> float:
    """The normal force [N] the digits press the object with, in one contacts message's
    ``(body_a, body_b, normal_force)`` triples: the segments a digit's flexion moves, not
    the palm's (which only supports it). ``model`` names the digit moving each segment."""
    return sum(f for a, b, f in contacts
               if b == OBJECT and f > 0.0 and model.digit_moving(a) is not None)


def gripping(contacts, model, force_needed: float) -> bool:
    """Whether one contacts message's ``(body_a, body_b, normal_force)`` triples grip the
    object: two parts of the hand touch it, one at least a digit, and the digits press it
    with ``force_needed`` [N] or more. ``model`` names the digit moving each segment."""
    parts, digits_force = set(), 0.0
    for body_a, body_b, force in contacts:
        if body_b != OBJECT or not force > 0.0:
            continue
        digit = model.digit_moving(body_a)
        parts.add(digit or PALM)
        if digit is not None:
            digits_force += force
    return len(parts) >= 2 and parts != {PALM} and digits_force >= force_needed


def gripped_fraction(messages, model, force_needed: float) -> float:
    """The fraction of contacts messages (each an iterable of triples) that grip the
    object; 0 for none."""
    flags = [gripping(m, model, force_needed) for m in messages]
    return sum(flags) / len(flags) if flags else 0.0
