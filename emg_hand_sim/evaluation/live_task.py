"""A pick-and-place trial played live, on what is seen of the hand and the object rather
than on a simulation in this process: what the ``task_player`` node plays on the node
graph. The arm first carries the forearm from wherever it is to the task's start; from
then on the user takes a turn every chunk of EMG (:class:`TaskPlayer`), as in the trial
in one process. Pure Python, no rclpy.
"""
from __future__ import annotations

import numpy as np

from emg_hand_sim.arm.minimum_jerk import ArmPath, duration_for
from emg_hand_sim.evaluation.pick_and_place import (Goal, ScriptedUser, approach_poses,
                                                    task_places)
from emg_hand_sim.evaluation.task_player import (NO_MOVE, Seen, TaskPlayer, Turn,
                                                 intent_level)
from emg_hand_sim.forearm.recording import CHUNK_DURATION
from emg_hand_sim.simulator.simulation import HandSimulation

#: [m] a forearm within this of where the arm's path ends has arrived there
THERE = 0.005
#: [s] a task played live starts this long after the arm has brought the hand to its start
LEAD_IN_REST = 0.5


def mount_pose(cfg) -> tuple:
    """The mounted forearm's link frame (position [m], rotation matrix) in the hand the
    simulator's configuration ``cfg`` describes."""
    sim = HandSimulation(cfg, obj=None)
    try:
        return sim.chain.mount_pos.copy(), sim.chain.mount_rot.copy()
    finally:
        sim.close()


class LiveTask:
    """A pick-and-place trial (``spec``) played on what is seen live, as the
    ``task_player`` node plays it: the arm first carries the forearm from wherever it is
    to the task's start (:meth:`begin`), and from :data:`LEAD_IN_REST` later the user takes
    a turn every chunk of EMG. ``mount``: the mounted forearm's link frame
    (:func:`mount_pose`)."""

    def __init__(self, spec, mount, chunk: float = CHUNK_DURATION):
        task = spec.pick_and_place
        standing, target = task_places(spec, task)
        self.poses, back = approach_poses(task, standing, *mount)
        self.goal = Goal(target, standing[2], back)
        self.user = ScriptedUser(task, spec.grasp, self.poses, self.goal)
        self.spec, self.chunk = spec, chunk
        self.player: TaskPlayer | None = None
        self.next_turn = float("inf")

    def begin(self, t: float, forearm) -> None:
        """Start at ``t`` [s] with the forearm at ``forearm`` (position, orientation)."""
        path = ArmPath(forearm)
        start = self.poses["start"]
        distance = float(np.linalg.norm(np.asarray(start[0]) - np.asarray(forearm[0])))
        path.move_to(t, duration_for(max(distance, NO_MOVE),
                                     self.spec.pick_and_place.reach_speed), start)
        self.player = TaskPlayer(self.user, path)
        self.next_turn = path.t_end + LEAD_IN_REST

    def turn_due(self, t: float) -> bool:
        """Whether the user's next turn has come by ``t`` [s]."""
        return self.player is not None and not self.player.done and t >= self.next_turn

    def turn(self, t: float, seen: Seen) -> Turn:
        """The user's turn at ``t`` [s]; the next one a chunk on from this one's due time."""
        self.next_turn += self.chunk
        if self.next_turn <= t:         # late: from now on, no backlog of turns
            self.next_turn = t + self.chunk
        return self.player.turn(t, seen)

    def level(self, intent: str) -> float:
        """The contraction level [1] the user expresses ``intent`` at."""
        return intent_level(intent, self.spec.level)

    def there(self, forearm_position) -> bool:
        """Whether the forearm at ``forearm_position`` [m] is where the path ends."""
        end = self.player.path.end[0] if self.player is not None else None
        return end is not None and float(np.linalg.norm(
            np.asarray(forearm_position) - end)) < THERE
