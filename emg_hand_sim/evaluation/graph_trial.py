"""A trial through the real node graph (``hand-eval --graph N``): the main job's nodes as
processes on simulated time, the trial's task as the EMG source's scenario, its object,
user and controller as the nodes' parameters; its record read back from the bag, and
its agreement with the same trial run in one process. Orchestrates processes and reads
the bag; imports no rclpy."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import yaml

from emg_hand_sim.common.stamps import header_sec
from emg_hand_sim.evaluation.metrics import TrialMetrics
from emg_hand_sim.evaluation.trial import (TrialRecord, TrialSpec, palm_frame, phases,
                                           pose_offset)
from grasp_controller.state_machine import State

#: [N] and [1]: the hand's grip in the graph agrees with the trial's within the larger of
#: these. The graph's delays are its own, not the trial's fixed ones: its Hold comes
#: 0.1-0.2 s later, the digits meet the object elsewhere, and the tripod's hold force on
#: the box came out 24-25 % below the trial's (4.8 N against 6.4 N).
HOLD_FORCE_TOLERANCE = (0.5, 0.35)
#: The controller's parameters the node takes.
CONTROLLER_ARGS = ("threshold", "closing_speed", "closing_gain", "max_torque",
                   "flexed_torque", "flexing_rate", "preshape_speed", "slip_speed",
                   "slip_gain")
TOPICS = ("/emg/intent", "/grasp_controller/state", "/joint_states", "/hand/contacts",
          "/object/pose", "/sensing_vector")


class GraphTrialError(ValueError):
    """A trial the node graph cannot run; the message says which of its factors."""


def check_runnable(spec: TrialSpec) -> None:
    """Raise :class:`GraphTrialError` for a trial the graph's nodes cannot take: a pull
    (no node applies an outside load), a hand design other than the default."""
    base = TrialSpec()
    if spec.disturbance == "pull":
        raise GraphTrialError("a pull on the object: no node of the graph applies one")
    if spec.sim.tendon != base.sim.tendon:
        raise GraphTrialError("a hand design other than the default: the nodes take none")
    if spec.obj is None or spec.obj.shape not in ("box", "sphere"):
        raise GraphTrialError("an object other than a box or a sphere")


def scenario_of(spec: TrialSpec) -> dict:
    """The EMG source's scenario: the trial's phases, each its cue held for its duration."""
    return {"name": "trial", "loop": False, "steps": [
        {"intent": intent, "level": 0.0 if intent == "rest" else float(spec.level),
         "duration": float(duration)} for _, intent, duration in phases(spec)]}


def params(**values) -> list[str]:
    """ROS arguments setting each parameter to its value (a tuple as a list)."""
    out = []
    for name, value in values.items():
        out += ["-p", f"{name}:={list(value) if isinstance(value, tuple) else value}"]
    return out


def controller_args(spec: TrialSpec) -> list[str]:
    """The grasp controller's ROS arguments: the trial's controller parameters."""
    return params(**{f.name: float(getattr(spec.controller, f.name))
                     for f in fields(spec.controller) if f.name in CONTROLLER_ARGS})


def source_args(spec: TrialSpec) -> list[str]:
    """The EMG source's ROS arguments: the trial's synthetic forearm."""
    arm = spec.forearm
    return params(subject_seed=arm.subject_seed, session_seed=arm.session_seed,
                  noise_seed=arm.noise_seed or spec.seed,
                  electrode_shift_deg=float(arm.electrode_shift_deg),
                  amplifier_noise=float(arm.amplifier_noise))


def node_args(spec: TrialSpec, scenario: Path) -> dict:
    """Each node's extra ROS arguments for the trial."""
    obj, sim = spec.obj, spec.sim
    position = tuple(float(x) for x in np.asarray(obj.position) + pose_offset(spec))
    args = {
        "hand_sim": params(object_shape=obj.shape, object_size=tuple(obj.size),
                           object_mass=float(obj.mass), object_position=position,
                           hand_length=sim.hand_length, hand_breadth=sim.hand_breadth,
                           friction=sim.contact.friction),
        "emg_source": params(scenario_file=str(scenario)) + source_args(spec),
        "grasp_controller": controller_args(spec),
    }
    if spec.model_file:
        args["emg_classifier"] = params(model_file=spec.model_file)
    return args


def run_graph_trial(spec: TrialSpec, out: Path) -> TrialRecord:
    """Run the trial through the node graph (its logs and bag in ``out``); its record."""
    from emg_hand_sim.forearm.recording import read_bag
    from emg_hand_sim.system.demo import run_graph
    check_runnable(spec)
    out.mkdir(parents=True, exist_ok=True)
    scenario = out / "scenario.yaml"
    scenario.write_text(yaml.safe_dump(scenario_of(spec)))
    bag = run_graph(out, str(scenario), timeout=300.0, node_args=node_args(spec, scenario))
    return record_from_bag(read_bag(bag, TOPICS), spec)


def _phase_starts(msgs: dict, spec: TrialSpec) -> list:
    """(start [s], phase, intent) of each phase, timed from the selection cue's stamp (the
    source publishes "rest" from its first chunk, before its scenario begins)."""
    select = next(header_sec(m.header) for _, m in msgs["/emg/intent"]
                  if m.intent == f"select_{spec.grasp}")
    plan = phases(spec)
    start, out = select - plan[0][2], []
    for name, intent, duration in plan:
        out.append((start, name, intent))
        start += duration
    return out


