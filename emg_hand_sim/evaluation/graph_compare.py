"""``hand-eval --graph N``: the first N trials of a suite that the node graph can run,
each run in one process and through the graph, and whether they agree: a grasp trial
(:mod:`emg_hand_sim.evaluation.graph_trial`) or a pick and place
(:mod:`emg_hand_sim.evaluation.graph_task`). Imports no rclpy.
"""
from __future__ import annotations

from pathlib import Path

from emg_hand_sim.evaluation.graph_task import (check_task_runnable, run_graph_task,
                                                task_agreement)
from emg_hand_sim.evaluation.graph_trial import (GraphTrialError, agreement, check_runnable,
                                                 run_graph_trial)
from emg_hand_sim.evaluation.metrics import trial_metrics
from emg_hand_sim.evaluation.pick_and_place import run_task
from emg_hand_sim.evaluation.suite import trial_spec
from emg_hand_sim.evaluation.task_metrics import task_metrics
from emg_hand_sim.evaluation.trial import TrialSpec, run_trial


def _compare_grasp(spec: TrialSpec, row: dict, out: Path) -> dict:
    """A grasp trial in one process and through the graph: outcome, hold force, states."""
    trial = run_trial(spec)
    graph = run_graph_trial(spec, out / f"trial_{row['trial']}")
    tm, gm = trial_metrics(trial), trial_metrics(graph)
    ag = agreement(trial, tm, graph, gm)
    return {"agrees": ag.agrees, "states_equal": ag.states_equal,
            "outcome_trial": "success" if tm.success else "failure",
            "outcome_graph": "success" if gm.success else "failure",
            "force_trial": tm.hold_force, "force_graph": gm.hold_force,
            "states_trial": " ".join(ag.trial_states), "states_graph": " ".join(ag.graph_states)}


def _compare_task(spec: TrialSpec, row: dict, out: Path, suite_file: Path) -> dict:
    """A pick and place in one process and through the graph: outcome (completed or the
    failure mode), peak grip force, states."""
    trial = run_task(spec, spec.pick_and_place)
    graph = run_graph_task(spec, suite_file, int(row["trial"]), out / f"trial_{row['trial']}")
    tm, gm = task_metrics(trial), task_metrics(graph)
    ag = task_agreement(trial, tm, graph, gm)
    return {"agrees": ag.agrees, "states_equal": ag.states_equal,
            "outcome_trial": tm.failure or "completed",
            "outcome_graph": gm.failure or "completed",
            "force_trial": tm.peak_grip_force, "force_graph": gm.peak_grip_force,
            "states_trial": " ".join(ag.trial_states), "states_graph": " ".join(ag.graph_states)}


def compare_rows(rows: list, objects: dict, base: TrialSpec, n: int, out: Path,
                 suite_file: Path | None = None) -> list:
    """The first ``n`` of the suite's rows the graph can run (the suite from
    ``suite_file``, which a task's player reads), each run again in one process and
    through the graph (in ``out/trial_<k>``): a dict per trial of its factors, both
    outcomes, both grip forces (the hold force of a grasp trial, a task's peak), both
    state sequences and whether they agree."""
    done = []
    for row in rows:
        if len(done) == n:
            break
        spec = trial_spec(row, objects, base)
        try:
            if spec.task == "grasp":
                check_runnable(spec)
            else:
                check_task_runnable(spec)
        except GraphTrialError as exc:
            print(f"hand-eval --graph: trial {row['trial']} left out: {exc}", flush=True)
            continue
        result = _compare_grasp(spec, row, out) if spec.task == "grasp" else \
            _compare_task(spec, row, out, suite_file)
        done.append({**row, **result})
    return done


def comparison_table(done: list) -> str:
    """The comparison, a line per trial and the count that agree."""
    lines = [f"{'trial':>5} {'seed':>5} {'grasp':<10} {'object':<10} {'states':<7} "
             f"{'outcome (trial / graph)':<44} {'grip force [N]':<15} agrees"]
    for r in done:
        outcome = f"{r['outcome_trial']} / {r['outcome_graph']}"
        lines.append(
            f"{r['trial']:>5} {r['seed']:>5} {r.get('grasp', '-'):<10} "
            f"{r.get('object', '-'):<10} {'equal' if r['states_equal'] else 'differ':<7} "
            f"{outcome:<44} {r['force_trial']:5.2f}/{r['force_graph']:<9.2f} "
            f"{'yes' if r['agrees'] else 'no'}")
        if not r["states_equal"]:
            lines.append(f"      trial: {r['states_trial']}\n      graph: {r['states_graph']}")
    lines.append(f"graph_agreement: {sum(r['agrees'] for r in done)}/{len(done)}")
    return "\n".join(lines)
