"""The servos of the directly driven joints (preshape and wrist), in the joints' implicit
step: a position target reached at the commanded speed and held against gravity with the
torque gravity needs (against an independent energy gradient), a velocity target stopped
at the range's end, and a torque limit that a servo never exceeds."""
import numpy as np
import pytest

from emg_hand_sim.simulator.actuation import SERVO_TIME_CONSTANT
from emg_hand_sim.simulator.simulation import HandSimulation, SimConfig
from test_simulation import potential_energy_gradient


def trace(sim, joint, seconds):
    """The joint's (position, velocity, effort) at every step for ``seconds``."""
    k = sim.joint_names.index(joint)
    out = []
    for _ in range(int(round(seconds / sim.dt))):
        assert sim.step()
        q, w, e = sim.joint_states()
        out.append((q[k], w[k], e[k]))
    return np.array(out)


@pytest.fixture
def hand():
    sim = HandSimulation(SimConfig(), obj=None)
    yield sim
    sim.close()


def test_a_position_target_is_reached_at_the_commanded_speed_and_held(hand):
    hand.set_joint_target("thumb_cmc_abd", "position", 0.8, 1.0)
    q, w, _ = trace(hand, "thumb_cmc_abd", 1.5).T
    # The servo's row holds the joint at its target velocity exactly (the velocities'
    # torques are in the step).
    assert np.abs(w).max() < 1.0 + 1e-9
    # At full speed until the error is speed x time constant, then exponentially.
    t_reach = 0.8 / 1.0 + 5 * SERVO_TIME_CONSTANT
    k = int(t_reach / hand.dt)
    assert abs(q[k] - 0.8) < 0.01, q[k]
    assert np.abs(q[-200:] - 0.8).max() < 1e-5


def test_a_held_wrist_carries_the_hands_weight_with_the_torque_gravity_needs(hand):
    hand.set_joint_target("wrist_flexion", "position", 0.3, 1.0)
    _, _, effort = trace(hand, "wrist_flexion", 1.0).T
    q, _, _ = hand.joint_states()
    assert q[hand.joint_names.index("wrist_flexion")] == pytest.approx(0.3, abs=1e-5)
    weight = -potential_energy_gradient(hand, ["wrist_flexion"])[0]
    assert abs(weight) > 0.05                   # the weight matters here
    assert effort[-1] + weight == pytest.approx(0.0, abs=1e-3 * abs(weight))


def test_a_velocity_target_stops_at_the_end_of_the_range(hand):
    joint = hand.model.joint("wrist_rotation")
    hand.set_joint_target("wrist_rotation", "velocity", 0.0, 1.5)
    q, w, _ = trace(hand, "wrist_rotation", (joint.upper - joint.lower) / 1.5 + 0.5).T
    moving = w[: int(0.5 * joint.upper / 1.5 / hand.dt)]
    assert np.abs(moving[10:] - 1.5).max() < 1e-3
    assert q.max() < joint.upper + 1.5 * hand.dt + 1e-9
    assert np.abs(w[-100:]).max() < 1e-6


def test_a_servo_never_exceeds_its_torque_limit_and_lets_the_load_win():
    limit = 0.02                # [N m] far less than the hand's weight needs at the wrist
    sim = HandSimulation(SimConfig(wrist_max_torque=limit), obj=None)
    try:
        sim.set_joint_target("wrist_flexion", "position", 0.5, 1.0)
        q, _, effort = trace(sim, "wrist_flexion", 0.5).T
        assert np.abs(effort).max() <= limit + 1e-12
        assert np.abs(effort[-100:]).min() == pytest.approx(limit)   # saturated throughout
        assert q[-1] < 0.3                      # it never got there
    finally:
        sim.close()


def test_a_position_target_beyond_the_range_ends_at_the_range(hand):
    joint = hand.model.joint("index_mcp_abd")
    hand.set_joint_target("index_mcp_abd", "position", joint.upper + 1.0, 2.0)
    q, _, _ = trace(hand, "index_mcp_abd", 1.0).T
    assert q[-1] == pytest.approx(joint.upper, abs=1e-5)
    assert q.max() < joint.upper + 1e-5
