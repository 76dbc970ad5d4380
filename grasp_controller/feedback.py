"""What the controller reads from the hand (pure Python): each digit's contact force
on the object and the object's speed, from the hand's contacts and the object's poses."""
from __future__ import annotations

import math

import numpy as np

from emg_hand_sim.hand.model import DIGITS, HandModel


def digit_object_forces(hand: HandModel, contacts) -> dict:
    """Each digit's normal contact force [N] on the object: the contacts (body_a, body_b,
    normal force) of a segment the digit moves (not the palm) with a body that is not the
    hand's own; non-finite forces are left out."""
    force = {d: 0.0 for d in DIGITS}
    for body_a, body_b, normal_force in contacts:
        if not math.isfinite(normal_force):
            continue
        for body, other in ((body_a, body_b), (body_b, body_a)):
            d = hand.digit_moving(body)
            if d is not None and other not in hand.segments:
                force[d] += normal_force
    return force


class ObjectSpeed:
    """The object's speed [m/s] from successive stamped positions."""

    def __init__(self):
        self.speed = None
        self._last = None

    def update(self, t: float, position) -> float | None:
        """Take the position [m] at time t [s]; the speed since the previous one (None
        before a second position, kept when the time does not advance)."""
        pos = np.asarray(position, float)
        if self._last is not None and t > self._last[0]:
            self.speed = float(np.linalg.norm(pos - self._last[1]) / (t - self._last[0]))
        self._last = (t, pos)
        return self.speed
