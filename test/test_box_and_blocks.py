"""The Box and Block Test (emg_hand_sim.evaluation.box_and_blocks, blocks_metrics): the box's
geometry as the test's description gives it, a block meeting the box where only Bullet
knows it, the hand's lowest point against a sampled surface, the user's stages, the
metrics, and a test through the closed loop."""
import numpy as np
import pytest

from emg_hand_sim.evaluation.box_and_blocks import (BlocksRecord, BlocksUser, box_fixtures,
                                                    compartment_centre, in_far_compartment)
from emg_hand_sim.evaluation.pick_and_place import Observation, task_poses
from emg_hand_sim.evaluation.task_spec import Approach, BoxAndBlocks, PickAndPlace
from emg_hand_sim.evaluation.trial import TrialSpec

TABLE = -0.08
TEST = BoxAndBlocks()


def extent(fixtures):
    """The boxes' joint bounds: (low corner, high corner)."""
    lo = np.min([np.subtract(c, h) for c, h in fixtures], axis=0)
    hi = np.max([np.add(c, h) for c, h in fixtures], axis=0)
    return lo, hi


def test_the_box_is_the_tests_53_7_by_25_4_by_8_5_cm_with_a_15_2_cm_partition():
    fixtures = box_fixtures(TEST, TABLE)
    lo, hi = extent(fixtures[:4])
    assert hi - lo == pytest.approx([0.254, 0.537, 0.085])
    assert lo[2] == pytest.approx(TABLE)
    (centre, half) = fixtures[4]
    assert centre[2] + half[2] == pytest.approx(TABLE + 0.152) and centre[1] == 0.0
    near, far = compartment_centre(TEST, -1), compartment_centre(TEST, +1)
    assert near == pytest.approx(far * [1, -1]) and far[1] > 0.1
    # Each compartment's centre lies midway between the partition and its end wall.
    assert far[1] - TEST.wall / 2 == pytest.approx(TEST.length / 2 - TEST.wall - far[1])
    assert in_far_compartment(TEST, (*far, TABLE + 0.0125), TABLE)
    assert not in_far_compartment(TEST, (*near, TABLE + 0.0125), TABLE)
    assert not in_far_compartment(TEST, (*far, TABLE + 0.1), TABLE)


def test_a_block_dropped_on_the_partition_rests_on_it_not_on_the_table():
    """The model integrates a block in the air and Bullet near the table or a fixture: a
    block let go over the partition comes to rest on its top, 15.2 cm up (were it left to
    the model, it would fall through to the table)."""
    from emg_hand_sim.simulator.scene import ObjectSpec
    from emg_hand_sim.simulator.sim_config import SimConfig
    from emg_hand_sim.simulator.simulation import HandSimulation
    top = TABLE + TEST.partition
    block = ObjectSpec("box", (0.0125,) * 3, 0.0094, (0.1, 0.0, top + 0.06))
    sim = HandSimulation(SimConfig(table_height=TABLE, fixtures=box_fixtures(TEST, TABLE)),
                         block)
    try:
        sim.set_base(np.array([-0.3, 0.0, 0.3]), np.array([0.0, 0.0, 0.0, 1.0]))
        for _ in range(600):
            sim.step()
        position, _ = sim.object_pose()
        assert position[2] == pytest.approx(top + 0.0125, abs=2e-3)
        assert sim.resets == 0
    finally:
        sim.close()


def test_the_hands_lowest_point_is_its_lowest_surface_point():
    """Against points sampled on every segment's ellipsoid in the world."""
    from emg_hand_sim.simulator.geometry import quats_to_matrices
    from emg_hand_sim.simulator.simulation import HandSimulation
    from scipy.spatial.transform import Rotation
    sim = HandSimulation()      # with the default object: its step is compiled already
    try:
        turn = Rotation.from_euler("xyz", [2.5, 0.4, -0.3])
        sim.set_base(np.array([0.0, 0.1, 0.2]), turn.as_quat())
        sim.set_joint_positions({"index_mcp_flex": 1.2, "thumb_cmc_abd": 1.0,
                                 "little_pip_flex": 1.4})
        rows = sim.link_states()
        u, v = np.meshgrid(np.linspace(0, np.pi, 60), np.linspace(0, 2 * np.pi, 120))
        sphere = np.stack([np.sin(u) * np.cos(v), np.sin(u) * np.sin(v), np.cos(u)], -1)
        lowest = np.inf
        for seg in sim.segments:
            row = rows[sim.link_index[seg.name]]
            R = quats_to_matrices(row[None, 3:7])[0]
            points = row[:3] + (sphere.reshape(-1, 3) * seg.radii) @ R.T
            lowest = min(lowest, points[:, 2].min())
        assert sim.lowest_point() == pytest.approx(lowest, abs=2e-4)
        assert sim.lowest_point() <= lowest
    finally:
        sim.close()


