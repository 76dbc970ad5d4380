"""The controller's input handling in its core (grasp_controller.inputs, the resume
file's keeper): what a sensing vector may be, the edges of the inputs' coming and going,
and the grip's file across a restart, as the node uses them."""
import json
import math

import pytest

from grasp_controller.controller import ControllerParams, GraspController
from grasp_controller.inputs import InputWatch, sensing_fault
from grasp_controller.resume import GripKeeper, ResumeFileError
from test_controller import GRASPS, _hold

GRASP_NAMES = ("lateral", "tripod")


@pytest.mark.parametrize("signals, grasp, kind", [
    ((math.nan, 0.0, 0.0), "", "nan"), ((0.0, math.inf, 0.0), "", "nan"),
    ((1.5, 0.0, 0.0), "", "range"), ((0.0, 0.0, -1.01), "", "range"),
    ((0.5, 0.0, 0.0), "tripd", "grasp")])
def test_a_bad_sensing_vector_is_named_by_its_fault(signals, grasp, kind):
    fault = sensing_fault(signals, grasp, GRASP_NAMES)
    assert fault is not None and fault[0] == kind and fault[1].startswith("rejected")


@pytest.mark.parametrize("signals, grasp", [((1.0, -1.0, 0.0), "lateral"), ((0.0,) * 3, "")])
def test_a_good_sensing_vector_is_taken(signals, grasp):
    assert sensing_fault(signals, grasp, GRASP_NAMES) is None


def test_an_input_is_said_lost_once_it_had_come_and_back_only_after_that():
    w = InputWatch(ControllerParams())
    heard = {"input": False, "state": True}
    # Missing from the start, never heard: nothing said; the hand's state is lost.
    assert [(k, e) for k, e, _ in w.changes({"input": True, "state": True}, heard)] == \
        [("state", "lost")]
    w.said_lost("state")
    assert w.changes({"input": True, "state": True}, heard) == []          # no change
    edges = w.changes({"input": False, "state": False}, heard)
    assert [(k, e) for k, e, _ in edges] == [("state", "back")]            # input: unsaid
    heard["input"] = True
    lost = w.changes({"input": True, "state": False}, heard)
    assert lost[0][:2] == ("input", "lost") and "0.5 s" in lost[0][2]
    # Its loss was rate-limited away (not said): its return is not said either.
    assert w.changes({"input": False, "state": False}, heard) == []


def test_the_grip_keeper_resumes_once_saves_after_and_never_a_foreign_file(tmp_path):
    path = tmp_path / "grip.json"
    theirs = tmp_path / "theirs.json"
    theirs.write_text('{"a": 1}')
    with pytest.raises(ResumeFileError):
        GripKeeper(theirs, 30.0)
    c = GraspController(GRASPS)
    t = _hold(c)
    keeper = GripKeeper(path, 30.0)
    assert keeper.save(c, t, 1.8e9) is None and not path.exists()     # not yet resumed
    assert keeper.resume(c, t, 1.8e9) is None and not keeper.to_resume  # no file yet
    assert keeper.save(c, t, 1.8e9) is None
    assert json.loads(path.read_text())["state"] == "Hold"
    successor = GraspController(GRASPS)
    again = GripKeeper(path, 30.0)
    warning, line = again.resume(successor, t + 0.1, 1.8e9 + 1.0)
    assert not warning and str(path) in line and successor.resume_status == "pending"
    assert again.save(successor, t + 0.2, 1.8e9 + 1.1) is None
    assert json.loads(path.read_text())["clock_time"] == pytest.approx(t)  # still its own
    assert again.status_line("pending", 0.3) == (False, None)
    assert again.status_line("pending", 0.3) is None
    assert again.status_line("dropped", 0.3)[0] is True


def test_a_keeper_without_a_timeout_neither_claims_nor_saves(tmp_path):
    theirs = tmp_path / "theirs.json"
    theirs.write_text("not mine")
    keeper = GripKeeper(theirs, 0.0)
    c = GraspController(GRASPS)
    assert not keeper.to_resume and keeper.save(c, _hold(c), 1.8e9) is None
    assert theirs.read_text() == "not mine"
