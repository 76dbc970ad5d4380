"""The forearm following commanded poses, as the hand simulator's node takes them from a
topic: a critically damped second-order system of natural frequency w (the arm's own
dynamics, which turn a stream of poses into a motion with a velocity and an acceleration
the hand's dynamics can take). Pure Python (numpy, scipy's rotations); no rclpy.

Its acceleration is a = w^2 (p* - p) + 2 w (v* - v) towards the commanded position p*,
and its angular acceleration the same on the rotation vector from its orientation to the
commanded one (in the world frame); each physics step integrates them semi-implicitly
(v += h a, p += h v), as the hand's joints are. Commanded poses that come stamped, as a
stream, give the commanded velocity v* (the difference of the last two over their stamps'
interval): the commanded pose moves on at v* until the next one comes, for at most
:data:`MAX_GAP`, so that the arm tracks a path without lagging behind it and stops where the
stream stops. Unstamped, or after a gap, v* is zero.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from emg_hand_sim.arm.minimum_jerk import BaseState

#: [m] a commanded position farther than this from the world's origin is rejected
MAX_REACH = 2.0
#: a commanded orientation's quaternion whose norm is outside this is rejected
QUATERNION_NORM = (0.5, 2.0)
#: [s] commanded poses further apart than this are not a stream: no commanded velocity;
#: and the commanded pose moves on at most this long after the last one
MAX_GAP = 0.1


def pose_fault(position, orientation) -> tuple[str, str] | None:
    """Why a commanded pose (position [m], orientation x, y, z, w) cannot be taken, as
    (its kind, what to say), or None."""
    if len(position) != 3 or len(orientation) != 4:
        return "shape", "a pose needs 3 coordinates and a 4-element quaternion"
    if not all(math.isfinite(x) for x in (*position, *orientation)):
        return "finite", "NaN or infinite value"
    if math.sqrt(sum(x * x for x in position)) > MAX_REACH:
        return "reach", f"position {list(position)} m farther than {MAX_REACH:g} m from the origin"
    norm = math.sqrt(sum(x * x for x in orientation))
    if not QUATERNION_NORM[0] <= norm <= QUATERNION_NORM[1]:
        return "rotation", f"quaternion of norm {norm:g}, not a rotation"
    return None


class BaseFollower:
    """The forearm at ``start`` (position, orientation) at rest, following the commanded
    pose with natural frequency ``frequency`` [Hz]."""

    def __init__(self, start, frequency: float):
        self.w = 2.0 * math.pi * float(frequency)
        self.p = np.array(start[0], float)
        self.r = Rotation.from_quat(start[1])
        self.v, self.spin = np.zeros(3), np.zeros(3)
        self.target_p, self.target_r = self.p.copy(), self.r
        self.target_v, self.target_spin = np.zeros(3), np.zeros(3)
        self.stamp, self.since = None, 0.0

    def command(self, position, orientation, stamp: float | None = None) -> None:
        """The pose to follow from now on (checked with :func:`pose_fault` first), stamped
        ``stamp`` [s] when it is one of a stream."""
        p, r = np.array(position, float), Rotation.from_quat(orientation)
        dt = None if stamp is None or self.stamp is None else stamp - self.stamp
        if dt is not None and 0.0 < dt <= MAX_GAP:
            self.target_v = (p - self.target_p) / dt
            self.target_spin = (r * self.target_r.inv()).as_rotvec() / dt
        else:
            self.target_v, self.target_spin = np.zeros(3), np.zeros(3)
        self.target_p, self.target_r, self.stamp, self.since = p, r, stamp, 0.0

    def step(self, h: float) -> BaseState:
        """The forearm's state for a physics step of ``h`` [s] (its pose and velocities
        at the step's start and its accelerations over it); then moves it on."""
        w, ahead = self.w, min(self.since, MAX_GAP)
        moving = self.since < MAX_GAP
        v_star = self.target_v if moving else np.zeros(3)
        spin_star = self.target_spin if moving else np.zeros(3)
        a = w * w * (self.target_p + ahead * self.target_v - self.p) + 2.0 * w * (v_star - self.v)
        target_r = Rotation.from_rotvec(ahead * self.target_spin) * self.target_r
        turn = (target_r * self.r.inv()).as_rotvec()
        alpha = w * w * turn + 2.0 * w * (spin_star - self.spin)
        state = BaseState(self.p.copy(), self.r.as_quat(), self.v.copy(), self.spin.copy(),
                          a, alpha)
        self.v += h * a
        self.p += h * self.v
        self.spin += h * alpha
        self.r = Rotation.from_rotvec(h * self.spin) * self.r
        self.since += h
        return state
