"""A task's user and the arm it moves (emg_hand_sim.evaluation.task_player), and the task
played live as the task_player node plays it (emg_hand_sim.evaluation.live_task): the
user's moves put on the arm's path, stopped short when it says so; intents and stages
reported when new; the table touched by the object or by a press on it; the live task's
lead-in, its turns a chunk apart and never a backlog of them, its poses the in-process
trial's."""
import numpy as np
import pytest

from emg_hand_sim.arm.minimum_jerk import ArmPath
from emg_hand_sim.evaluation.live_task import LEAD_IN_REST, THERE, LiveTask, mount_pose
from emg_hand_sim.evaluation.pick_and_place import TaskLoop
from emg_hand_sim.evaluation.suite import (SuiteError, load_suite, suite_parts, suite_trial,
                                           trial_spec)
from emg_hand_sim.evaluation.task_player import (STOP_TIME, TOUCHING, Move, Seen, TaskPlayer,
                                                 touches_table)
from emg_hand_sim.simulator.contact_model import TABLE_NAME
from harness import ROOT

SUITE = ROOT / "config" / "eval_tasks.yaml"
UP = (0.0, 0.0, 0.0, 1.0)


class _User:
    """A user that answers each turn from a list: (intent, stage, move)."""

    def __init__(self, script):
        self.script, self.k, self.stage, self.done = script, 0, "", False
        self.seen = []

    def act(self, obs):
        self.seen.append(obs)
        intent, self.stage, move = self.script[min(self.k, len(self.script) - 1)]
        self.k += 1
        return intent, move


def _seen(**kw):
    return Seen(kw.get("state", "NEUTRAL"), "", (0.1, 0.0, 0.0), False,
                hand_there=kw.get("there", True))


def test_a_move_goes_on_the_path_from_where_it_ends_and_a_stop_cuts_it_short():
    user = _User([("rest", "reach", Move(((0.2, 0.0, 0.0), UP), 0.5)),
                  ("rest", "reach", None),
                  ("rest", "put_down", Move((), 0.0, stop=True))])
    path = ArmPath(((0.0, 0.0, 0.0), UP))
    player = TaskPlayer(user, path)
    player.turn(0.0, _seen())
    assert len(path.segments) == 1 and np.allclose(path.end[0], (0.2, 0.0, 0.0))
    t_end = path.t_end
    assert t_end > 0.0
    player.turn(0.1, _seen())
    moving = path.state(0.2).velocity[0]
    assert moving > 0.0
    player.turn(0.2, _seen())                 # stopped short, at rest STOP_TIME later
    assert path.t_end == pytest.approx(0.2 + STOP_TIME)
    assert path.end[0][0] < 0.2
    assert np.allclose(path.state(1.0).velocity, 0.0)


def test_arrived_needs_the_path_ended_and_the_forearm_there():
    user = _User([("rest", "reach", None)])
    player = TaskPlayer(user, ArmPath(((0.0, 0.0, 0.0), UP)))
    player.turn(0.0, _seen(there=False))
    player.turn(0.1, _seen(there=True))
    assert [o.arrived for o in user.seen] == [False, True]


def test_intents_and_stages_are_new_only_when_they_change():
    user = _User([("select_power", "reach", None), ("select_power", "reach", None),
                  ("rest", "reach", None), ("rest", "descend", None)])
    player = TaskPlayer(user, ArmPath(((0.0, 0.0, 0.0), UP)))
    turns = [player.turn(0.025 * k, _seen()) for k in range(4)]
    assert [t.new_intent for t in turns] == [True, False, True, False]
    assert [t.new_stage for t in turns] == [True, False, False, True]
    assert [t.stage for t in turns] == ["reach", "reach", "reach", "descend"]


def test_the_table_is_touched_by_the_object_standing_or_by_a_press_on_it():
    rest = -0.035
    assert touches_table(rest + 0.5 * TOUCHING, rest, [])
    assert not touches_table(rest + 2.0 * TOUCHING, rest, [])
    assert touches_table(0.1, rest, [("object", 1.0), (TABLE_NAME, 0.3)])
    assert not touches_table(0.1, rest, [(TABLE_NAME, 0.0), ("object", 5.0)])


@pytest.fixture(scope="module")
def power_spec():
    rows = suite_parts(load_suite(SUITE))[0].rows
    row = next(r for r in rows if r["grasp"] == "power" and r["object"] == "bar")
    return suite_trial(SUITE, row["trial"])


def test_a_suites_trial_is_the_one_hand_eval_runs_numbered_through_its_parts():
    pick, blocks = suite_parts(load_suite(SUITE))
    assert blocks.rows[0]["trial"] == pick.rows[-1]["trial"] + 1
    for part in (pick, blocks):
        for row in (part.rows[0], part.rows[-1]):
            spec = suite_trial(SUITE, row["trial"])
            assert spec == trial_spec(row, part.objects, part.base)
            assert spec.task == part.base.task and spec.seed == row["trial"]
    last = blocks.rows[-1]["trial"]
    with pytest.raises(SuiteError, match=f"trials 0 to {last}"):
        suite_trial(SUITE, last + 1)


def test_the_live_task_plans_the_trials_poses(power_spec):
    live = LiveTask(power_spec, mount_pose(power_spec.sim))
    loop = TaskLoop(power_spec, power_spec.pick_and_place)
    try:
        for name, (p, q) in loop.poses.items():
            assert np.allclose(live.poses[name][0], p) and np.allclose(live.poses[name][1], q)
        assert np.allclose(live.goal.back, loop.back)
        assert live.goal.target == loop.record.target
    finally:
        loop.sim.close()


def test_the_live_task_leads_in_then_takes_a_turn_a_chunk_with_no_backlog(power_spec):
    live = LiveTask(power_spec, mount_pose(power_spec.sim), chunk=0.025)
    assert not live.turn_due(100.0)                  # not begun
    mount = ((0.0, 0.0, 0.0), UP)
    live.begin(2.0, mount)
    start = live.poses["start"]
    lead_in = live.player.path
    assert np.allclose(lead_in.state(2.0).position, mount[0])
    assert np.allclose(lead_in.end[0], start[0])
    first = lead_in.t_end + LEAD_IN_REST
    assert not live.turn_due(first - 1e-6) and live.turn_due(first)
    live.turn(first, Seen("NEUTRAL", "", (0.1, -0.1, -0.035), True))
    assert not live.turn_due(first + 0.02) and live.turn_due(first + 0.0251)
    live.turn(first + 1.0, Seen("NEUTRAL", "", (0.1, -0.1, -0.035), True))   # late
    assert not live.turn_due(first + 1.01) and live.turn_due(first + 1.0251)
    assert live.there(live.player.path.end[0] + np.array([0.5 * THERE, 0.0, 0.0]))
    assert not live.there(live.player.path.end[0] + np.array([2.0 * THERE, 0.0, 0.0]))
    assert live.level("rest") == 0.0 and live.level("hand_close") == power_spec.level
