"""The pipeline's real-time scheduling in the graph (emg_hand_sim.system.scheduling): where
the system
permits it, the pipeline's processes, and every thread they start (the middleware's
included), run at SCHED_FIFO; where it does not, they run at the default scheduling and
the graph says so."""
import os
import sys

import pytest

from emg_hand_sim.common.startup import describe_scheduling
from emg_hand_sim.system import scheduling
from emg_hand_sim.system.graph import NodeProcess

# Prints: main thread FIFO?, a thread it starts FIFO?, that thread's priority, nice value.
CHILD = ("import os, threading; r = []; t = threading.Thread(target=lambda: r.append("
         "(os.sched_getscheduler(0), os.sched_getparam(0).sched_priority))); t.start(); "
         "t.join(); print(os.sched_getscheduler(0) == os.SCHED_FIFO, r[0][0] == os.SCHED_FIFO,"
         " r[0][1], os.nice(0))")
PERMITTED = scheduling.realtime_permitted(scheduling.PIPELINE_PRIORITY)


def run_child(tmp_path, **kw):
    p = NodeProcess("child", [sys.executable, "-c", CHILD], tmp_path / "child.log", **kw)
    assert p.wait_exit(30) == 0
    return p.output().split()


def test_the_permission_trial_leaves_the_caller_as_it_was():
    before = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
    scheduling.realtime_permitted(scheduling.PIPELINE_PRIORITY)
    assert (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority) == before
    assert describe_scheduling().startswith("scheduling: SCHED_OTHER, nice ")


def test_without_permission_the_pipeline_runs_at_the_default_and_says_so(monkeypatch):
    def refuse(*_):
        raise PermissionError(1, "Operation not permitted")
    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    assert not scheduling.realtime_permitted(10)
    priority, said = scheduling.pipeline_scheduling(10)
    assert priority == 0
    assert said.endswith("at the default scheduling (SCHED_FIFO priority 10 is not "
                         "permitted here)"), said
    assert scheduling.pipeline_scheduling(0) == (0, said.split(" (SCHED")[0])


@pytest.mark.skipif(not PERMITTED, reason="SCHED_FIFO is not permitted on this machine")
def test_a_pipeline_process_and_its_threads_run_at_sched_fifo(tmp_path):
    assert scheduling.pipeline_scheduling(10) == (
        10, "pipeline (emg_features, emg_classifier, grasp_controller) at SCHED_FIFO "
            "priority 10, the EMG source at 9")
    assert run_child(tmp_path, priority=10) == ["True", "True", "10", str(os.nice(0))]


def test_the_source_runs_one_step_below_the_pipeline():
    assert [scheduling.source_priority(p) for p in (0, 1, 2, 10, 99)] == [0, 1, 1, 9, 98]


def test_other_processes_keep_the_default_with_their_nice_value(tmp_path):
    base = os.nice(0)     # a child inherits this process's nice value and adds its own
    assert run_child(tmp_path, nice=5) == ["False", "False", "0", str(base + 5)]
    assert run_child(tmp_path) == ["False", "False", "0", str(base)]