def record_from_bag(msgs: dict, spec: TrialSpec) -> TrialRecord:
    """The trial's record from the graph's bag (``read_bag`` of :data:`TOPICS`), on the
    hand's joint states from the scenario's start; the actuators' work is not in the bag
    (nan)."""
    rec = TrialRecord(spec, actuator_work=float("nan"))
    rec.cues = _phase_starts(msgs, spec)
    t0 = rec.cues[0][0]
    states = controller_states(msgs)
    stamps = [s for s, _, _ in states]
    rec.transitions = transitions_of(states, t0)
    contacts = contacts_by_stamp(msgs)
    objects = {header_sec(m.header): (m.pose.position.x, m.pose.position.y, m.pose.position.z)
               for _, m in msgs["/object/pose"]}
    postures = []
    for _, m in msgs["/joint_states"]:
        t = header_sec(m.header)
        if t < t0 or t not in contacts:
            continue
        position = add_sample(rec, m, t, states, stamps, contacts[t])
        postures.append((position, objects.get(t), None))
    rec.object_in_palm = in_palm(postures, spec)
    add_decisions(rec, msgs)
    return rec


def controller_states(msgs: dict) -> list:
    """The controller's messages in the bag as (stamp [s], state, grasp), in time order."""
    return sorted((header_sec(m.header), State(m.state).name, m.grasp)
                  for _, m in msgs["/grasp_controller/state"])


def contacts_by_stamp(msgs: dict) -> dict:
    """The hand's contacts in the bag, by stamp [s]: (body_a, body_b, normal force)."""
    return {header_sec(m.header): [(c.body_a, c.body_b, c.normal_force) for c in m.contacts]
            for _, m in msgs["/hand/contacts"]}


def add_decisions(rec: TrialRecord, msgs: dict) -> None:
    """The record's decisions from the bag's sensing vectors: each window's end, its
    decision and the intent of the cue it falls in (none before the first cue)."""
    cue_times = np.array([t for t, _, _ in rec.cues])
    for _, m in msgs["/sensing_vector"]:
        end = header_sec(m.header)
        k = int(np.searchsorted(cue_times, end, side="right")) - 1
        if k >= 0:
            rec.decisions.append((end, m.decision, rec.cues[k][2]))


def add_sample(rec: TrialRecord, joints, t: float, states: list, stamps: list,
               contacts: list) -> dict:
    """The record's sample at ``t`` [s] from the joint states ``joints``: the controller's
    state and grasp then (``states``: its messages' (stamp, state, grasp), ``stamps``
    theirs), the contacts, the wrist; the joint positions by name."""
    k = int(np.searchsorted(stamps, t, side="right")) - 1
    position = dict(zip(joints.name, joints.position))
    rec.t.append(t)
    rec.state.append(states[k][1] if k >= 0 else State.NEUTRAL.name)
    rec.grasp.append(states[k][2] if k >= 0 else "")
    rec.contacts.append(contacts)
    rec.wrist.append(float(position.get("wrist_rotation", 0.0)))
    return position


def in_palm(postures: list, spec: TrialSpec) -> list:
    """Each (joint positions, object position in the world or None, forearm pose or None)
    as the object's position in the palm's frame (None without one), the palm posed by
    the joint positions and the forearm's pose (position, orientation; None: mounted) in
    a simulation of the same hand."""
    from emg_hand_sim.simulator.simulation import HandSimulation
    sim = HandSimulation(spec.sim, obj=None)
    try:
        palm, names, out = sim.link_index["palm"], set(sim.joint_names), []
        for position, obj, base in postures:
            if obj is None:
                out.append(None)
                continue
            if base is not None:
                sim.set_base(*base)
            sim.set_joint_positions({j: q for j, q in position.items() if j in names})
            out.append(palm_frame(sim.link_states()[palm], obj))
        return out
    finally:
        sim.close()


def state_sequence(rec: TrialRecord) -> list[str]:
    """The controller's states in the order it went through them: its transitions, so
    that a state briefer than the record's sampling counts too."""
    return [s for _, s in rec.transitions]


def transitions_of(states: list, t0: float) -> list:
    """(t, state) of each state the controller entered from ``t0`` [s] on (``states``:
    its messages' (stamp, state, grasp), in time order), the one it was in at ``t0``
    first."""
    before = [state for t, state, _ in states if t <= t0]
    out = [(t0, before[-1] if before else State.NEUTRAL.name)]
    for t, state, _ in states:
        if t > t0 and out[-1][1] != state:
            out.append((t, state))
    return out


@dataclass
class Agreement:
    """How a trial through the graph compares with the same trial in one process."""

    states_equal: bool
    success_equal: bool
    hold_force_within: bool
    trial_states: list
    graph_states: list

    @property
    def agrees(self) -> bool:
        return self.states_equal and self.success_equal and self.hold_force_within


def agreement(trial: TrialRecord, trial_m: TrialMetrics, graph: TrialRecord,
              graph_m: TrialMetrics) -> Agreement:
    """Whether the graph's trial went through the same states, succeeded alike and held
    within :data:`HOLD_FORCE_TOLERANCE`."""
    a, b = trial_m.hold_force, graph_m.hold_force
    absolute, relative = HOLD_FORCE_TOLERANCE
    within = math.isfinite(a) and math.isfinite(b) and abs(a - b) <= max(
        absolute, relative * max(abs(a), abs(b)))
    s_trial, s_graph = state_sequence(trial), state_sequence(graph)
    return Agreement(s_trial == s_graph, trial_m.success == graph_m.success, within,
                     s_trial, s_graph)
