"""The arm's movements as human reaches make them: minimum-jerk segments (Flash and Hogan,
J. Neurosci. 5(7), 1985), each from one pose of the forearm to the next, at rest at both
ends. Pure Python (numpy, scipy's rotations); no rclpy.

A segment of duration T moves along the straight line to its end with the fifth-order
profile s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = t / T, whose speed peaks at mid-way at
1.875 D / T for a distance D; the forearm turns about the one axis that takes its start
orientation to its end one, by the same profile, so that its angular velocity and
acceleration lie along that axis.

A movement can be stopped short (:meth:`ArmPath.stop`, the user who sees the object touch
the table): from its state then, the position comes to rest on the quintic that meets that
position, velocity and acceleration and ends at rest (the minimum-jerk movement between
those boundary conditions); the orientation is held as it is then.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial.transform import Rotation

#: The minimum-jerk profile's peak speed over its mean speed (ds/dtau at tau = 1/2).
PEAK_OVER_MEAN_SPEED = 1.875


class BaseState(NamedTuple):
    """The forearm's state in the world, in the order
    :meth:`~emg_hand_sim.simulator.simulation.HandSimulation.set_base` takes it."""

    position: np.ndarray              # (3,) [m]
    orientation: np.ndarray           # (4,) x, y, z, w
    velocity: np.ndarray              # (3,) [m/s]
    angular_velocity: np.ndarray      # (3,) [rad/s]
    acceleration: np.ndarray          # (3,) [m/s^2]
    angular_acceleration: np.ndarray  # (3,) [rad/s^2]


def profile(tau: float) -> tuple[float, float, float]:
    """The minimum-jerk profile s and its derivatives ds/dtau, d2s/dtau2 at ``tau``
    (clipped to [0, 1]: at rest before and after)."""
    t = min(max(float(tau), 0.0), 1.0)
    return (t ** 3 * (10.0 - 15.0 * t + 6.0 * t * t),
            30.0 * t * t * (1.0 - t) ** 2,
            60.0 * t * (1.0 - t) * (1.0 - 2.0 * t))


def turned(q0: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """The orientation ``q0`` (x, y, z, w) turned by ``angle`` [rad] about the unit
    ``axis`` (world frame): the quaternion product q(axis, angle) q0."""
    if angle == 0.0:
        return q0.copy()
    (x, y, z), w = axis * np.sin(0.5 * angle), np.cos(0.5 * angle)
    bx, by, bz, bw = q0
    return np.array([w * bx + x * bw + y * bz - z * by, w * by + y * bw + z * bx - x * bz,
                     w * bz + z * bw + x * by - y * bx, w * bw - x * bx - y * by - z * bz])


def duration_for(distance: float, peak_speed: float) -> float:
    """The duration [s] of a minimum-jerk segment over ``distance`` [m] that peaks at
    ``peak_speed`` [m/s]."""
    if not peak_speed > 0.0:
        raise ValueError(f"peak_speed must be > 0 m/s, got {peak_speed}")
    return PEAK_OVER_MEAN_SPEED * float(distance) / float(peak_speed)


class Segment:
    """One minimum-jerk movement of the forearm from ``start`` to ``end`` (each a
    position [m] and an orientation (x, y, z, w)), from time ``t0`` [s] for ``duration``
    [s]."""

    def __init__(self, t0: float, duration: float, start, end):
        if not duration > 0.0:
            raise ValueError(f"a segment's duration must be > 0 s, got {duration}")
        self.t0, self.duration = float(t0), float(duration)
        self.cut = float("inf")         # the time it was stopped short at [s]
        self.p0, self.p1 = (np.asarray(p, float) for p in (start[0], end[0]))
        self.r0 = Rotation.from_quat(start[1])
        self.q0 = self.r0.as_quat()
        turn = (Rotation.from_quat(end[1]) * self.r0.inv()).as_rotvec()
        self.angle = float(np.linalg.norm(turn))
        self.axis = turn / self.angle if self.angle > 0.0 else np.zeros(3)

    @property
    def t1(self) -> float:
        """The time the segment ends [s] (or was stopped short at)."""
        return min(self.t0 + self.duration, self.cut)

    def state(self, t: float) -> BaseState:
        """The forearm's state at time ``t`` [s] (at rest at the start before ``t0``, at
        the end after :attr:`t1`)."""
        T = self.duration
        s, ds, dds = profile((t - self.t0) / T)
        line = self.p1 - self.p0
        orientation = turned(self.q0, self.axis, self.angle * s)
        return BaseState(self.p0 + s * line, orientation, line * ds / T,
                         self.axis * self.angle * ds / T, line * dds / T ** 2,
                         self.axis * self.angle * dds / T ** 2)


class Stop:
    """The forearm brought to rest from its ``state`` (a :class:`BaseState`) at ``t0``
    [s] within ``duration`` [s]: each coordinate on the quintic from its position,
    velocity and acceleration then to rest, the distance it travels being the one a
    linear fall of the speed to zero would take (half the speed times the duration);
    the orientation held."""

    def __init__(self, t0: float, duration: float, state: BaseState):
        if not duration > 0.0:
            raise ValueError(f"a stop's duration must be > 0 s, got {duration}")
        self.t0, self.duration, self.cut = float(t0), float(duration), float("inf")
        T = self.duration
        p, v, a = (np.asarray(x, float) for x in (state.position, state.velocity,
                                                  state.acceleration))
        self.p1 = p + 0.5 * v * T
        # p(tau T) = p + v T tau + a T^2 tau^2 / 2 + c3 tau^3 + c4 tau^4 + c5 tau^5
        rest = self.p1 - p - v * T - 0.5 * a * T * T
        A = np.array([[1.0, 1.0, 1.0], [3.0, 4.0, 5.0], [6.0, 12.0, 20.0]])
        b = np.stack([rest, -v * T - a * T * T, -a * T * T])
        self.c = np.vstack([p, v * T, 0.5 * a * T * T, np.linalg.solve(A, b)])
        self.r0 = Rotation.from_quat(state.orientation)
        self.q0 = self.r0.as_quat()
        self.axis, self.angle = np.zeros(3), 0.0

    @property
    def t1(self) -> float:
        """The time the forearm is at rest [s]."""
        return self.t0 + self.duration

    def state(self, t: float) -> BaseState:
        """The forearm's state at time ``t`` [s] (at rest after :attr:`t1`)."""
        T = self.duration
        tau = min(max((t - self.t0) / T, 0.0), 1.0)
        k = np.arange(6)
        pos = (tau ** k) @ self.c
        vel = (k[1:] * tau ** (k[1:] - 1)) @ self.c[1:] / T
        acc = (k[2:] * (k[2:] - 1) * tau ** (k[2:] - 2)) @ self.c[2:] / T ** 2
        zero = np.zeros(3)
        return BaseState(pos, self.q0.copy(), vel, zero, acc, zero)


