"""A Box and Block Test's metrics from its record (pure Python); each is defined in
``docs/evaluation.md``."""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from emg_hand_sim.evaluation.box_and_blocks import BlocksRecord
from emg_hand_sim.evaluation.metrics import decision_accuracy, object_force

#: The failure of a test that moved no block.
NONE_MOVED = "no block moved"


@dataclass
class BlocksMetrics:
    """One Box and Block Test's outcome."""

    completed: bool                 # at least one block moved over the partition
    failure: str                    # "" or "no block moved"
    transfers: int                  # the score: blocks moved within the minute
    attempts: int                   # blocks the user reached for
    dropped: int                    # blocks lifted and lost before the far compartment
    not_lifted: int                 # blocks the hand never lifted
    time_per_block: float           # [s] the minute over the blocks moved (nan: none)
    peak_grip_force: float          # [N] the largest normal force of the hand on a block
    accuracy: float                 # [1] classified windows that match the user's intent
    actuator_work: float            # [J]

    def as_dict(self) -> dict:
        """The metrics by name."""
        return asdict(self)

    @classmethod
    def of_a_trial_that_raised(cls) -> "BlocksMetrics":
        """The metrics of a trial that stopped with an error: failed, nothing measured."""
        nan = float("nan")
        return cls(False, "error", 0, 0, 0, 0, nan, nan, nan, nan)


def blocks_metrics(rec: BlocksRecord) -> BlocksMetrics:
    """The metrics of one Box and Block Test's record."""
    moved = len(rec.transfers)
    force = np.array([object_force(c) for c in rec.contacts])
    return BlocksMetrics(
        completed=moved > 0, failure="" if moved else NONE_MOVED, transfers=moved,
        attempts=len(rec.outcomes), dropped=rec.outcomes.count("dropped"),
        not_lifted=rec.outcomes.count("not lifted"),
        time_per_block=rec.test.duration / moved if moved else float("nan"),
        peak_grip_force=float(force.max(initial=0.0)), accuracy=decision_accuracy(rec),
        actuator_work=rec.actuator_work)
