"""A task's user and the arm it moves, as one player: every chunk of EMG it takes what the
user sees of the hand and the object, lets the user act on it (its intent, its next
movement) and moves the arm's path on. The in-process task loop and the ``task_player``
node play a task through it alike; the loop sees the simulation, the node its topics.
Pure Python, no rclpy.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from emg_hand_sim.arm.minimum_jerk import ArmPath, BaseState, duration_for
from emg_hand_sim.simulator.contact_model import TABLE_NAME

#: [m] a movement shorter than this is none
NO_MOVE = 1e-9
#: [s] the arm, stopped short, comes to rest within this
STOP_TIME = 0.1
#: [m] the object's centre within this of its resting height: it touches the table
TOUCHING = 0.002


class Observation(NamedTuple):
    """What the user sees, at time ``t`` [s]."""

    t: float
    arrived: bool           # the arm has finished its movement
    state: str              # the controller's state
    grasp: str              # the controller's grasp
    arm: tuple = ()         # the forearm's pose now (position [m], orientation x, y, z, w)
    obj: tuple = ()         # the object's centre now [m] (x, y, z)
    on_table: bool = False  # the object, or the hand, touches the table
    hand_bottom: float = float("nan")   # [m] the height of the hand's lowest point


class Move(NamedTuple):
    """The arm's next movement: to ``pose`` (position, orientation) at ``peak_speed``;
    or, ``stop``, the movement under way stopped short."""

    pose: tuple
    peak_speed: float
    stop: bool = False


class Seen(NamedTuple):
    """What the user sees of the hand and the object at a turn."""

    state: str                      # the controller's state
    grasp: str                      # the controller's grasp ("" for none)
    obj: tuple                      # the object's centre [m] (x, y, z)
    on_table: bool                  # the object, or the hand, touches the table
    hand_bottom: float = float("nan")   # [m] the height of the hand's lowest point
    hand_there: bool = True         # the forearm is where the arm's path has it


class Turn(NamedTuple):
    """What a turn gave: the user's intent, and whether it and the stage are new."""

    intent: str
    stage: str
    new_intent: bool
    new_stage: bool


def intent_level(intent: str, level: float) -> float:
    """The contraction level [1] a user at ``level`` expresses ``intent`` at: none at rest."""
    return 0.0 if intent == "rest" else float(level)


def touches_table(obj_z: float, rest_height: float, contacts) -> bool:
    """Whether the object stands on the table (its centre within :data:`TOUCHING` of its
    resting height ``rest_height`` [m]) or something presses on the table (``contacts``:
    (body_b, normal force [N]) pairs)."""
    return obj_z <= rest_height + TOUCHING or any(
        b == TABLE_NAME and f > 0.0 for b, f in contacts)


class TaskPlayer:
    """The user ``user`` (a :class:`~emg_hand_sim.evaluation.pick_and_place.ScriptedUser`
    or one like it) moving the arm along ``path``."""

    def __init__(self, user, path: ArmPath):
        self.user, self.path = user, path
        self.intent = "rest"

    @property
    def done(self) -> bool:
        """Whether the user has ended its last stage."""
        return self.user.done

    def arm(self, t: float) -> BaseState:
        """The arm's state (the forearm's pose, velocities, accelerations) at ``t`` [s]."""
        return self.path.state(t)

    def turn(self, t: float, seen: Seen) -> Turn:
        """The user's turn at ``t`` [s] on what it sees: its intent, and the arm's next
        movement put on the path (from where the path ends, or stopped short now)."""
        arm = self.path.state(t)
        obs = Observation(t, t >= self.path.t_end and seen.hand_there, seen.state, seen.grasp,
                          (arm.position, arm.orientation), tuple(seen.obj), seen.on_table,
                          seen.hand_bottom)
        stage = self.user.stage
        intent, move = self.user.act(obs)
        if move is not None and move.stop:
            self.path.stop(t, STOP_TIME)
        elif move is not None:
            start = self.path.end[0]
            distance = float(np.linalg.norm(np.asarray(move.pose[0]) - start))
            if distance > NO_MOVE:
                self.path.move_to(max(t, self.path.t_end),
                                  duration_for(distance, move.peak_speed), move.pose)
        new_intent = intent != self.intent
        self.intent = intent
        return Turn(intent, self.user.stage, new_intent, self.user.stage != stage)
