"""What a trial's task is (pure Python): the grasp trial of the mounted hand, or a task a
person does with the hand carried by the arm, with its geometry."""
from __future__ import annotations

from dataclasses import dataclass

#: The tasks a suite may run (its ``task``): the grasp trial, pick and place, and the Box
#: and Block Test.
TASKS = ("grasp", "pick_and_place", "box_and_blocks")


@dataclass(frozen=True)
class Approach:
    """How the hand takes a grasp's object from the table: the forearm rolled about the
    fingers' axis from palm up by ``roll`` [deg] (180: the palm down onto the object, 90:
    the palm to the side, the thumb up), the fingers pitched down from level by
    ``pitch`` [deg], and where the object's centre lies against the hand, ``at`` [m] in
    the mounted hand's world (palm up: x along the fingers, y to the thumb, z palmar), as
    a grasp trial's object ``position`` is given."""

    roll: float = 180.0
    pitch: float = 0.0
    at: tuple = (0.065, 0.0, 0.028)

    def __post_init__(self):
        if not 0.0 <= self.roll <= 180.0:
            raise ValueError(f"roll {self.roll}: in [0, 180] deg")
        if not -90.0 <= self.pitch <= 90.0:
            raise ValueError(f"pitch {self.pitch}: in [-90, 90] deg")
        if len(self.at) != 3:
            raise ValueError(f"at {self.at}: a position [x, y, z] in m")


@dataclass(frozen=True)
class PickAndPlace:
    """The task's geometry and the arm's speeds."""

    object_xy: tuple = (0.1, -0.1)  # [m] where the object stands on the table
    carry: tuple = (0.0, 0.2)       # [m] the target, from where it stood (x, y)
    lift: float = 0.10              # [m] how high the object is lifted
    standoff: float = 0.08          # [m] the reach ends this far back from the grasp pose
    #                                 (along the palm's normal), and the withdrawal
    start: tuple = (-0.1, 0.0, 0.15)  # [m] the hand's start, from the approach pose
    reach_speed: float = 0.5        # [m/s] peak speed of the reach and the carry
    slow_speed: float = 0.15        # [m/s] peak speed of the last approach, lift, put-down
    tolerance: float = 0.02         # [m] placed within this of the target
    stage_timeout: float = 4.0      # [s] the user gives up waiting for a stage's event
    approaches: tuple = ()          # the suite's (key, Approach) pairs, a key a grasp or
    #                                 "grasp:object" (that grasp on that object)
    approach: Approach = Approach()  # the trial's (approach_for its grasp and object)

    def approach_for(self, grasp: str, obj: str) -> Approach:
        """The approach of ``grasp`` on the object named ``obj``: the suite's for the
        pair, else for the grasp, else the default."""
        table = dict(self.approaches)
        return table.get(f"{grasp}:{obj}", table.get(grasp, Approach()))


@dataclass(frozen=True)
class BoxAndBlocks:
    """The Box and Block Test (Mathiowetz et al. 1985): a box of two compartments split by
    a partition, 2.5 cm wooden blocks moved one by one over the partition for a minute.
    The box's long side lies along the world's y, the blocks go towards +y; the arm's
    speeds and the grasp's approach are the task's :class:`PickAndPlace`'s."""

    length: float = 0.537           # [m] the box, outside, along the world's y
    width: float = 0.254            # [m] and along its x
    height: float = 0.085           # [m] its walls above the table
    wall: float = 0.01              # [m] the walls' and the partition's thickness
    partition: float = 0.152        # [m] the partition's height above the table
    block: float = 0.025            # [m] a block's edge
    block_mass: float = 0.0094      # [kg] a 2.5 cm cube of wood at 0.6 g/cm^3
    centre: tuple = (0.1, 0.0)      # [m] the box's centre on the table (x, y)
    duration: float = 60.0          # [s] the test's minute
    clearance: float = 0.03         # [m] the hand and the block pass over the partition
    #                                 by this much