def observe(t, arrived=True, state="NEUTRAL", arm=(np.zeros(3), None), obj=(0, 0, 0),
            bottom=0.0):
    return Observation(t, arrived, state, "tripod", arm, obj, False, bottom)


def test_the_user_clears_the_partition_drops_the_block_over_the_far_side_and_comes_back():
    task = PickAndPlace()
    spec = TrialSpec(grasp="tripod", pick_and_place=task)
    grasp = (np.array([0.05, -0.13, -0.04]), np.array([0.0, 0.0, 0.0, 1.0]))
    poses = task_poses(task, grasp, np.array([0.0, 0.0, 1.0]))
    user = BlocksUser(spec, poses, TABLE)
    _, move = user.act(observe(0.0, arrived=False))
    assert user.stage == "reach" and move.pose is poses["approach"]
    user.act(observe(1.7))
    assert user.stage == "descend"
    user.act(observe(2.5))
    assert user.stage == "close"
    # Lifted until the lower of the hand (2 cm up) and the block (on the table) clears
    # the partition by the clearance.
    arm = (np.array([0.05, -0.13, -0.04]), grasp[1])
    _, move = user.act(observe(3.0, state="HOLD", arm=arm, obj=(0.1, -0.12, TABLE + 0.0125),
                               bottom=TABLE + 0.02))
    assert user.stage == "lift"
    assert move.pose[0][2] - arm[0][2] == pytest.approx(TEST.partition + TEST.clearance)
    # Carried until the block it sees is over the far compartment's centre.
    high = (arm[0] + [0, 0, 0.18], grasp[1])
    _, move = user.act(observe(4.0, state="HOLD", arm=high, obj=(0.1, -0.12, 0.12)))
    far = compartment_centre(TEST, +1)
    assert user.stage == "carry"
    assert move.pose[0] == pytest.approx(high[0] + [far[0] - 0.1, far[1] + 0.12, 0.0])
    assert user.act(observe(5.0, state="HOLD"))[0] == "hand_open"
    user.act(observe(5.5, state="NEUTRAL", arm=high, bottom=TABLE + 0.1))
    assert user.stage == "raise"
    user.act(observe(6.0, arm=high))
    _, move = user.act(observe(6.5, arm=high))
    assert user.stage == "lower" and move.pose is poses["approach"]
    user.act(observe(7.5))
    assert user.stage == "descend"
    assert user.act(observe(60.0)) == ("rest", None) and user.done


def test_the_metrics_count_the_blocks_moved_and_how_the_others_were_lost():
    from emg_hand_sim.evaluation.blocks_metrics import blocks_metrics
    rec = BlocksRecord(TrialSpec(grasp="tripod"))
    rec.t = [0.0, 30.0, 60.0]
    rec.contacts = [[], [("index_distal", "object", 3.0)], []]
    rec.transfers = [10.0, 40.0]
    rec.outcomes = ["moved", "not lifted", "dropped", "moved", "unfinished"]
    m = blocks_metrics(rec)
    assert m.completed and m.transfers == 2 and m.attempts == 5
    assert (m.dropped, m.not_lifted) == (1, 1) and m.time_per_block == 30.0
    assert m.peak_grip_force == 3.0
    rec.transfers, rec.outcomes = [], ["not lifted"]
    none = blocks_metrics(rec)
    assert not none.completed and none.failure == "no block moved"
    assert np.isnan(none.time_per_block)


def test_a_short_test_through_the_closed_loop_moves_a_block_over_the_partition():
    """Ten seconds of the test with the tripod on the nodes' modules: the hand takes the
    first block from the near compartment and drops it into the far one."""
    from emg_hand_sim.evaluation.box_and_blocks import run_box_and_blocks
    spec = TrialSpec(grasp="tripod", task="box_and_blocks",
                     pick_and_place=PickAndPlace(approach=Approach(180.0, at=(0.08, 0.043,
                                                                              0.028))),
                     box_and_blocks=BoxAndBlocks(duration=10.0))
    rec = run_box_and_blocks(spec)
    assert len(rec.transfers) == 1 and rec.outcomes[0] == "moved"
    k = int(np.searchsorted(rec.t, rec.transfers[0]))
    assert in_far_compartment(TEST, rec.object_world[k][0], TABLE)
    # The next block was put at the pick-up spot, in the near compartment.
    near = compartment_centre(TEST, -1)
    assert np.linalg.norm(rec.object_world[-1][0][:2] - near) < 0.01
    assert rec.resets == 0 and rec.t[-1] == pytest.approx(10.0, abs=0.03)
