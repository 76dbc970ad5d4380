"""One grasp trial: a closed loop on simulated time through the modules the nodes use
(pure Python, no rclpy).

The synthetic forearm makes the user's EMG from the task's cues, in chunks as
``emg_source`` publishes them; the feature pipeline (``emg_features``) turns them into
windows; the classifier model and the sensing vector builder (``emg_classifier``) decide;
the grasp controller (``grasp_controller``) answers every sensing vector and runs at its
own rate on the hand's sampled state; the hand simulation (``hand_sim``) takes the
commands. Between the stages, messages arrive a transport delay later (default: the
pipeline's measured figures, ``docs/benchmarks.md``). Everything is deterministic for the
trial's seed.

The task: rest, select the grasp, rest (the preshape), close, hold, then a disturbance
while holding (by default the user rotates the wrist 90 degrees, so that gravity pulls
the object sideways; or a pull of a given force on the object), hold, open, rest.
:func:`~emg_hand_sim.evaluation.metrics.trial_metrics` turns the record into metrics.
"""
from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field, fields, replace

import numpy as np
import yaml

from emg_classifier.model import ClassifierModel
from emg_classifier.pipeline import FeaturePipeline, PipelineConfig
from emg_classifier.sensing import SensingVectorBuilder
from emg_hand_sim.common.paths import config_dir, config_path
from emg_hand_sim.evaluation.task_spec import TASKS, BoxAndBlocks, PickAndPlace
from emg_hand_sim.forearm.synthesis import ForearmConfig, SyntheticForearm
from emg_hand_sim.simulator.geometry import quats_to_matrices
from emg_hand_sim.simulator.simulation import HandSimulation, ObjectSpec, SimConfig
from grasp_controller.controller import ControllerParams, GraspController, Inputs
from grasp_controller.feedback import ObjectSpeed, digit_object_forces
from grasp_controller.grasps import load_grasps

DISTURBANCES = ("wrist_rotation", "pull", "none")
#: [rad] the wrist rotation of the default disturbance (or to the end of the joint's range,
#: 80 degrees of pronation for the default hand)
WRIST_TURN = math.pi / 2


@dataclass(frozen=True)
class TrialTiming:
    """The task's phases [s] (multiples of the 25 ms chunk, so that cues fall on chunks)."""

    rest: float = 1.0               # before the selection cue
    select: float = 0.6             # the selection contraction
    preshape: float = 1.0           # rest while the hand takes the preshape
    close: float = 0.6              # the close contraction
    hold: float = 1.5               # rest, holding, before the disturbance
    disturbance: float = 2.5        # at most (the wrist turn ends at 90 degrees)
    settle: float = 1.0             # rest, holding, after it: success is judged at its end
    open: float = 0.8               # the open contraction
    end: float = 1.0                # rest


@dataclass(frozen=True)
class StageDelays:
    """Transport delays [s] between the stages (the measured medians at SCHED_FIFO)."""

    features: float = 0.0008        # raw chunk -> features window
    classifier: float = 0.0008      # features window -> sensing vector
    controller: float = 0.0008      # sensing vector -> the controller's answer
    command: float = 0.0001         # the command's last hop to the hand


@dataclass(frozen=True)
class Rates:
    """The graph's rates: the source's chunk, the controller's timer, the hand's state."""

    chunk_samples: int = 25
    controller: float = 100.0       # [Hz]
    hand_state: float = 100.0       # [Hz] joint states, contacts, object pose


