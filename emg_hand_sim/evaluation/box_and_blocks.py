"""The Box and Block Test (Mathiowetz et al. 1985): blocks moved one by one over a box's
partition for a minute, the score the number moved. The pick-and-place task's closed loop
(:class:`~emg_hand_sim.evaluation.pick_and_place.TaskLoop`) with a user who takes a block
from the near compartment, lifts it over the partition, lets it drop into the far one and
comes back for the next, until the minute is over. Pure Python, no rclpy.

The simulator has one object: the blocks are taken one at a time from one spot in the near
compartment (the test's heap of 150 is not modelled); the next block is put there, at the
trial's own small offset, while the hand comes back over the partition. The box's walls
and partition are fixtures the block meets in Bullet; the hand's contact with them is not
modelled, and the user keeps the hand's lowest point ``clearance`` above the partition on
the way over and back.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from emg_hand_sim.evaluation.pick_and_place import (Move, Observation, TaskLoop, TaskRecord,
                                                    stage_intent, stage_over)
from emg_hand_sim.evaluation.task_player import TaskPlayer
from emg_hand_sim.evaluation.task_spec import BoxAndBlocks
from emg_hand_sim.evaluation.trial import TrialSpec
from emg_hand_sim.simulator.scene import ObjectSpec

#: The user's stages for each block after the first reach.
CYCLE = ("descend", "close", "lift", "carry", "open", "raise", "return", "lower")
#: [m] a block's bottom this far above the table is off it
OFF_TABLE = 0.01
#: [m/s] a block slower than this lies still
AT_REST = 0.02


def box_fixtures(test: BoxAndBlocks, table: float) -> tuple:
    """The box's walls and partition as fixtures on the table at height ``table`` [m]:
    (centre, half extents) each, the floor being the table."""
    (cx, cy), w = test.centre, test.wall
    hx, hy = 0.5 * test.width, 0.5 * test.length
    wall_z, part_z = table + 0.5 * test.height, table + 0.5 * test.partition
    side = (0.5 * w, hy, 0.5 * test.height)
    end = (hx - w, 0.5 * w, 0.5 * test.height)
    return (((cx - hx + 0.5 * w, cy, wall_z), side), ((cx + hx - 0.5 * w, cy, wall_z), side),
            ((cx, cy - hy + 0.5 * w, wall_z), end), ((cx, cy + hy - 0.5 * w, wall_z), end),
            ((cx, cy, part_z), (hx - w, 0.5 * w, 0.5 * test.partition)))


def compartment_centre(test: BoxAndBlocks, side: int) -> np.ndarray:
    """The centre (x, y) [m] of the near (``side`` -1) or the far (+1) compartment."""
    inner = 0.5 * test.length - 1.5 * test.wall
    cx, cy = test.centre
    return np.array([cx, cy + side * (0.5 * test.wall + 0.5 * inner)])


def in_far_compartment(test: BoxAndBlocks, position, table: float) -> bool:
    """Whether a block's centre at ``position`` [m] lies in the far compartment, below the
    walls' top."""
    cx, cy = test.centre
    x, y, z = position
    inside_x = abs(x - cx) < 0.5 * test.width - test.wall
    inside_y = cy + 0.5 * test.wall < y < cy + 0.5 * test.length - test.wall
    return bool(inside_x and inside_y and z < table + test.height)


@dataclass
class BlocksRecord(TaskRecord):
    """A pick-and-place record and the test's: each block's outcome."""

    test: BoxAndBlocks = field(default_factory=BoxAndBlocks)
    transfers: list = field(default_factory=list)   # the times [s] a block came to rest
    #                                                 in the far compartment
    outcomes: list = field(default_factory=list)    # each block's: moved, dropped, not
    #                                                 lifted (the last: moved, unfinished)


