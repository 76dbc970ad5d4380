"""The pick-and-place task: the object stands on the table; the arm carries the hand to it
as the grasp's approach takes it, the user selects the grasp and closes the hand, the arm
lifts the object, carries it, puts it down, the user opens the hand and the arm withdraws.
The same closed loop as a grasp trial (:class:`~emg_hand_sim.evaluation.trial.TrialLoop`:
the user's EMG, the features, the classifier, the controller, the hand), with the arm
moving the forearm on minimum-jerk segments (:mod:`emg_hand_sim.arm.minimum_jerk`). Pure
Python, no rclpy.

The user is scripted but waits for what it can see: each stage ends on an event (the arm
arrived, the controller holds, the hand is open), not at a fixed time, and the user gives
up a stage after ``stage_timeout``. :class:`ScriptedUser` takes an :class:`Observation`
every chunk of EMG (25 ms) and answers with its intent and the arm's next movement: the
interface a user with perception delays and corrections plugs into.

The hand's pose over the object is the grasp's approach
(:class:`~emg_hand_sim.evaluation.task_spec.Approach`): the mounted hand with the object
where ``at`` puts it, turned by the approach's roll and pitch about the object
(:func:`grasp_pose`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np
from scipy.spatial.transform import Rotation

from emg_hand_sim.arm.minimum_jerk import ArmPath
from emg_hand_sim.evaluation.task_player import (Move, Observation, Seen, TaskPlayer,
                                                 intent_level, touches_table)
from emg_hand_sim.evaluation.task_spec import Approach, PickAndPlace
from emg_hand_sim.evaluation.trial import TrialLoop, TrialRecord, TrialSpec, pose_offset
from emg_hand_sim.simulator.scene import ObjectSpec

#: The controller's states in which the hand holds what it closed on.
HOLDING = ("HOLD", "SQUEEZE", "EXTEND")
#: [s] how long the user holds a selection cue, and waits for the preshape after it
SELECT_CUE, PRESHAPE_WAIT = 0.6, 1.0
#: [s] the user rests this long at the end, the hand withdrawn
SETTLE = 0.5


class Goal(NamedTuple):
    """What the user knows of the task: where the object is to go and how it stands."""

    target: tuple           # [m] where it is to be placed (x, y)
    rest_height: float      # [m] its centre's height standing on the table
    back: np.ndarray        # the unit vector out of the palm, away from the object


@dataclass
class TaskRecord(TrialRecord):
    """A grasp trial's record and the task's: each stage's start, the object's and the
    forearm's world positions at the hand's state rate."""

    task: PickAndPlace = field(default_factory=PickAndPlace)
    stages: list = field(default_factory=list)          # (t, stage)
    object_world: list = field(default_factory=list)    # (position, orientation)
    base_world: list = field(default_factory=list)      # forearm position [m]
    in_bullet: list = field(default_factory=list)       # Bullet steps the object (near
    #                                                     the table), not the model
    rest_height: float = 0.0        # [m] the object's centre standing on the table
    target: tuple = ()              # [m] where it is to be placed (x, y)


def resting_height(obj: ObjectSpec, table_height: float) -> float:
    """The height [m] of the object's centre standing on the table (its size as it
    stands: half extents in the world's x, y, z, or its radius)."""
    return table_height + (obj.size[0] if obj.shape == "sphere" else obj.size[2])


def hand_turn(approach: Approach) -> Rotation:
    """The turn from the mounted hand (palm up, the fingers along the world's x) to the
    hand over the object: the approach's roll about x, then its pitch (the fingers down)
    about the world's y."""
    return Rotation.from_euler("y", math.radians(approach.pitch)) * \
        Rotation.from_euler("x", math.radians(approach.roll))


def grasp_pose(object_position, approach: Approach, mount_pos, mount_rot) -> tuple:
    """The forearm's pose (position, orientation) that puts the object's centre at
    ``object_position`` [m] where the approach has it against the hand
    (:attr:`Approach.at`), the mounted hand turned as the approach takes it
    (:func:`hand_turn`)."""
    turn = hand_turn(approach)
    rot = turn * Rotation.from_matrix(mount_rot)
    pos = np.asarray(object_position) + turn.apply(np.asarray(mount_pos) -
                                                   np.asarray(approach.at))
    return pos, rot.as_quat()


