"""What the controller reads from the hand (pure Python): each digit's contact force
on the object and the object's speed, from the hand's contacts and the object's poses."""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from emg_hand_sim.hand.model import DIGITS, HandModel


#: [rad] how far beyond its range a measured joint angle may lie (the stops yield a little
#: under load); farther, the joint state is not the hand's.
RANGE_TOLERANCE = 0.1


#: [N] A contact force beyond this is not the hand's (its actuators cannot press that hard).
MAX_CONTACT_FORCE = 1000.0


def joint_state_fault(hand: HandModel, names, positions) -> str | None:
    """What is wrong with a joint state (positions [rad] by name), or None: a hand joint
    missing, or farther than :data:`RANGE_TOLERANCE` outside its range. Other names are
    left out."""
    known = set(hand.joint_names)
    missing = known - set(names)
    if missing:
        return f"joints {sorted(missing)} missing"
    for name, q in zip(names, positions):
        if name in known:
            jt = hand.joint(name)
            if not jt.lower - RANGE_TOLERANCE <= q <= jt.upper + RANGE_TOLERANCE:
                return (f"{name} at {q:g} rad, outside its range [{jt.lower:.3f}, "
                        f"{jt.upper:.3f}] rad")
    return None


def contacts_fault(forces) -> str | None:
    """What is wrong with a contacts message's normal forces [N], or None: one that is
    not finite, negative or beyond :data:`MAX_CONTACT_FORCE`."""
    bad = [f for f in forces if not 0.0 <= f <= MAX_CONTACT_FORCE]
    if bad:
        return f"normal force {bad[0]:g} N outside [0, {MAX_CONTACT_FORCE:g}] N"
    return None


def digit_object_forces(hand: HandModel, contacts) -> dict:
    """Each digit's normal contact force [N] on the object: the contacts (body_a, body_b,
    normal force) of a segment the digit moves (not the palm) with a body that is not the
    hand's own (the object or the table: a digit's sensor feels either); non-finite
    forces are left out."""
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
    """The object's speed [m/s] from successive stamped positions. A position or stamp
    that is not finite is rejected (counted in ``rejected``; nothing changes); a stamp
    before the last one starts afresh from it, so that one stamp far ahead holds the
    estimate up for one position only."""

    def __init__(self):
        self.speed = None
        self.rejected = 0
        self._last = None

    def update(self, t: float, position) -> float | None:
        """Take the position [m] at time t [s]; the speed since the previous one (None
        before a second position and after a stamp that went back, kept when the time
        does not advance or the input is rejected)."""
        pos = np.asarray(position, float)
        if not (math.isfinite(t) and np.isfinite(pos).all()):
            self.rejected += 1
            return self.speed
        if self._last is not None and t > self._last[0]:
            self.speed = float(np.linalg.norm(pos - self._last[1]) / (t - self._last[0]))
        elif self._last is not None and t < self._last[0]:
            self.speed = None
        self._last = (t, pos)
        return self.speed


class ForearmFrame:
    """The object's position in the forearm's frame, as the hand's own sensing sees it,
    from the two stamped streams a hand publishes together (the object's pose and the
    forearm's): each object position is paired with the forearm's pose of the same stamp,
    whichever comes first. Until a forearm pose has come at all the forearm is taken as
    mounted, at rest: the object's world position is its position against it."""

    #: [s] unpaired poses older than this behind the newest are dropped
    KEEP = 0.1

    def __init__(self):
        self.objects, self.forearms = {}, {}
        self.seen_forearm = False

    def object(self, t: float, position):
        """An object position [m] stamped ``t`` [s]; (t, its position in the forearm's
        frame) once paired, else None."""
        if not self.seen_forearm:
            return t, np.asarray(position, float)
        self.objects[t] = np.asarray(position, float)
        return self._pair(t)

    def forearm(self, t: float, position, orientation):
        """The forearm's pose (position [m], orientation x, y, z, w) stamped ``t`` [s];
        (t, the object's position in its frame) once paired, else None."""
        self.seen_forearm = True
        rotation = Rotation.from_quat(orientation).as_matrix()
        self.forearms[t] = (np.asarray(position, float), rotation)
        return self._pair(t)

    def _pair(self, t: float):
        paired = None
        if t in self.objects and t in self.forearms:
            (base, R), p = self.forearms.pop(t), self.objects.pop(t)
            paired = t, R.T @ (p - base)
        newest = max([t, *self.objects, *self.forearms])
        for d in (self.objects, self.forearms):
            for old in [s for s in d if s < newest - self.KEEP]:
                del d[old]
        return paired
