"""Grasp trials in process (emg_hand_sim.evaluation): the closed loop of the nodes' own
modules grips through the default disturbance and its metrics say so; a trial is the
same for the same seed; an object the hand never gripped, or one pulled out of it, fails
though it may rest on the palm."""
import math
from dataclasses import replace

import numpy as np
import pytest

from emg_hand_sim.evaluation.metrics import trial_metrics
from emg_hand_sim.evaluation.trial import (TrialRecord, TrialSpec, TrialTiming, pose_offset,
                                           run_trial)
from emg_hand_sim.simulator.simulation import SimConfig
from emg_hand_sim.system.grip import grip_force_needed
from grasp_controller.controller import ControllerParams
from harness import model_of_other_channels


# A shorter task where the full one is not the point (6.5 s of simulated time, not 10).
SHORT = TrialTiming(hold=0.5, disturbance=1.5, settle=0.5, open=0.5, end=0.3)


@pytest.fixture(scope="module", params=["per_contact", "solved"])
def lateral(request):
    """The default lateral trial, with either law of the contacts' normal forces."""
    rec = run_trial(TrialSpec(grasp="lateral", sim=SimConfig(contact_normal=request.param)))
    return rec, trial_metrics(rec)


def test_a_lateral_trial_grips_through_the_wrist_turn(lateral):
    rec, m = lateral
    assert m.success
    # The cues' sequence of states, each once.
    states = [s for k, s in enumerate(rec.state) if k == 0 or rec.state[k - 1] != s]
    assert states[0] == "NEUTRAL" and states[-1] == "NEUTRAL"
    assert states.index("CLOSING") < states.index("HOLD") < states.index("OPENING")
    assert m.unintended_transitions == 0 and m.wrong_selections == 0
    assert 0.2 < m.time_to_hold < 1.5
    spec = rec.spec
    assert m.hold_force >= grip_force_needed(spec.obj.mass, spec.sim.contact.friction)
    assert m.peak_force >= m.hold_force
    # The wrist turned to the end of its range (80 degrees) with the object held in place
    # (with the solved normal forces, the default, the box slides 23 mm along the fully
    # flexed fingers in the turn, held: docs/hand_simulator.md).
    assert m.wrist_turn > math.radians(75)
    assert m.slip < (0.01 if spec.sim.contact_normal == "per_contact" else 0.03)
    assert m.accuracy > 0.85
    assert m.actuator_work > 0.0


def test_the_same_seed_gives_the_same_trial_another_seed_another_pose():
    spec = TrialSpec(grasp="tripod", pose_offset=0.004, seed=3, timing=SHORT)
    a, b = run_trial(spec), run_trial(spec)
    assert a.state == b.state and a.decisions == b.decisions
    ma, mb = trial_metrics(a).as_dict(), trial_metrics(b).as_dict()
    assert all(x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y))
               for x, y in zip(ma.values(), mb.values()))
    other = TrialSpec(grasp="tripod", pose_offset=0.004, seed=4, timing=SHORT)
    assert np.abs(pose_offset(other) - pose_offset(spec)).max() > 1e-4
    assert np.abs(pose_offset(spec)).max() <= 0.004
    assert trial_metrics(run_trial(other)).hold_force != ma["hold_force"]


def test_an_object_never_gripped_fails_though_it_rests_on_the_hand():
    # A threshold above every contraction: the hand never closes; the power grasp's
    # preshape leaves the box lying on the palm and the fingers' roots.
    rec = run_trial(TrialSpec(grasp="power", controller=ControllerParams(threshold=0.99),
                              disturbance="none", timing=SHORT))
    m = trial_metrics(rec)
    assert "CLOSING" not in rec.state
    assert not m.success and math.isnan(m.time_to_hold)
    lying = {a for a, b, f in rec.contacts[-1] if b == "object" and f > 0}
    assert "index_metacarpal" in lying    # on the hand, pressing on it with its weight


def test_an_object_pulled_out_of_the_hand_fails():
    # The pull begins once the lateral grasp holds (about 1.2 s after the close cue).
    timing = replace(SHORT, hold=1.5)
    # 20 N: twice what friction at the hold force (about 12 N, mu 0.8) can resist.
    rec = run_trial(TrialSpec(disturbance="pull", pull=(0.0, 0.0, 20.0), timing=timing))
    m = trial_metrics(rec)
    assert m.time_to_hold < timing.close + timing.hold
    assert not m.success and m.slip > 0.05
    assert m.unintended_transitions >= 1   # the hand lost the object: Hold left uncued
    held = run_trial(TrialSpec(disturbance="pull", pull=(0.0, 0.0, 0.3), timing=timing))
    assert trial_metrics(held).success


def test_a_hold_first_reached_after_the_settle_phase_has_no_slip_and_fails():
    """The metrics of a record whose first Hold comes after the grip is judged (a late
    contact): no slip is measured, and the trial fails; nothing raises."""
    spec = TrialSpec(timing=SHORT)
    rec = TrialRecord(spec)
    t_phase = 0.0
    for name in ("rest", "select", "preshape", "close", "hold", "disturbance", "settle",
                 "open", "end"):
        rec.cues.append((t_phase, name, "rest"))
        t_phase += getattr(spec.timing, name)
    settle_end = sum(getattr(spec.timing, n) for n in (
        "rest", "select", "preshape", "close", "hold", "disturbance", "settle"))
    for k in range(int(t_phase * 100)):
        t = k * 0.01
        rec.t.append(t)
        rec.state.append("HOLD" if t > settle_end + 0.1 else "CLOSING")
        rec.grasp.append(spec.grasp)
        rec.object_in_palm.append(np.zeros(3))
        rec.contacts.append([])
        rec.wrist.append(0.0)
    m = trial_metrics(rec)
    assert math.isnan(m.slip) and not m.success
    assert m.time_to_hold > spec.timing.close


def test_an_unknown_disturbance_is_refused():
    with pytest.raises(ValueError, match="disturbance 'shake'"):
        TrialSpec(disturbance="shake")


def test_a_model_of_another_stream_stops_the_trial_as_it_stops_the_node(tmp_path):
    """The trial checks the model against its features as emg_classifier does: a model of
    other channels is a clear ModelMismatch, not a trial of garbage decisions."""
    from emg_classifier.model import ModelMismatch
    other = model_of_other_channels(tmp_path)
    with pytest.raises(ModelMismatch, match="channels"):
        run_trial(TrialSpec(grasp="tripod", model_file=str(other), timing=SHORT))


def test_each_trial_seed_is_its_own_recording_of_the_users_emg():
    from emg_hand_sim.evaluation.trial import TrialLoop
    emg = []
    for seed in (1, 1, 2):
        loop = TrialLoop(TrialSpec(seed=seed, pose_offset=0.0))
        try:
            loop.forearm.set_intent("hand_close", 0.6)
            emg.append(loop.forearm.generate(500))
        finally:
            loop.sim.close()
    np.testing.assert_array_equal(emg[0], emg[1])
    assert not np.allclose(emg[0], emg[2])     # the same pose, another recording
