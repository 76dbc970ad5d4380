"""The joints' end stops in the model (a one-sided C and R of each flexion joint's
1-junction, emg_hand_sim.hand.bond_graph.JOINT_STOP): the springs' pre-load and the
actuator press the joints into their stops by what the stop's stiffness says, and a digit
at the largest torque rests there without chatter."""
import numpy as np
import pytest

from emg_hand_sim.hand.bond_graph import JOINT_STOP
from emg_hand_sim.simulator.simulation import HandSimulation, SimConfig

MAX_TORQUE = 0.2        # [N m] hand_sim's largest actuator command


@pytest.fixture
def hand():
    sim = HandSimulation(SimConfig(gravity=0.0), obj=None)
    yield sim
    sim.close()


def run(sim, seconds):
    """Step ``seconds``; the flexion joints' positions and velocities at every step."""
    ids = sim.actuation.joints
    out = []
    for _ in range(int(round(seconds / sim.dt))):
        assert sim.step()
        q, w, _ = sim.joint_states()
        out.append((q[ids], w[ids]))
    return np.array([a for a, _ in out]), np.array([b for _, b in out])


def test_the_pre_loaded_springs_hold_each_joint_on_its_extension_stop(hand):
    f = hand.actuation
    q, _ = run(hand, 0.3)
    # At rest the stop carries the spring's pre-load k (lower - theta0): pen = that / k_s.
    expected = f.lower - f.k * (f.lower - f.theta0) / JOINT_STOP.stiffness
    assert np.abs(q[-1] - expected).max() < 1e-7, q[-1] - expected


def test_a_digit_at_the_largest_torque_rests_on_its_stop_without_chatter(hand):
    f = hand.actuation
    hand.set_actuator_torque("index", MAX_TORQUE)
    q, w = run(hand, 1.5)
    index = np.flatnonzero(f.digit == f.digits.index("index"))
    mcp = index[0]
    # The MCP on its flexion stop, pressed in by the 1-junction's effort: r F - k (q - q0).
    effort = f.r[mcp] * MAX_TORQUE / f.r_actuator[mcp] - f.k[mcp] * (q[-1, mcp] - f.theta0[mcp])
    pen = q[-1, mcp] - f.upper[mcp]
    assert pen == pytest.approx(effort / JOINT_STOP.stiffness, rel=1e-3)
    assert 0.0 < pen < 0.002
    # The PIP and DIP flex on (the chain is held on its proximal stop), within range.
    assert np.all(q[-1, index[1:]] > f.lower[index[1:]] + 0.3)
    assert np.all(q[-1, index] < f.upper[index] + 0.002)
    # Settled: no chatter on the stop over the last 0.5 s.
    assert np.abs(w[-500:, index]).max() < 1e-3, np.abs(w[-500:, index]).max()