def stage_over(stage: str, obs: Observation, elapsed: float, grasp: str,
               timeout: float) -> bool:
    """Whether a user's stage has met its event ``elapsed`` [s] into it (or the user gives
    it up after ``timeout`` [s]): the arm arrived, and for the reach the grasp selected
    and the preshape given its time; Hold for the close, Neutral for the open."""
    if elapsed > timeout:
        return True
    if stage == "reach":
        return obs.arrived and obs.grasp == grasp and elapsed >= SELECT_CUE + PRESHAPE_WAIT
    if stage == "close":
        return obs.state in HOLDING
    if stage == "open":
        return obs.state == "NEUTRAL"
    if stage == "settle":
        return elapsed >= SETTLE
    return obs.arrived


def stage_intent(stage: str, obs: Observation, elapsed: float, grasp: str) -> str:
    """A user's intent ``elapsed`` [s] into its stage: the grasp's selection cue at the
    reach's start, close until the controller holds, open until it opens, else rest."""
    if stage == "reach" and elapsed < SELECT_CUE:
        return f"select_{grasp}"
    if stage == "close" and obs.state not in HOLDING:
        return "hand_close"
    if stage == "open" and obs.state not in ("NEUTRAL", "OPENING"):
        return "hand_open"
    return "rest"


class ScriptedUser:
    """The user of the task: a script of stages, each ended by an event it sees."""

    def __init__(self, task: PickAndPlace, grasp: str, poses: dict, goal: Goal):
        self.task, self.grasp, self.poses, self.goal = task, grasp, poses, goal
        self.stages = ["reach", "descend", "close", "lift", "carry", "put_down", "open",
                       "withdraw", "settle"]
        self.index, self.started, self.moved, self.stopped = -1, 0.0, False, False
        self.done = False

    @property
    def stage(self) -> str:
        """The stage the user is in ("" before the first, "done" after the last)."""
        return "done" if self.done else self.stages[self.index] if self.index >= 0 else ""

    def act(self, obs: Observation) -> tuple[str, Move | None]:
        """The user's intent now and the arm's next movement (None: none new)."""
        if self.index < 0 or stage_over(self.stage, obs, obs.t - self.started, self.grasp,
                                        self.task.stage_timeout):
            self.index += 1
            self.started, self.moved, self.stopped = obs.t, False, False
            if self.index == len(self.stages):
                self.done, self.index = True, len(self.stages) - 1
                return "rest", None
        move = None
        if not self.moved:
            move, self.moved = self._move(self.stage, obs), True
        elif self.stage == "put_down" and obs.on_table and not obs.arrived \
                and not self.stopped:
            move, self.stopped = Move((), 0.0, stop=True), True
        return stage_intent(self.stage, obs, obs.t - self.started, self.grasp), move

    def _move(self, stage: str, obs: Observation) -> Move | None:
        """The arm's movement that starts a stage: to the task's poses up to the lift,
        then from what the user sees: the object carried until it is above the target,
        lowered until it stands on the table (stopped short if the object or the hand
        touches it first, :meth:`act`), the hand drawn back out of the palm's way."""
        task, p = self.task, self.poses
        moves = {"reach": (p["approach"], task.reach_speed),
                 "descend": (p["grasp"], task.slow_speed),
                 "lift": (p["lifted"], task.slow_speed)}
        if stage in moves:
            return Move(*moves[stage])
        if stage not in ("carry", "put_down", "withdraw"):
            return None
        arm, orn = np.asarray(obs.arm[0], float), obs.arm[1]
        obj = np.asarray(obs.obj, float)
        if stage == "carry":
            shift = np.array([*(np.asarray(self.goal.target) - obj[:2]), 0.0])
            return Move((arm + shift, orn), task.reach_speed)
        if stage == "put_down":
            down = np.array([0.0, 0.0, obj[2] - self.goal.rest_height])
            return Move((arm - down, orn), task.slow_speed)
        return Move((arm + task.standoff * self.goal.back, orn), task.slow_speed)


def task_poses(task: PickAndPlace, grasp: tuple, back: np.ndarray) -> dict:
    """The forearm's poses of the task up to the lift, from its grasp pose ``grasp``,
    ``back`` the unit vector out of the palm away from the object: the start, the
    approach (``task.standoff`` back from the grasp), the grasp, lifted."""
    pos, orn = grasp
    approach = pos + task.standoff * back
    return {"start": (approach + np.asarray(task.start), orn), "approach": (approach, orn),
            "grasp": (pos, orn), "lifted": (pos + np.array([0.0, 0.0, task.lift]), orn)}


