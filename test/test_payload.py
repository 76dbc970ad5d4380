"""Grip capacity (emg_hand_sim.evaluation.payload): the grip the actuators' torques hold
statically through the tendons' moment arms against the grip the simulated hand gives; a
payload sweep of the power grasp on the standing thick bar from the table, against the
static limit Coulomb friction sets on the grip each trial measured."""
import numpy as np
import pytest

from emg_hand_sim.evaluation.payload import actuated_grip, capacity, payload_sweep, static_limit
from emg_hand_sim.evaluation.pick_and_place import TaskLoop
from emg_hand_sim.evaluation.task_spec import Approach, PickAndPlace
from emg_hand_sim.evaluation.trial import TrialSpec
from emg_hand_sim.simulator.scene import ObjectSpec
from emg_hand_sim.system.grip import digits_force

MASSES = (0.05, 0.2, 0.5, 1.0)
POWER_ON_THICK_BAR = TrialSpec(
    grasp="power", obj=ObjectSpec("box", (0.016, 0.016, 0.045), 0.05), task="pick_and_place",
    pick_and_place=PickAndPlace(approach=Approach(90.0, at=(0.095, 0.0, 0.028))))


@pytest.fixture(scope="module")
def sweep():
    return payload_sweep(POWER_ON_THICK_BAR, MASSES)


class _GripWatch(TaskLoop):
    """The pick and place, with the grip measured and the grip the actuators hold
    statically, at each of the hand's samples in the carry after its first 0.2 s."""

    def __init__(self, spec):
        super().__init__(spec, spec.pick_and_place)
        self.grips = []

    def _sample_hand(self):
        super()._sample_hand()
        stages = self.record.stages
        if stages and stages[-1][1] == "carry" and self.sim.time > stages[-1][0] + 0.2:
            self.grips.append((digits_force(self.record.contacts[-1], self.sim.model),
                               actuated_grip(self.sim)))


def test_the_grip_is_what_the_actuators_torques_hold_through_the_moment_arms():
    """Carrying the bar, the digits press it as hard as the actuators' torques, through
    the tendons' moment arms and against the joints' springs, hold at rest at the hand's
    posture and contacts (a static calculation: non-negative least squares on each
    digit's joints; the friction that carries the bar's weight, left out, bears on the
    joints too): the median within 10 %, nine samples in ten within 12 % (the others
    where a contact comes or goes and the hand is not at rest)."""
    loop = _GripWatch(POWER_ON_THICK_BAR)
    loop.run()
    measured, static = np.array(loop.grips).T
    assert len(measured) > 20 and measured.min() > 5.0, loop.grips
    error = np.abs(static / measured - 1.0)
    assert np.median(error) < 0.10 and np.mean(error < 0.12) >= 0.9, loop.grips


def test_the_static_limit_is_friction_on_two_sides():
    # 2 mu N = m g: 10 N of grip at mu 0.8 carries 1.63 kg.
    assert static_limit(10.0, 0.8) == pytest.approx(2 * 0.8 * 10.0 / 9.81)


def test_a_payload_sweep_is_monotonic_within_what_friction_carries(sweep):
    """Heavier and heavier, the bar is carried up to a mass and never above it, and each
    carried mass is within what friction carries at the grip its trial measured."""
    carried = [t.carried for t in sweep]
    assert carried == sorted(carried, reverse=True), sweep
    assert MASSES[0] <= capacity(sweep) < MASSES[-1], sweep
    for t in sweep:
        if t.carried:
            assert t.mass <= t.static_limit, t


@pytest.mark.xfail(strict=True, reason="the simulated grip loses the bar at 0.4-0.5 kg, a "
                   "quarter to a third of what Coulomb friction at the measured grip "
                   "carries (docs/evaluation.md, grip capacity)")
def test_the_first_mass_not_carried_is_beyond_what_the_grip_holds(sweep):
    last = next(t for t in sweep if t.mass == capacity(sweep))
    first_lost = next(t for t in sweep if not t.carried)
    assert first_lost.mass > last.static_limit, (last, first_lost)