class ArmPath:
    """The forearm's path: segments one after the other, at rest at a pose between
    them."""

    def __init__(self, start):
        self.segments: list[Segment] = []
        self._cursor = 0            # the segment the last state() found
        self.start = (np.asarray(start[0], float), np.asarray(start[1], float))

    @property
    def end(self):
        """Where the path ends (position, orientation)."""
        if not self.segments:
            return self.start
        last = self.segments[-1]
        return last.p1, (Rotation.from_rotvec(last.axis * last.angle) * last.r0).as_quat()

    @property
    def t_end(self) -> float:
        """The time the last segment ends [s] (0 for none)."""
        return self.segments[-1].t1 if self.segments else 0.0

    def move_to(self, t0: float, duration: float, end) -> Segment:
        """A segment from where the path ends to ``end``, from ``t0`` [s] (at least the
        end of the last) for ``duration`` [s]."""
        if t0 < self.t_end:
            raise ValueError(f"a segment starting at {t0} s overlaps the last, which ends "
                             f"at {self.t_end} s")
        segment = Segment(t0, duration, self.end, end)
        self.segments.append(segment)
        return segment

    def _from(self, t: float) -> list:
        """The segments that may hold time ``t``: from the one the last call found, for a
        path read forward in time, else all."""
        k = min(self._cursor, max(len(self.segments) - 1, 0))
        if k and t < self.segments[k - 1].t1:
            k = 0
        while k < len(self.segments) - 1 and t >= self.segments[k].t1:
            k += 1
        self._cursor = k
        return self.segments[k:]

    def stop(self, t: float, duration: float) -> Stop:
        """Stop the movement under way at ``t`` [s], at rest ``duration`` [s] later
        (:class:`Stop`); the segments after it dropped."""
        state = self.state(t)
        self.segments = [s for s in self.segments if s.t0 <= t]
        if self.segments:
            self.segments[-1].cut = t
        stop = Stop(t, duration, state)
        self.segments.append(stop)
        return stop

    def state(self, t: float) -> BaseState:
        """The forearm's state at time ``t`` [s]."""
        for segment in self._from(t):
            if t < segment.t1:
                return segment.state(t)
        if self.segments:
            return self.segments[-1].state(t)
        zero = np.zeros(3)
        return BaseState(self.start[0].copy(), self.start[1].copy(), zero, zero, zero, zero)
