"""A pick-and-place trial's metrics from its record (pure Python); each is defined in
``docs/evaluation.md``."""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from emg_hand_sim.evaluation.metrics import decision_accuracy, object_force
from emg_hand_sim.evaluation.pick_and_place import TaskRecord
from emg_hand_sim.simulator.contact_model import TABLE_NAME

#: [deg] an object tilted more than this from how it started is knocked over
UPRIGHT = 15.0
#: [m] the object's centre within this of its resting height stands on the table
ON_TABLE = 0.005
#: The failure modes, in the order the task meets them.
FAILURES = ("missed at the reach", "never held", "dropped in the carry", "not released",
            "knocked over", "misplaced", "hand not clear")


@dataclass
class TaskMetrics:
    """One pick-and-place trial's outcome."""

    completed: bool                 # placed, upright, released, the hand clear
    failure: str                    # the first failure mode met ("" when completed)
    completion_time: float          # [s] from the start to the hand open on the placed object
    drops: int                      # times the object fell to the table while carried
    carry_tilt: float               # [deg] its largest tilt over the carry
    carry_slip: float               # [m] its largest travel in the palm's frame, carrying
    peak_grip_force: float          # [N] the largest normal force on the object
    placement_error: float          # [m] its distance from the target at the end (x, y)
    accuracy: float                 # [1] classified windows that match the user's intent
    actuator_work: float            # [J]

    def as_dict(self) -> dict:
        """The metrics by name."""
        return asdict(self)

    @classmethod
    def of_a_trial_that_raised(cls) -> "TaskMetrics":
        """The metrics of a trial that stopped with an error: failed, nothing measured."""
        nan = float("nan")
        return cls(False, "error", nan, 0, nan, nan, nan, nan, nan, nan)


def _stage_times(rec: TaskRecord) -> dict:
    """Each stage's (start, end) [s] (the end of the last: the record's end)."""
    starts = rec.stages + [(rec.t[-1] + 1e-9, "")]
    return {name: (t, starts[i + 1][0]) for i, (t, name) in enumerate(starts[:-1])}


def _window(rec: TaskRecord, stages: dict, name: str) -> np.ndarray:
    """Which samples lie in stage ``name`` (none if the user never reached it)."""
    t = np.asarray(rec.t)
    if name not in stages:
        return np.zeros(t.size, dtype=bool)
    a, b = stages[name]
    return (t >= a) & (t < b)


def task_metrics(rec: TaskRecord) -> TaskMetrics:
    """The metrics of one pick-and-place trial's record."""
    stages = _stage_times(rec)
    z = np.array([p[2] for p, _ in rec.object_world])
    lifted = z > rec.rest_height + 0.5 * rec.task.lift
    force = np.array([object_force(c) for c in rec.contacts])
    carry = _window(rec, stages, "carry")
    end_xy = np.asarray(rec.object_world[-1][0][:2])
    error = float(np.linalg.norm(end_xy - np.asarray(rec.target)))
    failure = _failure(rec, stages, z, lifted, error)
    opened = stages.get("open", (np.nan, np.nan))[1]
    return TaskMetrics(
        completed=failure == "", failure=failure,
        completion_time=float(opened - rec.t[0]) if failure == "" else float("nan"),
        drops=_drops(rec, stages, lifted), carry_tilt=_carry_tilt(rec, carry),
        carry_slip=_carry_slip(rec, carry),
        peak_grip_force=float(force.max(initial=0.0)), placement_error=error,
        accuracy=decision_accuracy(rec), actuator_work=rec.actuator_work)


def _failure(rec: TaskRecord, stages: dict, z, lifted, error: float) -> str:
    """The first failure mode the trial met (:data:`FAILURES`), or ""."""
    before_lift = _window(rec, stages, "descend") | _window(rec, stages, "close")
    if not any(object_force(c) > 0.0 for c, b in zip(rec.contacts, before_lift) if b):
        return FAILURES[0]
    lift = _window(rec, stages, "lift")
    if not lift.any() or not lifted[np.flatnonzero(lift)[-1]]:
        return FAILURES[1]
    put_down = _window(rec, stages, "put_down")
    if not put_down.any() or not lifted[np.flatnonzero(put_down)[0]]:
        return FAILURES[2]
    last = rec.contacts[-1]
    if object_force(last) > 0.0 or z[-1] > rec.rest_height + ON_TABLE:
        return FAILURES[3]
    if rec.spec.obj.shape != "sphere" and \
            _tilt(rec.object_world[0][1], rec.object_world[-1][1]) > UPRIGHT:
        return FAILURES[4]
    if error > rec.task.tolerance:
        return FAILURES[5]
    if any(f > 0.0 for _, b, f in last if b == TABLE_NAME) or any(
            b == rec.spec.obj.name for _, b, _ in last):
        return FAILURES[6]
    return ""


def _tilt(q0, q1) -> float:
    """How far [deg] the object's axis that was vertical at orientation ``q0`` (x, y, z,
    w) is from the vertical at ``q1``: its tilt, whatever its turn about the vertical."""
    up = (Rotation.from_quat(q1) * Rotation.from_quat(q0).inv()).apply([0.0, 0.0, 1.0])
    return float(np.degrees(np.arccos(np.clip(up[2], -1.0, 1.0))))


def _drops(rec: TaskRecord, stages: dict, lifted) -> int:
    """How often the object went from lifted to the table before the put-down."""
    carried = _window(rec, stages, "lift") | _window(rec, stages, "carry")
    z = np.array([p[2] for p, _ in rec.object_world])
    down = z < rec.rest_height + ON_TABLE
    count, was_lifted = 0, False
    for k in np.flatnonzero(carried):
        if lifted[k]:
            was_lifted = True
        elif was_lifted and down[k]:
            count, was_lifted = count + 1, False
    return count


def _carry_tilt(rec: TaskRecord, carry) -> float:
    """The object's largest tilt [deg] over the carry from its orientation at its start."""
    idx = np.flatnonzero(carry)
    if not idx.size:
        return float("nan")
    q0 = rec.object_world[idx[0]][1]
    return max(_tilt(q0, rec.object_world[k][1]) for k in idx)


def _carry_slip(rec: TaskRecord, carry) -> float:
    """The object's largest travel [m] in the palm's frame over the carry."""
    idx = np.flatnonzero(carry)
    if not idx.size or rec.object_in_palm[idx[0]] is None:
        return float("nan")
    p0 = rec.object_in_palm[idx[0]]
    return max(float(np.linalg.norm(rec.object_in_palm[k] - p0)) for k in idx)
