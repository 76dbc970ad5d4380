"""A trial through the real node graph (``hand-eval --graph``) agrees with the same trial
in one process: the same states, the same outcome, the hold force within the stated
tolerance; trials the graph cannot run are left out, said."""
from pathlib import Path

import pytest

from emg_hand_sim.evaluation import cli
from emg_hand_sim.evaluation.graph_compare import compare_rows
from emg_hand_sim.evaluation.graph_trial import (GraphTrialError, agreement, check_runnable,
                                                 run_graph_trial)
from emg_hand_sim.evaluation.metrics import trial_metrics
from emg_hand_sim.evaluation.suite import base_spec
from emg_hand_sim.evaluation.trial import TrialSpec, TrialTiming, run_trial
from emg_hand_sim.hand.bond_graph import TendonDesign
from emg_hand_sim.simulator.simulation import SimConfig
from emg_hand_sim.system.grip import grip_force_needed
from harness import ROOT

# The tripod on the box, held and opened: a brief close cue (the Closing goes on by itself),
# so that the Hold comes after the classifier's close decisions in both (no Squeeze that
# the graph's later Hold would miss): they last about 0.3 s beyond the cue, and the
# tripod makes contact 0.4 s after the Closing begins.
TIMING = TrialTiming(close=0.1, hold=1.0, disturbance=0.5, settle=0.5, open=0.6, end=0.5)
#: [1] How far the graph's hold force may be from the trial's, this test's own bound (not
#: the module's reporting tolerance): the graph's Hold comes 0.1-0.2 s later and its digits
#: meet the box elsewhere; a third of the force either way is still the same grip, where a
#: graph that lost or wedged the box is off by far more (0 N, or over 12 N).
FORCE_AGREES = 0.35


@pytest.mark.graph
def test_a_trial_through_the_graph_agrees_with_the_trial_in_one_process(tmp_path):
    spec = TrialSpec(grasp="tripod", disturbance="none", timing=TIMING, seed=1)
    trial = run_trial(spec)
    graph = run_graph_trial(spec, tmp_path)
    tm, gm = trial_metrics(trial), trial_metrics(graph)
    ag = agreement(trial, tm, graph, gm)
    assert ag.graph_states == ["NEUTRAL", "CLOSING", "HOLD", "OPENING", "NEUTRAL"], ag
    assert ag.trial_states == ag.graph_states and tm.success == gm.success, ag
    assert abs(gm.hold_force - tm.hold_force) <= FORCE_AGREES * tm.hold_force, \
        (tm.hold_force, gm.hold_force)
    assert ag.agrees, (ag, tm.hold_force, gm.hold_force)
    needed = grip_force_needed(spec.obj.mass, spec.sim.contact.friction)
    assert gm.success and gm.hold_force >= needed
    assert 0.9 < gm.accuracy <= 1.0 and gm.slip < 0.01


@pytest.mark.parametrize("spec, says", [
    (TrialSpec(disturbance="pull"), "a pull"),
    (TrialSpec(sim=SimConfig(tendon=TendonDesign(stiffness=2.0))), "hand design"),
    (TrialSpec(obj=None), "object")])
def test_a_trial_the_graph_cannot_run_is_refused_naming_why(spec, says):
    with pytest.raises(GraphTrialError, match=says):
        check_runnable(spec)


def test_the_comparison_leaves_out_what_the_graph_cannot_run(tmp_path, capsys):
    rows = [{"trial": 0, "seed": 0, "disturbance": "pull"}]
    assert compare_rows(rows, {}, base_spec({"factors": {}}), 1, Path(tmp_path)) == []
    assert "trial 0 left out: a pull" in capsys.readouterr().out
    assert cli.main([str(ROOT / "config" / "eval_grasps.yaml"), "--graph", "-1"]) == 2


@pytest.mark.graph
def test_a_pick_and_place_through_the_graph_runs_as_in_one_process(tmp_path):
    """The power grasp on the standing thick bar, played by task_player on the installed
    nodes: the same stages as the task in one process (which completes), the bar reached
    and lifted, the grip held and opened after it, the arm's path in the bag and the
    forearm where the path ended. What follows the lift is not asserted: on the graph the
    EMG's chunks meet the user's cues at other times, and a close decision in the carry
    (a Squeeze) ends it otherwise in some runs (completed, knocked over, dropped in the
    carry, all seen on this trial); hand-eval --graph measures the agreement
    (docs/evaluation.md)."""
    import numpy as np
    from emg_hand_sim.evaluation.graph_task import TASK_TOPICS, run_graph_task
    from emg_hand_sim.evaluation.pick_and_place import run_task
    from emg_hand_sim.evaluation.suite import load_suite, suite_parts, suite_trial
    from emg_hand_sim.evaluation.task_metrics import FAILURES, task_metrics
    from emg_hand_sim.evaluation.graph_trial import state_sequence
    from emg_hand_sim.forearm.recording import read_bag
    suite_file = ROOT / "config" / "eval_tasks.yaml"
    row = next(r for r in suite_parts(load_suite(suite_file))[0].rows
               if r["grasp"] == "power" and r["object"] == "thick_bar")
    spec = suite_trial(suite_file, row["trial"])
    graph = run_graph_task(spec, suite_file, row["trial"], tmp_path)
    trial = run_task(spec, spec.pick_and_place)
    tm, gm = task_metrics(trial), task_metrics(graph)
    assert tm.completed, tm
    # Reached and lifted: neither of the first two failure modes.
    assert gm.failure not in FAILURES[:2], gm
    states = state_sequence(graph)
    hold = states.index("HOLD")
    assert "CLOSING" in states[:hold] and "OPENING" in states[hold:], states
    assert [s for _, s in graph.stages] == [s for _, s in trial.stages]
    msgs = read_bag(tmp_path / "bag", TASK_TOPICS)
    arm = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z]
                    for _, m in msgs["/arm/base_pose"]])
    assert len(arm) > 1000 and np.ptp(arm[:, 2]) > spec.pick_and_place.lift
    # The forearm ends where the arm's path ended.
    assert np.linalg.norm(np.asarray(graph.base_world[-1]) - arm[-1]) < 0.005
