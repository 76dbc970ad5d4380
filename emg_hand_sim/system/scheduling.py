"""The graph's CPU scheduling: the pipeline at a real-time priority where permitted.

The pipeline under test, from the EMG features to the actuator commands, runs on a
prosthesis at a real-time priority above everything else on its processor. The graph
runs it at SCHED_FIFO with :data:`PIPELINE_PRIORITY` where the system permits it (0: the
default scheduling, as the simulator and the recorder always run). The EMG source stands
for the device's driver, which on a prosthesis is real-time too: one step below the
pipeline, so that it never delays the pipeline's processing but a chunk it has begun to
send is not held up by the simulator or the recorder. Imports no rclpy.
"""
from __future__ import annotations

import os
import threading

PIPELINE = ("emg_features", "emg_classifier", "grasp_controller")
PIPELINE_PRIORITY = 10
SOURCES = ("emg_source", "emg_replay")


def source_priority(pipeline_priority: int) -> int:
    """The EMG source's SCHED_FIFO priority beside the pipeline's (0: default)."""
    return max(pipeline_priority - 1, 1) if pipeline_priority > 0 else 0


def priority_of(name: str, pipeline_priority: int) -> int:
    """The SCHED_FIFO priority of the graph's process ``name`` (0: default scheduling)."""
    if name in PIPELINE:
        return pipeline_priority
    return source_priority(pipeline_priority) if name in SOURCES else 0


def realtime_permitted(priority: int) -> bool:
    """Whether a thread of this process may run at SCHED_FIFO ``priority`` (root, or
    CAP_SYS_NICE, or an rtprio limit that high). Tried on a short-lived thread of its own,
    so that no other thread's scheduling changes."""
    if priority <= 0 or not hasattr(os, "SCHED_FIFO"):
        return False
    result = []

    def trial():
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            result.append(True)
        except OSError:
            result.append(False)

    t = threading.Thread(target=trial)
    t.start()
    t.join()
    return bool(result and result[0])


def pipeline_scheduling(requested: int) -> tuple[int, str]:
    """The SCHED_FIFO priority the pipeline gets for ``requested`` (0: the default
    scheduling, also where real-time priority is not permitted), and what to say of it."""
    names = ", ".join(PIPELINE)
    if requested > 0 and realtime_permitted(requested):
        return requested, (f"pipeline ({names}) at SCHED_FIFO priority {requested}, the EMG "
                           f"source at {source_priority(requested)}")
    why = (f" (SCHED_FIFO priority {requested} is not permitted here)" if requested > 0
           else "")
    return 0, f"pipeline ({names}) at the default scheduling{why}"


def child_setup(nice: int, priority: int):
    """What a child process runs before its executable: its nice value, or SCHED_FIFO at
    ``priority`` (every thread it starts inherits it). None when there is nothing to do."""
    if not nice and not priority:
        return None

    def setup():
        if nice:
            os.nice(nice)
        if priority:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    return setup