@dataclass(frozen=True)
class TrialSpec:
    """Everything a trial varies."""

    grasp: str = "lateral"
    obj: ObjectSpec = field(default_factory=ObjectSpec)
    pose_offset: float = 0.0        # [m] the object's position offset, uniform per axis
    forearm: ForearmConfig = field(default_factory=ForearmConfig)
    level: float = 0.6              # [1] the cues' contraction level
    disturbance: str = "wrist_rotation"
    pull: tuple = (0.0, 0.0, 1.0)   # [N] the force on the object of a "pull"
    seed: int = 0
    model_file: str = ""            # "" : the default model
    controller: ControllerParams = field(default_factory=ControllerParams)
    sim: SimConfig = field(default_factory=SimConfig)
    timing: TrialTiming = field(default_factory=TrialTiming)
    delays: StageDelays = field(default_factory=StageDelays)
    rates: Rates = field(default_factory=Rates)
    task: str = "grasp"             # the task (task_spec.TASKS)
    pick_and_place: PickAndPlace = field(default_factory=PickAndPlace)
    box_and_blocks: BoxAndBlocks = field(default_factory=BoxAndBlocks)

    def __post_init__(self):
        if self.disturbance not in DISTURBANCES:
            raise ValueError(f"disturbance '{self.disturbance}': one of {DISTURBANCES}")
        if self.task not in TASKS:
            raise ValueError(f"task '{self.task}': one of {TASKS}")


@dataclass
class TrialRecord:
    """What a trial recorded, at the hand's state rate unless said."""

    spec: TrialSpec
    cues: list = field(default_factory=list)        # (t, phase, intent)
    t: list = field(default_factory=list)
    state: list = field(default_factory=list)       # the controller's state name
    transitions: list = field(default_factory=list)  # (t, state) each state the
    #                                                  controller entered, when it did
    grasp: list = field(default_factory=list)       # the controller's grasp
    object_in_palm: list = field(default_factory=list)  # object position, palm frame [m]
    contacts: list = field(default_factory=list)    # (body_a, body_b, normal force) triples
    wrist: list = field(default_factory=list)       # wrist rotation [rad]
    decisions: list = field(default_factory=list)   # (window end, decision, intent then)
    actuator_work: float = 0.0                      # [J] positive work of the actuators
    resets: int = 0


def pose_offset(spec: TrialSpec) -> np.ndarray:
    """The object's position offset [m] of the trial's seed."""
    rng = np.random.default_rng([spec.seed, 101])
    return rng.uniform(-spec.pose_offset, spec.pose_offset, 3)


def palm_frame(palm, position) -> np.ndarray:
    """A world ``position`` [m] in the palm's frame, the palm's link row ``palm``
    (:data:`~emg_hand_sim.simulator.chain.LINK_ROW`) giving its pose."""
    R = quats_to_matrices(palm[None, 17:21])[0]
    return R.T @ (np.asarray(position) - palm[14:17])


def phases(spec: TrialSpec) -> list:
    """The task's phases: (name, intent, duration [s])."""
    t = spec.timing
    return [("rest", "rest", t.rest), ("select", f"select_{spec.grasp}", t.select),
            ("preshape", "rest", t.preshape), ("close", "hand_close", t.close),
            ("hold", "rest", t.hold),
            ("disturbance", "wrist_pronation" if spec.disturbance == "wrist_rotation"
             else "rest", t.disturbance),
            ("settle", "rest", t.settle), ("open", "hand_open", t.open),
            ("end", "rest", t.end)]


def node_parameters(node: str) -> dict:
    """A node's parameters as its file in ``config/`` sets them."""
    with open(config_dir() / f"{node}.yaml", encoding="utf-8") as f:
        return yaml.safe_load(f)[node]["ros__parameters"]


def _fields_of(cls, params: dict) -> dict:
    return {f.name: params[f.name] for f in fields(cls) if f.name in params}


