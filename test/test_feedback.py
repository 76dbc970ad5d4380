"""What the controller reads from the hand (grasp_controller.feedback): each digit's force
on the object, and the object's speed against the forearm."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from emg_hand_sim.hand.model import HandModel
from grasp_controller.feedback import ForearmFrame, ObjectSpeed, digit_object_forces


def test_only_moved_segments_against_the_object_count():
    hand = HandModel()
    forces = digit_object_forces(hand, [
        ("thumb_distal", "object", 1.5),          # the thumb on the object
        ("object", "index_distal", 0.5),          # either side of the pair
        ("index_proximal", "object", 0.25),       # a second contact of the same digit
        ("index_metacarpal", "object", 9.0),      # the palm's segment: no digit moves it
        ("middle_distal", "ring_distal", 7.0),    # the hand against itself
        ("little_distal", "object", math.nan),    # a non-finite force is left out
    ])
    assert forces == {"thumb": 1.5, "index": 0.75, "middle": 0.0, "ring": 0.0, "little": 0.0}


def test_object_speed_from_successive_positions():
    speed = ObjectSpeed()
    assert speed.update(1.0, (0.0, 0.0, 0.0)) is None
    assert speed.update(1.5, (0.3, 0.4, 0.0)) == pytest.approx(1.0)     # 0.5 m in 0.5 s
    # The same stamp again gives no new estimate (no division by zero): the last is kept.
    assert speed.update(1.5, (9.0, 9.0, 9.0)) == pytest.approx(1.0)
    assert speed.update(2.5, (9.0, 9.0, 9.0)) == pytest.approx(0.0)


def test_a_bad_pose_never_poisons_the_speed_after_it():
    speed = ObjectSpeed()
    speed.update(1.0, (0.0, 0.0, 0.0))
    assert speed.update(1.5, (0.3, 0.4, 0.0)) == pytest.approx(1.0)
    assert speed.update(1.6, (math.nan, 0.0, 0.0)) == pytest.approx(1.0)      # rejected
    assert speed.update(math.inf, (0.0, 0.0, 0.0)) == pytest.approx(1.0)      # rejected
    assert speed.rejected == 2
    assert speed.update(2.0, (0.3, 0.4, 0.0)) == pytest.approx(0.0)           # from 1.5
    # One stamp far ahead: the next good one goes back, and starts afresh.
    assert speed.update(1e9, (5.0, 5.0, 5.0)) == pytest.approx(0.0, abs=1e-8)
    assert speed.update(2.5, (0.3, 0.4, 0.0)) is None
    assert speed.update(3.0, (0.3, 0.9, 0.0)) == pytest.approx(1.0)


def test_joint_states_outside_the_joints_ranges_are_a_fault():
    from grasp_controller.feedback import RANGE_TOLERANCE, joint_state_fault
    hand = HandModel()
    names = list(hand.joint_names)
    rest = [hand.joint(j).lower for j in names]

    def fault(**q):
        return joint_state_fault(hand, names + ["other"], [
            q.get(j, r) for j, r in zip(names, rest)] + [99.0])

    mcp = hand.joint("index_mcp_flex")
    assert fault() is None and fault(index_mcp_flex=mcp.upper) is None
    assert fault(index_mcp_flex=mcp.lower - RANGE_TOLERANCE / 2) is None
    assert "index_mcp_flex" in fault(index_mcp_flex=mcp.upper + 2 * RANGE_TOLERANCE)
    assert "wrist_rotation" in fault(wrist_rotation=-100.0)
    # A joint state without every joint of the hand is not the hand's.
    assert "missing" in joint_state_fault(hand, ["index_mcp_flex"], [mcp.upper])
    assert "missing" in joint_state_fault(hand, ["a", "b"], [0.0, 0.0])


def test_contact_forces_that_are_not_the_hands_are_a_fault():
    from grasp_controller.feedback import MAX_CONTACT_FORCE, contacts_fault
    assert contacts_fault([]) is None and contacts_fault([0.0, MAX_CONTACT_FORCE]) is None
    for bad in (math.nan, math.inf, -0.1, 1e308):
        assert "outside" in contacts_fault([1.0, bad])


def test_the_objects_position_is_taken_against_the_forearm_of_the_same_stamp():
    """Paired by stamp whichever comes first; an object carried with the forearm (turned
    and moving) keeps its position in the forearm's frame, so its speed there is zero,
    while its world speed is the arm's."""
    frame, speed = ForearmFrame(), ObjectSpeed()
    assert np.allclose(frame.object(0.0, (0.1, 0.2, 0.3))[1], (0.1, 0.2, 0.3))  # mounted
    held = np.array([0.08, 0.0, 0.03])
    for k in range(1, 6):
        t = 0.01 * k
        base = np.array([0.5 * t, 0.0, 0.1 * t])
        turn = Rotation.from_euler("xz", [2.0 * t, t])
        world = base + turn.apply(held)
        if k % 2:
            assert frame.forearm(t, base, turn.as_quat()) is None
            paired = frame.object(t, world)
        else:
            assert frame.object(t, world) is None
            paired = frame.forearm(t, base, turn.as_quat())
        assert paired[0] == t and np.allclose(paired[1], held)
        speed.update(*paired)
    assert speed.speed == pytest.approx(0.0, abs=1e-9)


def test_an_unpaired_pose_is_dropped_once_it_is_old():
    frame = ForearmFrame()
    frame.forearm(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    assert frame.object(0.0, (0.1, 0.0, 0.0))[1][0] == pytest.approx(0.1)
    frame.object(0.01, (0.1, 0.0, 0.0))                     # its forearm pose never comes
    frame.forearm(0.5, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    assert 0.01 not in frame.objects and 0.5 in frame.forearms
