"""The digits' bond graphs: flexion order, wrapping when blocked, power balance."""
import numpy as np
import pytest

from emg_hand_sim.hand.bond_graph import default_digit, simulate_chain
from emg_hand_sim.hand.model import HandModel

HAND = HandModel()


def digit(name):
    joints = HAND.flexion_joints(name)
    lower = [HAND.joint(j).lower for j in joints]
    bg = default_digit(name, joints, lower)
    upper = [HAND.joint(j).upper for j in joints]
    inertia = [1e-5, 5e-6, 2e-6]
    return bg, lower, upper, inertia


def test_joint_torques_read_off_the_junctions():
    bg, *_ = digit("index")
    tau = bg.joint_torques(0.05, [0.1, 0.2, 0.3], [1.0, -1.0, 0.5])
    F = 0.05 / bg.r_actuator
    expect = bg.r * F - bg.k * (np.array([0.1, 0.2, 0.3]) - bg.theta0) \
        - bg.b * np.array([1, -1, .5])
    assert np.allclose(tau, expect)
    # Power through the transformers is conserved: tau_a w_a = F sum r_i w_i.
    assert bg.power_in(0.05, [1.0, -1.0, 0.5]) == pytest.approx(F * np.dot(bg.r, [1, -1, .5]))


@pytest.mark.parametrize("name", ["index", "thumb"])
def test_constant_torque_flexes_joints_in_the_order_of_their_stiffness(name):
    bg, lower, upper, J = digit(name)
    expected = bg.onset_order(lower)
    assert expected == list(bg.joints)      # proximal first, by the default parameters
    # A slowly rising torque: each joint leaves its extension stop in turn.
    t, th, *_ = simulate_chain(bg, lambda t: 0.03 * t, J, 2.0, lower, upper)
    onset = [t[np.argmax(th[:, i] > lower[i] + 0.02)] for i in range(3)]
    assert onset[0] < onset[1] < onset[2], onset
    # A constant torque: all flex, to the static equilibrium theta_i = theta0_i + r_i F / k_i.
    tau = 0.06
    t, th, *_ = simulate_chain(bg, lambda t: tau, J, 3.0, lower, upper)
    eq = np.clip(bg.theta0 + bg.r * (tau / bg.r_actuator) / bg.k, lower, upper)
    assert np.allclose(th[-1], eq, atol=2e-3), (th[-1], eq)
    assert np.all(th[-1] > np.array(lower) + 0.1)


def test_blocked_phalanx_others_keep_wrapping():
    bg, lower, upper, J = digit("index")
    free = simulate_chain(bg, lambda t: 0.06, J, 3.0, lower, upper)[1][-1]
    blocked = simulate_chain(bg, lambda t: 0.06, J, 3.0, lower, upper, blocked={0: 0.3})[1]
    assert blocked[-1, 0] == pytest.approx(0.3)
    # The middle and distal phalanges still flex, to the same torque balance as before
    # (one tendon force): they wrap around the object.
    assert np.allclose(blocked[-1, 1:], free[1:], atol=2e-3)
    more = simulate_chain(bg, lambda t: 0.09, J, 3.0, lower, upper, blocked={0: 0.3})[1]
    assert np.all(more[-1, 1:] > blocked[-1, 1:] + 0.05)


@pytest.mark.parametrize("name,blocked", [("index", {}), ("thumb", {}), ("index", {0: 0.3}),
                                          ("thumb", {1: 0.1})])
def test_holding_torque_is_the_torque_that_made_the_posture(name, blocked):
    """The posture a constant torque settles to (integrated, free or with a phalanx
    blocked by an object) is held by exactly that torque: holding_torque gives it back,
    every joint's spring is balanced or pulled further, and 5 % less lets a joint open."""
    bg, lower, upper, J = digit(name)
    tau = 0.06
    th = simulate_chain(bg, lambda t: tau, J, 3.0, lower, upper, blocked=blocked)[1][-1]
    assert np.all(th < np.array(upper) - 0.05)         # no joint on its flexion stop
    held = bg.holding_torque(th)
    assert held == pytest.approx(tau, rel=2e-3)
    at_rest = bg.joint_torques(held, th, np.zeros(3))
    assert at_rest.min() > -1e-4 * tau and at_rest.min() < 1e-3 * tau
    assert bg.joint_torques(0.95 * held, th, np.zeros(3)).min() < 0
    # On the extension stops the springs' pre-load alone needs holding.
    assert bg.holding_torque(lower) == pytest.approx(
        bg.r_actuator * max(bg.k * 0.2 / bg.r))


@pytest.mark.parametrize("torque", [lambda t: 0.04, lambda t: 0.04 * np.sin(3 * t) + 0.02])
def test_power_balance(torque):
    bg, lower, upper, J = digit("middle")
    t, th, w, p_in, stored, diss = simulate_chain(bg, torque, J, 2.0, lower, upper)
    # P_in = dE/dt + P_diss, integrated: E(t) - E(0) = int (P_in - P_diss) dt.
    from scipy.integrate import cumulative_trapezoid
    work = cumulative_trapezoid(p_in - diss, t, initial=0.0)
    assert np.max(np.abs((stored - stored[0]) - work)) < 1e-4 * max(1e-6, np.max(np.abs(work)))
    assert np.max(np.abs(work)) > 1e-3       # energy did flow (not a vacuous balance)