class TrialLoop:
    """The closed loop of one trial; :meth:`run` steps it to the task's end."""

    def __init__(self, spec: TrialSpec):
        self.spec = spec
        obj = spec.obj
        if obj is not None:
            position = tuple(np.asarray(obj.position) + pose_offset(spec))
            obj = ObjectSpec(obj.shape, obj.size, obj.mass, position, obj.name)
        self.sim = HandSimulation(spec.sim, obj)
        # The trial's own realisation of the user's EMG within the session (its seed),
        # unless the trial names one.
        arm = spec.forearm
        self.forearm = SyntheticForearm(arm if arm.noise_seed
                                        else replace(arm, noise_seed=spec.seed))
        self.pipeline = FeaturePipeline(PipelineConfig(**_fields_of(
            PipelineConfig, node_parameters("emg_features"))))
        cls = node_parameters("emg_classifier")
        self.model = ClassifierModel.load(config_path(spec.model_file, "default_model.json"))
        self.builder = SensingVectorBuilder(self.model, cls["vote_window"],
                                            cls["rejection_threshold"], cls["initial_grasp"],
                                            cls["grasp_confirm"])
        self.stream_checked = False   # the features matched the model, as the node checks
        grasps = load_grasps(config_path("", "grasps.yaml"), self.sim.model,
                             spec.controller.max_torque)
        self.controller = GraspController(grasps, spec.controller, hand=self.sim.model,
                                          bond_graphs=self.sim.digits)
        self.record = TrialRecord(spec)
        self.events = []            # (due time, order, kind, payload)
        self.order = 0
        self.sensing = None         # the latest sensing vector the controller has
        self.sensing_time = None
        self.hand_state = {}        # the latest sampled joint states, contacts, speed
        self.state_time = None
        self.speed = ObjectSpeed()
        self.palm = self.sim.link_index["palm"]

    def schedule(self, due: float, kind: str, payload) -> None:
        """Deliver ``payload`` to its stage ``kind`` at simulated time ``due``."""
        heapq.heappush(self.events, (due, self.order, kind, payload))
        self.order += 1

    # ------------------------------------------------------------------ the loop
    def run(self) -> TrialRecord:
        """Every phase of the task, in order; the record."""
        sim = self.sim
        self._rates()
        try:
            for name, intent, duration in phases(self.spec):
                self._phase(name, intent, duration)
        finally:
            self.record.resets = sim.resets
            sim.close()
        return self.record

    def _rates(self) -> None:
        """The loop's rates as physics steps: a chunk of EMG, the hand's state, the
        controller's timer; the step count from 0."""
        dt, rates = self.sim.dt, self.spec.rates
        self.chunk_steps = round(rates.chunk_samples / self.forearm.cfg.sample_rate / dt)
        self.state_steps = round(1.0 / (rates.hand_state * dt))
        self.control_steps = round(1.0 / (rates.controller * dt))
        self.step_index = 0

    def _phase(self, name: str, intent: str, duration: float) -> None:
        """Step through one phase of the task with the user's intent ``intent``."""
        sim, spec = self.sim, self.spec
        level = spec.level if intent != "rest" else 0.0
        self.record.cues.append((sim.time, name, intent))
        self.forearm.set_intent(intent, level)
        if name == "disturbance" and spec.disturbance == "pull":
            sim.set_object_load(spec.pull)
        wrist = sim.joint_names.index("wrist_rotation")
        turn_to = min(sim.joint_states()[0][wrist] + WRIST_TURN,
                      sim.model.joint("wrist_rotation").upper) - 1e-3
        for _ in range(round(duration / sim.dt)):
            if (self.step_index % self.chunk_steps == 0 and name == "disturbance"
                    and spec.disturbance == "wrist_rotation"
                    and sim.joint_states()[0][wrist] >= turn_to):
                break
            self.step(intent)
        sim.set_object_load(None)

    def step(self, intent: str) -> None:
        """One physics step of the loop: the forearm's next chunk of EMG when one is due
        (the user's ``intent`` the one it was set to), the messages due delivered, the
        hand sampled and the controller run at their rates, the hand stepped."""
        if self.step_index % self.chunk_steps == 0:
            self._emg_chunk(intent)
        self._deliver()
        if self.step_index % self.state_steps == 0:
            self._sample_hand()
        if self.step_index % self.control_steps == 0:
            self._control()
        self._add_work()
        self.sim.step()
        self.step_index += 1

    def _emg_chunk(self, intent: str) -> None:
        """The forearm's next chunk; it reaches the features stage once its last sample is
        due, a transport delay later."""
        n = self.spec.rates.chunk_samples
        t_first = self.sim.time
        data = self.forearm.generate(n)
        due = t_first + self.chunk_steps * self.sim.dt + self.spec.delays.features
        self.schedule(due, "chunk", (t_first, data, intent))

    def _deliver(self) -> None:
        """Hand every message due by now to its stage."""
        now = self.sim.time + 1e-12
        while self.events and self.events[0][0] <= now:
            _, _, kind, payload = heapq.heappop(self.events)
            if kind == "chunk":
                self._features(*payload)
            elif kind == "sensing":
                self.sensing, self.sensing_time = payload, self.sim.time
                self._control()
            else:
                self._command(payload)

    def _features(self, t_first: float, data: np.ndarray, intent: str) -> None:
        """The feature pipeline and the classifier on one chunk."""
        cfg, d = self.forearm.cfg, self.spec.delays
        names = tuple(f"ch{i}" for i in range(cfg.channels))
        sequence = round(t_first * cfg.sample_rate) // self.spec.rates.chunk_samples
        for w in self.pipeline.process(cfg.sample_rate, names, data.shape[0], data.ravel(),
                                       t_first, sequence):
            if not self.stream_checked:
                p = self.pipeline
                self.model.check_stream(p.feature_names, names, p.window / cfg.sample_rate,
                                        p.increment / cfg.sample_rate, cfg.sample_rate)
                self.stream_checked = True
            sv = self.builder.update(w.values)
            self.record.decisions.append((w.end_time, sv.decision, intent))
            self.schedule(self.sim.time + d.classifier, "sensing", sv)

    def _sample_hand(self) -> None:
        """The hand's state as ``hand_sim`` publishes it, and the record's row."""
        sim, rec = self.sim, self.record
        pos, vel, _ = sim.joint_states()
        contacts = [(c.body_a, c.body_b, c.normal_force) for c in sim.contacts]
        self.hand_state = dict(position=dict(zip(sim.joint_names, pos)),
                               velocity=dict(zip(sim.joint_names, vel)),
                               force=digit_object_forces(sim.model, contacts))
        self.state_time = sim.time
        rec.t.append(sim.time)
        rec.contacts.append(contacts)
        rec.wrist.append(float(pos[sim.joint_names.index("wrist_rotation")]))
        rec.state.append(self.controller.sm.state.name)
        rec.grasp.append(self.controller.sm.grasp)
        p, _ = sim.object_pose()
        if p is None:
            rec.object_in_palm.append(None)
            return
        # The object's speed against the forearm, as the hand's own sensing sees it (for
        # the mounted hand, the world's).
        base_pos, R = sim.data.base_pos, sim.data.base_rot
        self.hand_state["speed"] = self.speed.update(sim.time, R.T @ (p - base_pos))
        rec.object_in_palm.append(palm_frame(sim.link_states()[self.palm], p))

    def _control(self) -> None:
        """The controller on its latest inputs; its command reaches the hand a transport
        delay later."""
        sv, hs = self.sensing, self.hand_state
        inp = Inputs.of(self.sim.time, sv, self.sensing_time, self.state_time,
                        hs.get("position", {}), hs.get("velocity", {}), hs.get("force", {}),
                        hs.get("speed"))
        cmd = self.controller.update(inp)
        state, transitions = self.controller.sm.state.name, self.record.transitions
        if not transitions or transitions[-1][1] != state:
            transitions.append((self.sim.time, state))
        d = self.spec.delays
        self.schedule(self.sim.time + d.controller + d.command, "command", cmd)

    def _command(self, cmd) -> None:
        """An actuator command applied to the hand, as ``hand_sim`` applies it."""
        for digit, torque in cmd.actuator_torque.items():
            self.sim.set_actuator_torque(digit, torque)
        for joint, mode, position, velocity in cmd.joints:
            self.sim.set_joint_target(joint, mode, position, velocity)

    def _add_work(self) -> None:
        """The actuators' positive work over the coming step: each one's power (its torque
        times its speed) while it drives its digit."""
        self.record.actuator_work += self.sim.dt * self.sim.actuator_drive_power()


def run_trial(spec: TrialSpec) -> TrialRecord:
    """Run one trial; its record."""
    return TrialLoop(spec).run()