def task_places(spec: TrialSpec, task: PickAndPlace) -> tuple[tuple, tuple]:
    """Where the trial's object stands on the table (its centre [m], at the trial's pose
    offset) and where it is to be placed (x, y)."""
    xy = np.asarray(task.object_xy) + pose_offset(spec)[:2]
    standing = (float(xy[0]), float(xy[1]), resting_height(spec.obj, spec.sim.table_height))
    return standing, tuple(float(v) for v in xy + np.asarray(task.carry))


def approach_poses(task: PickAndPlace, standing, mount_pos, mount_rot) -> tuple[dict, np.ndarray]:
    """The task's poses (:func:`task_poses`) for its approach to the object standing at
    ``standing`` [m], the hand mounted at ``mount_pos``, ``mount_rot``; and the unit vector
    out of the palm, away from the object."""
    back = -hand_turn(task.approach).apply([0.0, 0.0, 1.0])
    return task_poses(task, grasp_pose(standing, task.approach, mount_pos, mount_rot),
                      back), back


class TaskLoop(TrialLoop):
    """The closed loop of one pick-and-place trial; :meth:`run` steps it to the end."""

    def __init__(self, spec: TrialSpec, task: PickAndPlace = PickAndPlace()):
        standing, target = task_places(spec, task)
        self._start(spec, task, standing)
        self.user = ScriptedUser(task, spec.grasp, self.poses,
                                 Goal(target, standing[2], self.back))
        self.player = TaskPlayer(self.user, self.path)
        self.record = TaskRecord(spec, task=task, rest_height=standing[2], target=target)

    def _start(self, spec: TrialSpec, task: PickAndPlace, standing: tuple) -> None:
        """The trial's loop with the object standing at ``standing`` [m], the task's poses
        for its approach, and the arm at the start."""
        obj = spec.obj
        super().__init__(replace(spec, pose_offset=0.0, obj=ObjectSpec(
            obj.shape, obj.size, obj.mass, standing, obj.name)))
        chain = self.sim.chain
        self.task = task
        self.poses, self.back = approach_poses(task, standing, chain.mount_pos,
                                               chain.mount_rot)
        self.path = ArmPath(self.poses["start"])
        self.sim.set_base(*self.path.state(0.0))

    def run(self) -> TaskRecord:
        """The task from the start to the user's last stage; the record."""
        sim = self.sim
        self._rates()
        intent = "rest"
        try:
            rest_set = None     # (the path's end, the resets) the forearm was set at rest at
            while not self.user.done:
                if self.step_index % self.chunk_steps == 0:
                    intent = self._user_acts(intent)
                at_rest = (self.path.t_end, sim.resets) if sim.time >= self.path.t_end else None
                if at_rest is None or at_rest != rest_set:
                    self.sim.set_base(*self.path.state(sim.time))
                    rest_set = at_rest
                self.step(intent)
        finally:
            self.record.resets = sim.resets
            sim.close()
        return self.record

    def _user_acts(self, intent: str) -> str:
        """The user's turn (every chunk): its intent, and the arm's next movement."""
        sim = self.sim
        obj = sim.object_pose()[0]
        on_table = touches_table(obj[2], self.record.rest_height,
                                 [(c.body_b, c.normal_force) for c in sim.contacts])
        turn = self.player.turn(sim.time, Seen(
            self.controller.sm.state.name, self.controller.sm.grasp or "", tuple(obj),
            on_table, sim.lowest_point()))
        if turn.new_stage:
            self.record.stages.append((sim.time, turn.stage))
        if turn.new_intent:
            self.record.cues.append((sim.time, turn.stage, turn.intent))
            self.forearm.set_intent(turn.intent, intent_level(turn.intent, self.spec.level))
        return turn.intent

    def _sample_hand(self) -> None:
        """The grasp trial's sample and the task's: the object's and forearm's poses."""
        super()._sample_hand()
        p, q = self.sim.object_pose()
        self.record.object_world.append((p, q))
        self.record.base_world.append(self.sim.data.base_pos.copy())
        body = self.sim.object_body
        self.record.in_bullet.append(body is None or body.in_bullet)


def run_task(spec: TrialSpec, task: PickAndPlace = PickAndPlace()) -> TaskRecord:
    """Run one pick-and-place trial; its record."""
    return TaskLoop(spec, task).run()