class BlocksUser:
    """The test's user: the first reach with the grasp's selection, then for each block
    :data:`CYCLE`, each stage ended by an event it sees, until the minute is over."""

    def __init__(self, spec: TrialSpec, poses: dict, table: float):
        self.test, self.task, self.grasp = spec.box_and_blocks, spec.pick_and_place, spec.grasp
        self.poses, self.table = poses, table
        self.drop = compartment_centre(self.test, +1)
        self.stage, self.started, self.moved, self.done = "", 0.0, False, False

    def act(self, obs: Observation) -> tuple[str, Move | None]:
        """The user's intent now and the arm's next movement (None: none new)."""
        if obs.t >= self.test.duration:
            self.done = True
            return "rest", None
        if not self.stage or stage_over(self.stage, obs, obs.t - self.started, self.grasp,
                                        self.task.stage_timeout):
            self.stage = self._next()
            self.started, self.moved = obs.t, False
        move = None
        if not self.moved:
            move, self.moved = self._move(obs), True
        return stage_intent(self.stage, obs, obs.t - self.started, self.grasp), move

    def _next(self) -> str:
        """The stage after this one."""
        if self.stage in ("", "reach"):
            return "reach" if not self.stage else CYCLE[0]
        return CYCLE[(CYCLE.index(self.stage) + 1) % len(CYCLE)]

    def _move(self, obs: Observation) -> Move | None:
        """The arm's movement that starts a stage: the poses over the near compartment;
        up until the hand and the block clear the partition, across until the block is
        over the far compartment, up again if the open hand hangs lower, back across."""
        task, p, stage = self.task, self.poses, self.stage
        fixed = {"reach": (p["approach"], task.reach_speed),
                 "descend": (p["grasp"], task.slow_speed),
                 "lower": (p["approach"], task.slow_speed)}
        if stage in fixed:
            return Move(*fixed[stage])
        if stage not in ("lift", "carry", "raise", "return"):
            return None
        arm, orn = np.asarray(obs.arm[0], float), obs.arm[1]
        obj = np.asarray(obs.obj, float)
        if stage == "carry":
            lifted = obj[2] - 0.5 * self.test.block > self.table + OFF_TABLE
            held = obj[:2] if lifted else p["grasp"][0][:2]
            return Move((arm + np.array([*(self.drop - held), 0.0]), orn), task.reach_speed)
        if stage == "return":
            back = np.array([*p["approach"][0][:2], arm[2]])
            return Move((back, orn), task.reach_speed)
        bottom = obs.hand_bottom
        if stage == "lift":
            bottom = min(bottom, obj[2] - 0.5 * self.test.block)
        up = self.table + self.test.partition + self.test.clearance - bottom
        return Move((arm + np.array([0.0, 0.0, max(up, 0.0)]), orn), task.slow_speed)


class BlocksLoop(TaskLoop):
    """The closed loop of one Box and Block Test; :meth:`run` steps it to the minute's
    end."""

    def __init__(self, spec: TrialSpec):
        test, table = spec.box_and_blocks, spec.sim.table_height
        half = 0.5 * test.block
        self.offsets = np.random.default_rng([spec.seed, 211])
        self.spread = spec.pose_offset
        self.pickup = (*compartment_centre(test, -1), table + half)
        spec = replace(spec, obj=ObjectSpec("box", (half, half, half), test.block_mass),
                       sim=replace(spec.sim, fixtures=box_fixtures(test, table)))
        self._start(spec, spec.pick_and_place, self.pickup)
        self.table = table
        self.user = BlocksUser(spec, self.poses, table)
        self.player = TaskPlayer(self.user, self.path)
        self.record = BlocksRecord(spec, task=spec.pick_and_place,
                                   rest_height=self.pickup[2],
                                   target=tuple(compartment_centre(test, +1)), test=test)
        self.block_lifted = self.block_counted = False
        self._place_block()

    def run(self) -> BlocksRecord:
        """The minute of the test; the record, the last block's outcome with it."""
        record = super().run()
        record.outcomes.append("moved" if self.block_counted else "unfinished")
        return record

    def _user_acts(self, intent: str) -> str:
        """The pick-and-place user's turn, and the next block put in place once the hand
        is back over the near compartment."""
        stage = self.user.stage
        intent = super()._user_acts(intent)
        if self.user.stage == "lower" and stage != "lower":
            self._next_block()
        return intent

    def _next_block(self) -> None:
        """The block's outcome recorded, and the next one put at the pick-up spot."""
        self.record.outcomes.append("moved" if self.block_counted else
                                    "dropped" if self.block_lifted else "not lifted")
        self._place_block()
        self.block_lifted = self.block_counted = False

    def _place_block(self) -> None:
        """A block at the pick-up spot, at the trial's offset for it (uniform within
        ``pose_offset`` in x and y)."""
        dx, dy = self.offsets.uniform(-1.0, 1.0, 2) * self.spread
        self.sim.set_object_pose((self.pickup[0] + dx, self.pickup[1] + dy, self.pickup[2]))

    def _sample_hand(self) -> None:
        """The task's sample, and the block's progress: lifted off the table, at rest in
        the far compartment (a transfer, once per block)."""
        super()._sample_hand()
        p, _, v, _ = self.sim.object_state()
        test = self.spec.box_and_blocks
        if p[2] - 0.5 * test.block > self.table + OFF_TABLE:
            self.block_lifted = True
        if not self.block_counted and self.block_lifted and np.linalg.norm(v) < AT_REST \
                and in_far_compartment(test, p, self.table):
            self.block_counted = True
            self.record.transfers.append(self.sim.time)


def run_box_and_blocks(spec: TrialSpec) -> BlocksRecord:
    """Run one Box and Block Test; its record."""
    return BlocksLoop(spec).run()
