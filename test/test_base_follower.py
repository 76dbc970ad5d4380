"""The forearm following commanded poses (emg_hand_sim.arm.base_follower): a critically
damped second-order system, against its closed-form step response; its rotation the same;
its velocities and accelerations its own motion's; bad poses named."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from emg_hand_sim.arm.base_follower import BaseFollower, pose_fault

H = 1e-3


def test_a_step_of_the_commanded_position_is_followed_as_critical_damping_says():
    """x(t) = D (1 - (1 + w t) e^(-w t)) for a step D: no overshoot, within 0.5 % of D of
    the closed form at 1 kHz (semi-implicit Euler's error is of the order w h)."""
    f = BaseFollower(((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)), 2.0)
    w, D = 2.0 * math.pi * 2.0, np.array([0.2, -0.1, 0.05])
    f.command(D, (0.0, 0.0, 0.0, 1.0))
    xs = np.array([f.step(H).position for _ in range(3000)])
    t = np.arange(3000) * H
    exact = D * (1.0 - (1.0 + w * t) * np.exp(-w * t))[:, None]
    assert np.abs(xs - exact).max() < 5e-3 * np.abs(D).max()
    assert np.all(np.abs(xs) <= np.abs(D) + 1e-12)               # no overshoot
    assert np.allclose(xs[-1], D, atol=1e-4)


def test_its_velocity_and_acceleration_are_its_motions():
    f = BaseFollower(((0.1, 0.0, 0.2), (0.0, 0.0, 0.0, 1.0)), 3.0)
    f.command((0.3, 0.1, 0.1), Rotation.from_euler("xyz", [0.5, -0.3, 0.8]).as_quat())
    states = [f.step(H) for _ in range(800)]
    for k in (50, 200, 600):
        s, nxt = states[k], states[k + 1]
        assert np.allclose(nxt.position - s.position, H * nxt.velocity, atol=1e-12)
        assert np.allclose(nxt.velocity - s.velocity, H * s.acceleration, atol=1e-12)
        turn = Rotation.from_quat(nxt.orientation) * Rotation.from_quat(s.orientation).inv()
        assert np.allclose(turn.as_rotvec(), H * nxt.angular_velocity, atol=1e-10)
        assert np.allclose(nxt.angular_velocity - s.angular_velocity,
                           H * s.angular_acceleration, atol=1e-12)


def test_the_commanded_orientation_is_reached_without_overshoot():
    target = Rotation.from_euler("xyz", [0.4, 0.2, -1.0])
    f = BaseFollower(((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)), 2.0)
    f.command((0.0, 0.0, 0.0), target.as_quat())
    angles = [(target * Rotation.from_quat(f.step(H).orientation).inv()).magnitude()
              for _ in range(3000)]
    assert np.all(np.diff(angles) <= 1e-12) and angles[-1] < 1e-4


@pytest.mark.parametrize("position, orientation, said", [
    ((0.0, math.nan, 0.0), (0, 0, 0, 1), "NaN"),
    ((0.0, 0.0, 0.0), (0, 0, math.inf, 1), "NaN"),
    ((3.0, 0.0, 0.0), (0, 0, 0, 1), "farther than 2 m"),
    ((0.0, 0.0, 0.0), (0, 0, 0, 0), "not a rotation"),
    ((0.0, 0.0), (0, 0, 0, 1), "3 coordinates"),
])
def test_a_bad_pose_is_named(position, orientation, said):
    assert said in pose_fault(position, orientation)[1]
    assert pose_fault((0.1, 0.2, 0.3), (0.0, 0.0, 0.6, 0.8)) is None


def _stream(f, velocity, rate=200.0, seconds=1.0):
    """Commands along a line at ``velocity`` [m/s], stamped, ``rate`` a second; the
    follower's positions at each command and the commanded ones."""
    got, wanted, every = [], [], int(round(1.0 / (rate * H)))
    for k in range(int(round(seconds / H))):
        if k % every == 0:
            wanted.append(velocity * k * H)
            f.command(wanted[-1], (0.0, 0.0, 0.0, 1.0), k * H)
            got.append(f.p.copy())
        f.step(H)
    return np.array(got), np.array(wanted)


def test_a_stamped_stream_is_tracked_without_the_lag_of_a_stepped_target():
    """A critically damped follower of a ramp lags it by 2 v / w in the steady state; fed
    the commanded velocity from the stream's stamps it tracks the ramp within one
    command's interval."""
    v = np.array([0.3, 0.0, -0.1])
    got, wanted = _stream(BaseFollower(((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)), 2.0), v)
    lag = np.linalg.norm(wanted[-1] - got[-1])
    assert lag < np.linalg.norm(v) / 200.0 + 1e-6
    assert lag < 0.05 * 2.0 * np.linalg.norm(v) / (2.0 * math.pi * 2.0)


def test_the_arm_stops_where_the_stream_stops():
    """After the last command the commanded pose moves on for at most MAX_GAP: the arm
    comes to rest within v MAX_GAP of where the stream ended, not carried away."""
    from emg_hand_sim.arm.base_follower import MAX_GAP
    v = np.array([0.3, 0.0, 0.0])
    f = BaseFollower(((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)), 2.0)
    _, wanted = _stream(f, v)
    for _ in range(4000):
        f.step(H)
    assert np.linalg.norm(f.v) < 1e-4
    assert np.linalg.norm(f.p - wanted[-1]) <= np.linalg.norm(v) * MAX_GAP + 1e-3
