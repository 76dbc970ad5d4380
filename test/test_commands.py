"""Which actuator commands the simulated hand takes (emg_hand_sim.simulator.commands):
each rule on its own, and the absurd commands of a fault probe."""
import math

import pytest

from emg_hand_sim.hand.model import DIGITS
from emg_hand_sim.simulator.commands import CommandLimits, command_fault

pytestmark = pytest.mark.faults
JOINTS = {"thumb_cmc_abd": (0.0, 1.22), "wrist_rotation": (-1.4, 1.4)}
LIMITS = CommandLimits(max_actuator_torque=1.0, max_joint_speed=20.0)


def fault(names=("index",), torques=(0.1,), joints=("thumb_cmc_abd",), modes=("position",),
          positions=(0.5,), velocities=(2.0,)):
    f = command_fault({d: 0.0 for d in DIGITS}, JOINTS, LIMITS, list(names), list(torques),
                      list(joints), list(modes), list(positions), list(velocities))
    return None if f is None else f[0]


def test_a_good_command_is_taken():
    assert fault() is None
    assert fault(torques=(0.0,)) is None and fault(torques=(1.0,)) is None     # inclusive
    assert fault(joints=("wrist_rotation",), modes=("velocity",), positions=(99.0,),
                 velocities=(-20.0,)) is None     # a velocity target's position is unused


@pytest.mark.parametrize("kwargs, kind", [
    (dict(torques=(0.1, 0.2)), "size"),
    (dict(positions=()), "size"),
    (dict(names=("pinky",)), "names"),
    (dict(joints=("index_dip_flex",)), "names"),
    (dict(torques=(math.nan,)), "nan"),
    (dict(velocities=(math.inf,)), "nan"),
    (dict(modes=("torque",)), "mode"),
    (dict(torques=(50.0,)), "range"),
    (dict(torques=(-50.0,)), "range"),
    (dict(torques=(-1e-9,)), "range"),
    (dict(velocities=(1e308,)), "range"),
    (dict(positions=(100.0,)), "range"),
    (dict(positions=(-100.0,)), "range"),
])
def test_a_bad_command_is_rejected_naming_the_rule(kwargs, kind):
    assert fault(**kwargs) == kind
