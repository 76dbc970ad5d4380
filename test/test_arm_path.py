"""The arm's minimum-jerk path (emg_hand_sim.arm.minimum_jerk): Flash and Hogan's profile,
its peak speed, and each segment's velocities and accelerations against the numerical
derivatives of its own poses."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from emg_hand_sim.arm.minimum_jerk import ArmPath, Segment, duration_for, profile

START = ((0.0, 0.0, 0.3), Rotation.from_euler("xyz", [0.2, -0.1, 0.4]).as_quat())
END = ((0.25, -0.1, 0.15), Rotation.from_euler("xyz", [-0.5, 0.3, 1.2]).as_quat())


def test_the_profile_is_the_quintic_that_rests_at_both_ends():
    """s(0) = 0, s(1) = 1 with zero velocity and acceleration at both ends; s(1/2) = 1/2
    and the peak speed 1.875 there; the derivatives match finite differences; the jerk
    10 tau^3 - 15 tau^4 + 6 tau^5 minimises is that polynomial's (its third derivative
    at 0 is 60)."""
    for tau in (0.0, 1.0):
        s, ds, dds = profile(tau)
        assert (s, ds, dds) == (tau, 0.0, 0.0)
    assert profile(0.5)[0] == pytest.approx(0.5) and profile(0.5)[1] == pytest.approx(1.875)
    taus = np.linspace(0.0, 1.0, 2001)
    speeds = np.array([profile(t)[1] for t in taus])
    assert taus[speeds.argmax()] == pytest.approx(0.5) and speeds.max() == pytest.approx(1.875)
    e = 1e-6
    for tau in (0.1, 0.37, 0.5, 0.8):
        s, ds, dds = profile(tau)
        assert ds == pytest.approx((profile(tau + e)[0] - profile(tau - e)[0]) / (2 * e), rel=1e-6)
        assert dds == pytest.approx((profile(tau + e)[1] - profile(tau - e)[1]) / (2 * e),
                                    rel=1e-6, abs=1e-9)
    jerk0 = (profile(2e-3)[2] - profile(0.0)[2]) / 2e-3
    assert jerk0 == pytest.approx(60.0, rel=1e-2)
    assert profile(-0.5) == profile(0.0) and profile(1.5) == profile(1.0)


def test_a_segment_peaks_at_the_speed_it_was_given_a_duration_for():
    distance = np.linalg.norm(np.subtract(END[0], START[0]))
    duration = duration_for(distance, 0.5)
    segment = Segment(1.0, duration, START, END)
    speeds = [np.linalg.norm(segment.state(t).velocity)
              for t in np.linspace(1.0, segment.t1, 501)]
    assert max(speeds) == pytest.approx(0.5, rel=1e-5)
    with pytest.raises(ValueError, match="peak_speed"):
        duration_for(0.1, 0.0)


def test_a_segments_velocities_and_accelerations_are_its_poses_derivatives():
    segment = Segment(0.5, 0.8, START, END)
    e = 1e-5
    for t in (0.6, 0.9, 1.1, 1.25):
        now, before, after = segment.state(t), segment.state(t - e), segment.state(t + e)
        assert np.allclose(now.velocity, (after.position - before.position) / (2 * e),
                           atol=1e-8)
        assert np.allclose(now.acceleration, (after.velocity - before.velocity) / (2 * e),
                           atol=1e-6)
        turn = Rotation.from_quat(after.orientation) * Rotation.from_quat(before.orientation).inv()
        assert np.allclose(now.angular_velocity, turn.as_rotvec() / (2 * e), atol=1e-7)
        assert np.allclose(now.angular_acceleration,
                           (after.angular_velocity - before.angular_velocity) / (2 * e),
                           atol=1e-5)
    start, end = segment.state(0.0), segment.state(2.0)
    assert np.allclose(start.position, START[0]) and np.allclose(end.position, END[0])
    assert (Rotation.from_quat(end.orientation) * Rotation.from_quat(END[1]).inv()).magnitude() \
        < 1e-12
    for rest in (start, end):
        assert not np.any(rest.velocity) and not np.any(rest.angular_acceleration)


def test_a_path_rests_between_its_segments_and_refuses_an_overlap():
    path = ArmPath(START)
    assert np.allclose(path.state(3.0).position, START[0])
    path.move_to(0.0, 1.0, END)
    path.move_to(1.5, 1.0, START)
    between = path.state(1.2)
    assert np.allclose(between.position, END[0]) and not np.any(between.velocity)
    assert np.linalg.norm(path.state(2.0).velocity) > 0.1
    assert np.allclose(path.state(9.0).position, START[0]) and path.t_end == 2.5
    with pytest.raises(ValueError, match="overlaps"):
        path.move_to(2.0, 1.0, END)


def test_a_movement_stopped_short_comes_to_rest_smoothly_where_it_was_heading():
    """Stopped mid-way, the forearm keeps its position, velocity and acceleration at the
    stop (no jump the hand's dynamics would feel), comes to rest within the stop's
    duration having travelled half its speed times that duration, and the path ends
    there; the segments planned after it are dropped."""
    level = (START[0], START[1])
    down = ((0.0, 0.0, 0.2), START[1])
    path = ArmPath(level)
    path.move_to(0.0, 1.0, down)
    path.move_to(1.0, 1.0, level)
    before = path.state(0.4)
    stop = path.stop(0.4, 0.1)
    at = path.state(0.4)
    for a, b in ((before.position, at.position), (before.velocity, at.velocity),
                 (before.acceleration, at.acceleration)):
        assert np.allclose(a, b, atol=1e-12)
    e = 1e-5
    for t in (0.42, 0.45, 0.48):
        now, lo, hi = path.state(t), path.state(t - e), path.state(t + e)
        assert np.allclose(now.velocity, (hi.position - lo.position) / (2 * e), atol=1e-7)
        assert np.allclose(now.acceleration, (hi.velocity - lo.velocity) / (2 * e), atol=1e-4)
    rest = path.state(0.5)
    assert np.allclose(rest.velocity, 0.0, atol=1e-12)
    assert np.allclose(rest.acceleration, 0.0, atol=1e-9)
    assert np.allclose(rest.position, before.position + 0.05 * before.velocity)
    assert path.t_end == pytest.approx(0.5) and np.allclose(path.end[0], stop.p1)
    assert np.allclose(path.state(3.0).position, stop.p1)
    assert np.allclose(path.end[1], START[1])
