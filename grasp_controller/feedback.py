"""What the controller reads from the hand (pure Python): each digit's contact force
on the object and the object's speed, from the hand's contacts and the object's poses."""
from __future__ import annotations

import math

import numpy as np

from emg_hand_sim.hand.model import DIGITS, HandModel


#: [rad] how far beyond its range a measured joint angle may lie (the stops yield a little
#: under load); farther, the joint state is not the hand's.
RANGE_TOLERANCE = 0.1


def joint_state_fault(hand: HandModel, names, positions) -> str | None:
    """What is wrong with a joint state (positions [rad] by name), or None: a hand joint
    farther than :data:`RANGE_TOLERANCE` outside its range. Names the hand does not have
    are left to the caller."""
    known = set(hand.joint_names)
    for name, q in zip(names, positions):
        if name in known:
            jt = hand.joint(name)
            if not jt.lower - RANGE_TOLERANCE <= q <= jt.upper + RANGE_TOLERANCE:
                return (f"{name} at {q:g} rad, outside its range [{jt.lower:.3f}, "
                        f"{jt.upper:.3f}] rad")
    return None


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
