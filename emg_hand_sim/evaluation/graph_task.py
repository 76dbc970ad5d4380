"""A pick-and-place trial through the real node graph (``hand-eval --graph N`` on a task
suite): the main job's nodes as processes on simulated time, ``task_player`` playing the
user and the arm (the suite file's trial, as hand-eval numbers it), the EMG source on
its intent commands; the trial's record read back from the bag, and its agreement with
the same trial run in one process. Orchestrates processes and reads the bag; imports no
rclpy.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from emg_hand_sim.common.stamps import header_sec
from emg_hand_sim.evaluation.graph_trial import (TOPICS, GraphTrialError, add_decisions,
                                                 add_sample, check_runnable,
                                                 contacts_by_stamp, controller_args,
                                                 controller_states, in_palm, params,
                                                 source_args, state_sequence,
                                                 transitions_of)
from emg_hand_sim.evaluation.pick_and_place import TaskRecord, task_places
from emg_hand_sim.evaluation.task_metrics import TaskMetrics
from emg_hand_sim.evaluation.trial import TrialSpec

#: [Hz] the forearm follows the task player's path this fast on the graph (its poses come
#: stamped, so it tracks them without lag; its own dynamics smooth what the stream's
#: steps leave)
FOLLOW_FREQUENCY = 10.0
#: What the task's record needs of the bag.
TASK_TOPICS = TOPICS + ("/task/stage", "/hand/base_pose", "/arm/base_pose")


def check_task_runnable(spec: TrialSpec) -> None:
    """Raise :class:`GraphTrialError` for a task trial the graph's nodes cannot take: a
    task other than pick and place, and what :func:`check_runnable` refuses."""
    if spec.task != "pick_and_place":
        raise GraphTrialError(f"a '{spec.task}' trial: task_player plays pick_and_place")
    check_runnable(spec)


def task_node_args(spec: TrialSpec, suite_file: Path, trial: int) -> dict:
    """Each node's extra ROS arguments for trial ``trial`` of ``suite_file``."""
    obj, sim = spec.obj, spec.sim
    standing, _ = task_places(spec, spec.pick_and_place)
    return {
        "hand_sim": params(object_shape=obj.shape, object_size=tuple(obj.size),
                           object_mass=float(obj.mass), object_position=standing,
                           hand_length=sim.hand_length, hand_breadth=sim.hand_breadth,
                           friction=sim.contact.friction,
                           base_follow_frequency=FOLLOW_FREQUENCY),
        "emg_source": ["-p", "intent_source:=topic", *source_args(spec)],
        "grasp_controller": controller_args(spec),
        "task_player": params(suite_file=str(Path(suite_file).resolve()), trial=int(trial)),
    }


def run_graph_task(spec: TrialSpec, suite_file: Path, trial: int, out: Path) -> TaskRecord:
    """Run trial ``trial`` of ``suite_file`` (whose spec is ``spec``) through the node
    graph (its logs and bag in ``out``); its record."""
    from emg_hand_sim.forearm.recording import read_bag
    from emg_hand_sim.system.demo import run_graph
    check_task_runnable(spec)
    out.mkdir(parents=True, exist_ok=True)
    bag = run_graph(out, timeout=300.0, node_args=task_node_args(spec, suite_file, trial),
                    player=True)
    return task_record_from_bag(read_bag(bag, TASK_TOPICS), spec)


def _by_stamp(msgs: list, value) -> dict:
    return {header_sec(m.header): value(m) for _, m in msgs}


def _pose(m) -> tuple:
    p, o = m.pose.position, m.pose.orientation
    return np.array([p.x, p.y, p.z]), np.array([o.x, o.y, o.z, o.w])


def task_record_from_bag(msgs: dict, spec: TrialSpec) -> TaskRecord:
    """The trial's record from the graph's bag (``read_bag`` of :data:`TASK_TOPICS`), from
    the user's first stage on; the actuators' work is not in the bag (nan)."""
    standing, target = task_places(spec, spec.pick_and_place)
    rec = TaskRecord(spec, actuator_work=float("nan"), task=spec.pick_and_place,
                     rest_height=standing[2], target=target)
    rec.stages = sorted((header_sec(m.header), m.stage) for _, m in msgs["/task/stage"])
    t0 = rec.stages[0][0]
    stage_times = [t for t, _ in rec.stages]
    for _, m in msgs["/emg/intent"]:
        t = header_sec(m.header)
        k = int(np.searchsorted(stage_times, t, side="right")) - 1
        if k >= 0:
            rec.cues.append((t, rec.stages[k][1], m.intent))
    states = controller_states(msgs)
    stamps = [s for s, _, _ in states]
    rec.transitions = transitions_of(states, t0)
    contacts = contacts_by_stamp(msgs)
    objects = _by_stamp(msgs["/object/pose"], _pose)
    bases = _by_stamp(msgs["/hand/base_pose"], _pose)
    postures = []
    for _, m in msgs["/joint_states"]:
        t = header_sec(m.header)
        if t < t0 or t not in contacts or t not in objects or t not in bases:
            continue
        position = add_sample(rec, m, t, states, stamps, contacts[t])
        rec.object_world.append(objects[t])
        rec.base_world.append(bases[t][0])
        postures.append((position, objects[t][0], bases[t]))
    rec.object_in_palm = in_palm(postures, spec)
    add_decisions(rec, msgs)
    return rec


@dataclass
class TaskAgreement:
    """How a pick and place through the graph compares with the same trial in one
    process: the same outcome (completed, or the same failure mode) and the same
    controller states."""

    outcome_equal: bool
    states_equal: bool
    trial_states: list
    graph_states: list

    @property
    def agrees(self) -> bool:
        return self.outcome_equal and self.states_equal


def task_agreement(trial: TaskRecord, trial_m: TaskMetrics, graph: TaskRecord,
                   graph_m: TaskMetrics) -> TaskAgreement:
    """Whether the graph's trial ended alike and went through the same states."""
    s_trial, s_graph = state_sequence(trial), state_sequence(graph)
    return TaskAgreement(trial_m.failure == graph_m.failure, s_trial == s_graph,
                         s_trial, s_graph)
