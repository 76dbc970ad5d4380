"""Grip capacity (emg_hand_sim.evaluation.payload): a payload sweep of the power grasp on the
standing thick bar from the table, against the static limit Coulomb friction sets on the
grip each trial measured."""
import pytest

from emg_hand_sim.evaluation.payload import capacity, payload_sweep, static_limit
from emg_hand_sim.evaluation.task_spec import Approach, PickAndPlace
from emg_hand_sim.evaluation.trial import TrialSpec
from emg_hand_sim.simulator.scene import ObjectSpec

MASSES = (0.05, 0.2, 0.5, 1.0, 2.0)


@pytest.fixture(scope="module")
def sweep():
    spec = TrialSpec(grasp="power", obj=ObjectSpec("box", (0.016, 0.016, 0.045), 0.05),
                     task="pick_and_place",
                     pick_and_place=PickAndPlace(approach=Approach(90.0, at=(0.095, 0.0,
                                                                             0.028))))
    return payload_sweep(spec, MASSES)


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
