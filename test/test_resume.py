"""The controller's grip across a restart of its process (grasp_controller.resume and
GraspController.resume): saved, read back, resumed only when it is safe, confirmed or
dropped by the hand."""
import json

import pytest

from grasp_controller.controller import GraspController
from grasp_controller.resume import ResumeFileError, Snapshot, claim, default_path, load, save
from grasp_controller.state_machine import State
from test_controller import GRASPS, _hold, inputs

WALL = 1.8e9          # [s] a wall-clock time


def held_snapshot(state="Hold"):
    """A controller driven into Hold (then Squeeze when asked); its snapshot and torques."""
    c = GraspController(GRASPS)
    t = _hold(c)
    if state == "Squeeze":
        c.update(inputs(t + 0.01, 0.8, force={"thumb": 0.5}))
        assert c.sm.state == State.SQUEEZE
    return c.snapshot(t + 0.01, WALL), dict(c.torque)


def test_a_snapshot_reads_back_exactly(tmp_path):
    snap, _ = held_snapshot()
    path = tmp_path / "sub" / "grip.json"
    save(path, snap)
    assert load(path) == snap
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["grip.json"]
    assert load(tmp_path / "none.json") is None


def test_saving_never_touches_another_file_of_the_folder(tmp_path):
    snap, _ = held_snapshot()
    theirs = tmp_path / "grip.json.tmp"          # the name a fixed temporary file had
    theirs.write_text("someone's")
    save(tmp_path / "grip.json", snap)
    assert theirs.read_text() == "someone's"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["grip.json", "grip.json.tmp"]


@pytest.mark.parametrize("text", [
    '{"shopping": ["milk"]}', "plain text", "", "[1, 2]", '{"format": "2", "state": "x", '
    '"grasp": ""}'])
def test_a_path_that_holds_anything_but_a_resume_file_is_not_claimed(tmp_path, text):
    theirs = tmp_path / "notes.json"
    theirs.write_text(text)
    with pytest.raises(ResumeFileError, match="notes.json exists and is not a resume file"):
        claim(theirs)
    with pytest.raises(ResumeFileError, match="is not a resume file"):
        claim(tmp_path)                          # a folder
    assert theirs.read_text() == text


def test_a_resume_file_of_any_format_version_or_none_at_all_is_claimed(tmp_path):
    claim(tmp_path / "none.json")
    for text in (GOOD, GOOD.replace('"format": 2', '"format": 1')):
        (tmp_path / "grip.json").write_text(text)
        claim(tmp_path / "grip.json")


GOOD = ('{"format": 2, "state": "Hold", "grasp": "lateral", "spring": {"thumb": 0.1}, '
        '"hold": {}, "clock_time": 1.0, "wall_time": 1.0, "flexed": 0.1}')


@pytest.mark.parametrize("text", [
    "", "{", "[1, 2]", '{"format": 2}',
    '{"format": 2, "state": "Hold"}',
    GOOD.replace('"format": 2', '"format": 1'),       # before the flexed digits' torque
    GOOD.replace('"thumb"', '"sixth"'),
    GOOD.replace('"thumb": 0.1', '"thumb": -0.1'),
    GOOD.replace('"thumb": 0.1', '"thumb": NaN'),
    GOOD.replace(', "flexed": 0.1', ''),                # a flexed lateral Hold released
    GOOD.replace('"flexed": 0.1', '"flexed": -0.1'),
    GOOD.replace('"flexed": 0.1', '"flexed": Infinity')])
def test_a_file_that_is_not_a_snapshot_is_an_error_naming_it(tmp_path, text):
    path = tmp_path / "grip.json"
    path.write_text(GOOD)
    assert load(path).flexed == 0.1                     # the good file reads
    path.write_text(text)
    with pytest.raises(ResumeFileError, match="grip.json"):
        load(path)


def test_the_default_path_is_per_node_and_domain(monkeypatch, tmp_path):
    monkeypatch.setenv("ROS_HOME", str(tmp_path))
    a = default_path("/grasp_controller", "7")
    assert a == tmp_path / "myo_hand" / "grasp_controller.domain7.resume.json"
    assert default_path("/left/grasp_controller", "7") != a
    assert default_path("/grasp_controller", "8") != a


