"""Each task a suite may run (:data:`~emg_hand_sim.evaluation.task_spec.TASKS`): how its
trial runs, which metrics it gives and which of them says the trial met its goal. Pure
Python."""
from __future__ import annotations

from typing import Callable, NamedTuple

from emg_hand_sim.evaluation.blocks_metrics import BlocksMetrics, blocks_metrics
from emg_hand_sim.evaluation.box_and_blocks import run_box_and_blocks
from emg_hand_sim.evaluation.metrics import TrialMetrics, trial_metrics
from emg_hand_sim.evaluation.pick_and_place import run_task
from emg_hand_sim.evaluation.task_metrics import TaskMetrics, task_metrics
from emg_hand_sim.evaluation.trial import TrialSpec, run_trial


class Task(NamedTuple):
    """A task's trial and metrics."""

    measure: Callable[[TrialSpec], object]    # a trial's metrics from its spec
    metrics: type                             # the metrics' dataclass
    success: str                              # the metric that says the goal was met
    summary: tuple                            # the metrics hand-eval gives medians of
    metric: str                               # the metric drawn by default


def _grasp_trial(spec: TrialSpec) -> TrialMetrics:
    return trial_metrics(run_trial(spec))


def _pick_and_place(spec: TrialSpec) -> TaskMetrics:
    return task_metrics(run_task(spec, spec.pick_and_place))


def _box_and_blocks(spec: TrialSpec) -> BlocksMetrics:
    return blocks_metrics(run_box_and_blocks(spec))


TASK_KINDS = {
    "grasp": Task(_grasp_trial, TrialMetrics, "success",
                  ("time_to_hold", "hold_force", "slip", "accuracy"), "hold_force"),
    "pick_and_place": Task(_pick_and_place, TaskMetrics, "completed",
                           ("completion_time", "peak_grip_force", "carry_slip", "accuracy"),
                           "peak_grip_force"),
    "box_and_blocks": Task(_box_and_blocks, BlocksMetrics, "completed",
                           ("transfers", "time_per_block", "peak_grip_force", "accuracy"),
                           "transfers"),
}
