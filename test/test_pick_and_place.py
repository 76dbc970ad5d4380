"""Pick and place from the table (emg_hand_sim.evaluation.pick_and_place, task_metrics):
the hand's poses over the object, the scripted user's stages and their events, a whole
task through the closed loop of the nodes' modules, and the metrics' failure modes."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from emg_hand_sim.evaluation.pick_and_place import (Goal, Observation, PickAndPlace,
                                                    ScriptedUser, grasp_pose, hand_turn,
                                                    task_poses)
from emg_hand_sim.evaluation.task_spec import Approach

MOUNT_POS = np.array([0.0, 0.0, -0.01])
MOUNT_ROT = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
PALMAR = MOUNT_ROT.T @ [0.0, 0.0, 1.0]      # the palm's normal in the forearm's frame
THUMB = MOUNT_ROT.T @ [0.0, 1.0, 0.0]       # towards the thumb
FINGERS = MOUNT_ROT.T @ [1.0, 0.0, 0.0]


@pytest.mark.parametrize("roll, pitch, palmar, thumb, fingers", [
    (180.0, 0.0, [0, 0, -1], [0, -1, 0], [1, 0, 0]),      # the palm down
    (90.0, 0.0, [0, -1, 0], [0, 0, 1], [1, 0, 0]),        # to the side, the thumb up
    (180.0, 90.0, [-1, 0, 0], [0, -1, 0], [0, 0, -1]),    # the fingers pointing down
])
def test_the_grasp_pose_puts_the_object_where_the_approach_has_it(roll, pitch, palmar,
                                                                  thumb, fingers):
    at = np.array([0.065, 0.01, 0.028])              # the object against the mounted hand
    standing = np.array([0.1, -0.1, -0.065])
    approach = Approach(roll, pitch, tuple(at))
    pos, orn = grasp_pose(standing, approach, MOUNT_POS, MOUNT_ROT)
    R = Rotation.from_quat(orn).as_matrix()
    # The object in the forearm's frame: as in the mounted configuration.
    assert np.allclose(R.T @ (standing - pos), MOUNT_ROT.T @ (at - MOUNT_POS))
    for axis, world in ((PALMAR, palmar), (THUMB, thumb), (FINGERS, fingers)):
        assert np.allclose(R @ axis, world, atol=1e-12)
    back = -hand_turn(approach).apply([0.0, 0.0, 1.0])
    assert np.allclose(back, -np.asarray(palmar), atol=1e-12)
    poses = task_poses(PickAndPlace(), (pos, orn), back)
    assert np.allclose(poses["lifted"][0] - pos, [0.0, 0.0, 0.1])
    assert np.allclose(poses["approach"][0] - pos, 0.08 * back)


def test_an_approach_and_the_suites_table_of_them_refuse_what_they_cannot_take():
    with pytest.raises(ValueError, match="roll"):
        Approach(roll=200.0)
    with pytest.raises(ValueError, match="pitch"):
        Approach(pitch=-95.0)
    side, pair = Approach(90.0), Approach(90.0, at=(0.1, 0.0, 0.03))
    task = PickAndPlace(approaches=(("power", side), ("power:bar", pair)))
    assert task.approach_for("power", "bar") == pair
    assert task.approach_for("power", "thick_bar") == side
    assert task.approach_for("tripod", "box") == Approach()


def observe(t, arrived=True, state="NEUTRAL", grasp="tripod", arm=(np.zeros(3), None),
            obj=(0.0, 0.0, 0.0), on_table=False):
    return Observation(t, arrived, state, grasp, arm, obj, on_table)


def scripted_user(task=PickAndPlace()):
    poses = task_poses(task, (np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])),
                       np.array([0.0, 0.0, 1.0]))
    goal = Goal(target=(0.3, 0.1), rest_height=-0.06, back=np.array([0.0, 0.0, 1.0]))
    return ScriptedUser(task, "tripod", poses, goal), poses


def test_the_scripted_user_waits_for_each_event_it_sees():
    user, poses = scripted_user()
    intent, move = user.act(observe(0.0, arrived=False, grasp=""))
    assert user.stage == "reach" and intent == "select_tripod" and move.pose is poses["approach"]
    assert user.act(observe(0.3, arrived=False, grasp=""))[1] is None   # one move a stage
    assert user.act(observe(0.7, arrived=False))[0] == "rest"
    user.act(observe(1.2, arrived=True))             # arrived, but the preshape takes 1 s
    assert user.stage == "reach"
    user.act(observe(1.7, arrived=True))
    assert user.stage == "descend"
    user.act(observe(2.0, arrived=False))
    assert user.stage == "descend"
    intent, _ = user.act(observe(2.5, arrived=True))
    assert user.stage == "close" and intent == "hand_close"
    assert user.act(observe(2.8, state="CLOSING"))[0] == "hand_close"
    intent, move = user.act(observe(3.0, state="HOLD"))
    assert user.stage == "lift" and intent == "rest" and move.pose is poses["lifted"]
    # The carry takes the object, where the user sees it, over the target.
    arm = (np.array([0.1, 0.0, 0.05]), np.array([0.0, 0.0, 0.0, 1.0]))
    _, move = user.act(observe(3.5, state="HOLD", arm=arm, obj=(0.12, -0.01, 0.04)))
    assert user.stage == "carry"
    assert np.allclose(move.pose[0], [0.1 + 0.18, 0.11, 0.05]) and move.pose[1] is arm[1]
    # The put-down lowers it until it stands on the table.
    _, move = user.act(observe(4.0, state="HOLD", arm=arm, obj=(0.3, 0.1, 0.04)))
    assert user.stage == "put_down" and np.allclose(move.pose[0], [0.1, 0.0, -0.05])
    user.act(observe(4.5, state="HOLD"))
    assert user.stage == "open"
    assert user.act(observe(4.6, state="HOLD"))[0] == "hand_open"
    # A hand that closed again after Hold is opened too; an opening one is left to open.
    assert user.act(observe(4.7, state="CLOSING"))[0] == "hand_open"
    assert user.act(observe(4.8, state="OPENING"))[0] == "rest"
    _, move = user.act(observe(5.0, state="NEUTRAL", arm=arm))
    assert user.stage == "withdraw" and np.allclose(move.pose[0], [0.1, 0.0, 0.13])
    user.act(observe(5.5))
    assert user.stage == "settle" and not user.done
    user.act(observe(6.1))
    assert user.done


def test_the_put_down_stops_short_when_the_object_or_the_hand_touches_the_table():
    user, _ = scripted_user()
    for t, state in ((0.0, "NEUTRAL"), (1.7, "NEUTRAL"), (2.5, "NEUTRAL"), (3.0, "HOLD"),
                     (3.5, "HOLD"), (4.0, "HOLD")):
        user.act(observe(t, state=state))
    assert user.stage == "put_down"
    assert user.act(observe(4.1, arrived=False, state="HOLD"))[1] is None
    _, move = user.act(observe(4.2, arrived=False, state="HOLD", on_table=True))
    assert move.stop
    assert user.act(observe(4.25, arrived=False, state="HOLD", on_table=True))[1] is None
    user.act(observe(4.3, arrived=True, state="HOLD", on_table=True))
    assert user.stage == "open"


def test_the_scripted_user_gives_up_a_stage_after_its_timeout():
    user, _ = scripted_user(PickAndPlace(stage_timeout=2.0))
    user.act(observe(0.0, arrived=False, grasp=""))
    user.act(observe(1.9, arrived=False, grasp=""))
    assert user.stage == "reach"
    user.act(observe(2.1, arrived=False, grasp=""))
    assert user.stage == "descend"


STAGES = ["reach", "descend", "close", "lift", "carry", "put_down", "open", "withdraw",
          "settle"]


def synthetic_record(lifted_until=None, end_xy=(0.1, 0.1), released=True, tilt=0.0,
                     axis="x"):
    """A pick and place's record, written by hand: one stage a second, the object
    touched from the descent on, lifted 10 cm over the lift and carried (dropped at
    ``lifted_until`` [s] if given), put down at ``end_xy`` turned at the end by ``tilt``
    [deg] about ``axis``."""
    from emg_hand_sim.evaluation.pick_and_place import TaskRecord
    from emg_hand_sim.evaluation.trial import TrialSpec
    rec = TaskRecord(TrialSpec(grasp="tripod"), rest_height=-0.065, target=(0.1, 0.1))
    rec.stages = [(float(k), s) for k, s in enumerate(STAGES)]
    upright = np.array([0.0, 0.0, 0.0, 1.0])
    for k in range(0, 900):
        t = k * 0.01
        carried = 3.0 <= t < 6.0 and (lifted_until is None or t < lifted_until)
        held = 1.5 <= t < 6.5 and (lifted_until is None or t < lifted_until)
        lift = 0.1 * min(1.0, t - 3.0) if carried and t < 5.0 else (0.1 if carried else 0.0)
        xy = np.array([0.1, -0.1]) if t < 4.0 or not carried and t < 5.0 else np.array(end_xy)
        if lifted_until is not None and t >= lifted_until:
            xy = np.array([0.1, -0.1])
        q = upright if t < 8.0 else Rotation.from_euler(axis, tilt, degrees=True).as_quat()
        rec.t.append(t)
        rec.object_world.append((np.array([*xy, -0.065 + lift]), q))
        rec.object_in_palm.append(np.zeros(3))
        touching = held or (not released and t >= 6.5)
        rec.contacts.append([("index_distal", "object", 2.0)] if touching else [])
        rec.state.append("HOLD" if held else "NEUTRAL")
    return rec


def test_the_metrics_say_a_completed_task_and_name_each_failure_mode():
    from emg_hand_sim.evaluation.task_metrics import task_metrics
    done = task_metrics(synthetic_record())
    assert done.completed and done.failure == "" and done.drops == 0
    assert done.completion_time == pytest.approx(7.0) and done.peak_grip_force == 2.0
    assert done.placement_error == pytest.approx(0.0)
    dropped = task_metrics(synthetic_record(lifted_until=4.5))
    assert not dropped.completed and dropped.failure == "dropped in the carry"
    assert dropped.drops == 1 and np.isnan(dropped.completion_time)
    assert task_metrics(synthetic_record(released=False)).failure == "not released"
    assert task_metrics(synthetic_record(tilt=40.0)).failure == "knocked over"
    # Turned about the vertical it still stands: upright is its tilt, not its turn.
    assert task_metrics(synthetic_record(tilt=90.0, axis="z")).completed
    assert task_metrics(synthetic_record(end_xy=(0.1, 0.05))).failure == "misplaced"


def test_a_power_grasp_picks_and_places_a_standing_bar_through_the_closed_loop():
    """The whole task on the nodes' modules, the hand coming from the side as the suite's
    approach for the thick bar has it: the user goes through every stage, the controller
    closes and opens, the bar is lifted, carried, stood on the table at the target,
    upright, and let go (handed from Bullet to the model and back), and the arm ends drawn
    back out of the palm's way from where the hand opened."""
    from emg_hand_sim.evaluation.pick_and_place import run_task
    from emg_hand_sim.evaluation.task_metrics import task_metrics
    from emg_hand_sim.evaluation.trial import TrialSpec
    from emg_hand_sim.simulator.scene import ObjectSpec
    approach = Approach(90.0, at=(0.095, 0.0, 0.028))
    task = PickAndPlace(approach=approach)
    bar = ObjectSpec("box", (0.016, 0.016, 0.045), 0.05)
    rec = run_task(TrialSpec(grasp="power", obj=bar, task="pick_and_place",
                             pick_and_place=task), task)
    assert [s for _, s in rec.stages] == STAGES + ["done"]
    assert {"CLOSING", "HOLD", "OPENING", "NEUTRAL"} <= set(rec.state) and rec.resets == 0
    m = task_metrics(rec)
    assert m.completed, m.failure
    assert m.placement_error < task.tolerance and m.drops == 0
    # The hand-over: Bullet holds the bar on the table, the model once it is lifted and
    # through the carry, Bullet again once it stands at the target.
    stage_at = dict((stage, t) for t, stage in rec.stages)
    t = np.asarray(rec.t)
    carried = (t >= stage_at["carry"]) & (t < stage_at["put_down"])
    assert rec.in_bullet[0] and rec.in_bullet[-1]
    assert not any(np.asarray(rec.in_bullet)[carried])
    opened = dict((stage, t) for t, stage in rec.stages)["withdraw"]
    k = int(np.searchsorted(rec.t, opened))
    back = -hand_turn(approach).apply([0.0, 0.0, 1.0])
    assert rec.base_world[-1] - rec.base_world[k] == pytest.approx(task.standoff * back,
                                                                   abs=2e-3)


def test_the_task_suite_loads_runs_a_row_of_its_metrics_and_a_bad_task_is_refused(tmp_path):
    from emg_hand_sim.evaluation.runner import run_row
    from emg_hand_sim.evaluation.suite import SuiteError, load_suite, suite_parts
    from emg_hand_sim.evaluation.task_metrics import TaskMetrics
    from harness import ROOT
    pick, blocks = suite_parts(load_suite(ROOT / "config" / "eval_tasks.yaml"))
    assert pick.base.task == "pick_and_place" and len(pick.rows) == 2 * 11
    assert blocks.base.task == "box_and_blocks" and len(blocks.rows) == 2 * 2
    row = run_row(pick.rows[0], pick.objects, pick.base)
    assert row["error"] == "" and set(TaskMetrics.__dataclass_fields__) <= set(row)
    bad = tmp_path / "bad.yaml"
    bad.write_text((ROOT / "config" / "eval_tasks.yaml").read_text().replace(
        "task: pick_and_place", "task: juggling"))
    with pytest.raises(SuiteError, match="task 'juggling'"):
        load_suite(bad)