@pytest.mark.parametrize("state", ["Hold", "Squeeze"])
def test_a_resumed_hold_keeps_the_grip_and_the_hand_confirms_it(state):
    snap, held = held_snapshot(state)
    c = GraspController(GRASPS)
    said = c.resume(snap, 20.0, WALL + 3.0, 30.0)
    assert said.startswith("resumed the Hold") and c.resume_status == "pending"
    assert c.sm.state == State.HOLD and c.sm.grasp == "lateral"
    hold_torque = snap.spring["thumb"] + snap.hold["thumb"]
    assert hold_torque <= held["thumb"] + 1e-12           # a Squeeze resumes at its Hold
    # No input yet, no hand state yet: the grip is kept.
    cmd = c.update(inputs(20.01, None, sensing_time=None, state_time=None))
    assert cmd.state == State.HOLD and cmd.actuator_torque["thumb"] == pytest.approx(hold_torque)
    assert cmd.actuator_torque["index"] == held["index"] > 0    # the flexed fingers too
    cmd = c.update(inputs(20.02, 0.0, force={"thumb": 0.5}))
    assert c.resume_status == "confirmed" and cmd.state == State.HOLD
    assert cmd.actuator_torque["thumb"] == pytest.approx(hold_torque)
    # The user's open signal is obeyed.
    cmd = c.update(inputs(20.03, -0.5, force={"thumb": 0.5}))
    assert cmd.state == State.OPENING and cmd.actuator_torque["thumb"] == 0.0


def test_a_resumed_hold_the_hand_does_not_confirm_is_dropped_without_closing():
    snap, _ = held_snapshot()
    c = GraspController(GRASPS)
    c.resume(snap, 20.0, WALL, 30.0)
    # The hand is stale for a while: the confirmation is timed from when it is heard.
    for k in range(1, 60):
        cmd = c.update(inputs(20.0 + 0.01 * k, 0.0, state_time=19.0))
        assert cmd.state == State.HOLD and c.resume_status == "pending"
    t = 20.6
    while c.resume_status == "pending":
        cmd = c.update(inputs(t, 0.0))
        assert cmd.state in (State.HOLD, State.NEUTRAL)
        t += 0.01
    assert c.resume_status == "dropped" and cmd.state == State.NEUTRAL
    assert t - 20.6 == pytest.approx(c.params.loss_time, abs=0.02)
    assert cmd.actuator_torque["thumb"] == 0.0
    for k in range(30):                     # nor does it close later: no LOST from Neutral
        cmd = c.update(inputs(t + 0.01 * k, 0.0))
        assert cmd.state == State.NEUTRAL and cmd.actuator_torque["thumb"] == 0.0


def test_the_user_leaving_a_resumed_hold_ends_the_wait():
    snap, _ = held_snapshot()
    c = GraspController(GRASPS)
    c.resume(snap, 20.0, WALL, 30.0)
    cmd = c.update(inputs(20.01, -0.5))
    assert cmd.state == State.OPENING and c.resume_status == "released"


@pytest.mark.parametrize("change, why", [
    (dict(wall_time=WALL - 31.0), "saved 31.0 s ago"),
    (dict(clock_time=25.0), "the hand restarted"),
    (dict(grasp="octopus"), "not in the library")])
def test_a_snapshot_that_is_unsafe_to_resume_is_not(change, why):
    snap, _ = held_snapshot()
    c = GraspController(GRASPS)
    said = c.resume(Snapshot(**{**snap.__dict__, **change}), 20.0, WALL, 30.0)
    assert why in said and said.startswith("not resumed")
    assert c.sm.state == State.NEUTRAL and c.resume_status is None
    assert c.update(inputs(20.01, 0.0, force={"thumb": 0.5})).actuator_torque["thumb"] == 0.0


def test_a_snapshot_of_an_open_hand_keeps_only_the_grasp():
    c = GraspController(GRASPS)
    for k in range(101):                    # 1 s: ring and little fully flexing
        c.update(inputs(0.01 * k, 0.0, "tripod"))
    snap = c.snapshot(1.0, WALL)
    assert json.loads(json.dumps(snap.__dict__))["state"] == "Neutral"
    d = GraspController(GRASPS)
    assert "Neutral with grasp tripod" in d.resume(snap, 2.0, WALL, 30.0)
    assert d.sm.state == State.NEUTRAL and d.sm.grasp == "tripod" and d.resume_status is None
    # The predecessor held ring and little flexed; the restart flexes nothing, whatever
    # the preshape or the release it was in, until the user closes.
    assert c.torque["ring"] == c.params.flexed_torque
    cmd = d.update(inputs(2.01, 0.0, "tripod"))
    assert all(v == 0.0 for v in cmd.actuator_torque.values())
    cmd = d.update(inputs(2.02, 0.5, "tripod"))
    assert cmd.state == State.CLOSING and cmd.actuator_torque["ring"] > 0


def test_resumed_torques_never_exceed_the_maximum():
    snap, _ = held_snapshot()
    big = Snapshot(snap.state, snap.grasp, {"thumb": 1.0}, {"thumb": 1.0}, snap.clock_time,
                   snap.wall_time, 1.0)
    c = GraspController(GRASPS)
    c.resume(big, 20.0, WALL, 30.0)
    assert max(c.update(inputs(20.01, 0.0)).actuator_torque.values()) <= c.params.max_torque
