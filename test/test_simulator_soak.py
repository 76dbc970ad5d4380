"""A soak of the simulated hand with random commands, each one the hand takes
(emg_hand_sim.simulator.commands at its default limits): actuator torques at random and at
the maximum, preshape and wrist joints to random targets, their range's ends and at random
speeds, switched every 50 ms. Every step the joints stay within their ranges (by their end
stops' give, stated below), nothing is NaN, and the hand never has to reset."""
import numpy as np
import pytest

from emg_hand_sim.hand.model import DIGITS
from emg_hand_sim.simulator.commands import CommandLimits, command_fault
from emg_hand_sim.simulator.simulation import HandSimulation, SimConfig

pytestmark = [pytest.mark.faults, pytest.mark.slow]

LIMITS = CommandLimits()
#: [rad] How far a joint may go beyond its range: into its end stop (the model's, stiff:
#: the largest actuator torque holds a flexion joint 1.2 mrad into it), more when it
#: reaches the stop at speed (6.7-8.0 mrad over three seeds: a distal phalanx snapping
#: open at 12 rad/s).
RANGE_TOLERANCE = 0.01
COMMAND_PERIOD = 50      # [steps] 50 ms at 1 kHz
COMMANDS = 100           # 5 s of simulated time per seed


def random_command(sim, rng):
    """Torques per actuator and a (mode, position, speed) per driven joint, drawn within
    the hand's limits, half of the torques at the maximum."""
    top = LIMITS.max_actuator_torque
    torques = {d: top if rng.random() < 0.5 else rng.uniform(0.0, top) for d in DIGITS}
    joints = {}
    for j in sim.driven:
        lo, hi = sim.model.joint(j).lower, sim.model.joint(j).upper
        speed = rng.uniform(0.1, LIMITS.max_joint_speed)
        if rng.random() < 0.5:
            joints[j] = ("position", float(rng.choice([lo, hi, rng.uniform(lo, hi)])), speed)
        else:
            joints[j] = ("velocity", 0.0, float(rng.choice([-speed, speed])))
    return torques, joints


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_commands_keep_the_hand_in_range_and_never_reset(seed, request):
    rng = np.random.default_rng(seed)
    sim = HandSimulation(SimConfig())
    try:
        names = sim.joint_names
        lower = np.array([sim.model.joint(j).lower for j in names])
        upper = np.array([sim.model.joint(j).upper for j in names])
        ranges = {j: (sim.model.joint(j).lower, sim.model.joint(j).upper) for j in sim.driven}
        worst = 0.0
        for _ in range(COMMANDS):
            torques, joints = random_command(sim, rng)
            modes, pos, vel = zip(*joints.values())
            assert command_fault(torques, ranges, LIMITS, list(torques), list(torques.values()),
                                 list(joints), list(modes), list(pos), list(vel)) is None
            for d, t in torques.items():
                sim.set_actuator_torque(d, t)
            for j, (mode, q, w) in joints.items():
                sim.set_joint_target(j, mode, q, w)
            for _ in range(COMMAND_PERIOD):
                sim.step()
                q, w, effort = sim.joint_states()
                assert np.isfinite(q).all() and np.isfinite(w).all() and np.isfinite(effort).all()
                worst = max(worst, float(np.max(np.maximum(lower - q, q - upper))))
        request.node.user_properties.append(("tried", f"{COMMANDS} random commands, seed {seed}"))
        request.node.user_properties.append(("lost", f"{sim.resets}"))
        print(f"seed {seed}: at most {worst:.4f} rad beyond a joint's range")
        assert sim.resets == 0, sim.last_reset_reason
        assert worst <= RANGE_TOLERANCE, worst
        pos, _ = sim.object_pose()
        assert np.isfinite(pos).all()
    finally:
        sim.close()
