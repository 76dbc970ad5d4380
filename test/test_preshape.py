"""The preshapes as Section IV defines them: a grasp's digits held flexed are fully flexed
(every joint at its flexion stop), in the simulated hand under the controller's torques
and in the bond graph's statics."""
import numpy as np
import pytest

from emg_hand_sim.hand.bond_graph import hand_bond_graphs
from emg_hand_sim.hand.model import HandModel
from emg_hand_sim.simulator.simulation import HandSimulation, SimConfig
from grasp_controller.controller import ControllerParams, GraspController, Inputs
from grasp_controller.grasps import load_grasps
from harness import ROOT

GRASPS = load_grasps(ROOT / "config" / "grasps.yaml")
#: [rad] how far from its flexion stop a fully flexed joint may rest: the stop's own give
#: under the actuator (at most 1.2 mrad, docs/hand_simulator.md) and the digit's weight
AT_STOP = 0.005


def test_the_flexed_torque_holds_every_joint_of_a_finger_at_its_flexion_stop():
    """Statics, independent of the simulation: the smallest tendon force that holds every
    joint of a finger at its flexion stop, max_i k_i (upper_i - theta0_i) / r_i, is within
    the default flexed_torque."""
    hand = HandModel()
    for digit, bg in hand_bond_graphs(hand).items():
        if digit == "thumb":
            continue
        upper = np.array([hand.joint(j).upper for j in bg.joints])
        needed = bg.r_actuator * np.max(bg.k * (upper - bg.theta0) / bg.r)
        assert needed < ControllerParams().flexed_torque, (digit, needed)
        assert bg.holding_torque(upper) == pytest.approx(needed)


@pytest.mark.parametrize("grasp, flexed", [
    ("lateral", {"index", "middle", "ring", "little"}),     # all fingers fully flexed
    ("tripod", {"ring", "little"})])                        # ring and little fully flexed
def test_the_preshapes_flexed_digits_rest_at_their_flexion_stops(grasp, flexed):
    controller = GraspController(GRASPS)
    sim = HandSimulation(SimConfig(), obj=None)        # with gravity, the palm up
    try:
        for k in range(200):                           # 2 s, the controller at 100 Hz
            cmd = controller.update(Inputs(t=sim.time, hand=0.0, grasp=grasp,
                                           sensing_time=sim.time, state_time=sim.time))
            for digit, torque in cmd.actuator_torque.items():
                sim.set_actuator_torque(digit, torque)
            for _ in range(int(sim.cfg.physics_rate / 100)):
                assert sim.step()
        assert {d for d, tq in cmd.actuator_torque.items() if tq > 0} == flexed
        assert cmd.actuator_torque[next(iter(flexed))] == ControllerParams().flexed_torque
        pos, vel, _ = sim.joint_states()
        at = dict(zip(sim.joint_names, zip(pos, vel)))
        hand = HandModel()
        for digit in flexed:
            for joint in hand.flexion_joints(digit):
                q, v = at[joint]
                assert abs(q - hand.joint(joint).upper) < AT_STOP, (joint, q)
                assert abs(v) < 0.01, (joint, v)                    # at rest
        for digit in {"index", "middle"} - flexed:                # the others stay open
            assert all(at[j][0] < 0.1 for j in hand.flexion_joints(digit))
    finally:
        sim.close()
