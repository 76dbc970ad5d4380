"""The grasp controller core and the grasp library."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emg_hand_sim.hand.model import DIGITS
from grasp_controller.controller import ControllerParams, GraspController, Inputs
from grasp_controller.grasps import GraspLibraryError, load_grasps
from grasp_controller.state_machine import State

from harness import ROOT

GRASPS = load_grasps(ROOT / "config" / "grasps.yaml")


def test_library_has_the_papers_grasps_and_more():
    assert {"lateral", "tripod", "power", "spherical", "pinch", "hook", "point"} <= set(GRASPS)
    lat, tri = GRASPS["lateral"], GRASPS["tripod"]
    # Section IV: lateral = minimal thumb opposition, all fingers fully flexed.
    assert lat.preshape["thumb_cmc_abd"] < 0.3
    assert set(lat.flexed) == {"index", "middle", "ring", "little"}
    assert set(lat.closing) == {"thumb"}
    # Tripod: little and ring flexed, index and middle abducted, thumb opposed.
    assert set(tri.flexed) == {"ring", "little"}
    assert tri.preshape["index_mcp_abd"] > 0 and tri.preshape["middle_mcp_abd"] > 0
    assert tri.preshape["thumb_cmc_abd"] > 0.8
    assert set(tri.closing) == {"thumb", "index", "middle"}


@pytest.mark.parametrize("text,msg", [
    ("g: {preshape: {elbow_flex: 0.1}, closing: {thumb: 0}, hold_torque: 0.05}",
     "preshape joint 'elbow_flex' is not a directly driven joint"),
    ("g: {preshape: {}, closing: {pinky: 0}, hold_torque: 0.05}", "unknown actuator 'pinky'"),
    ("g: {preshape: {thumb_cmc_abd: 3.0}, closing: {thumb: 0}, hold_torque: 0.05}",
     "outside"),
    ("g: {preshape: {}, closing: {thumb: -1}, hold_torque: 0.05}", "must be >= 0"),
    ("g: {preshape: {}, closing: {thumb: 0}, hold_torque: 0}", "hold_torque"),
    ("g: {preshape: {}, flexed: [thumb], closing: {thumb: 0}, hold_torque: 0.05}",
     "both flexed and closing"),
])
def test_library_validation_names_what_is_wrong(tmp_path, text, msg):
    f = tmp_path / "g.yaml"
    f.write_text(text)
    with pytest.raises(GraspLibraryError, match=msg):
        load_grasps(f)


def inputs(t, hand=0.0, grasp="lateral", force=None, vel=None, sensing_time=None, obj=None,
           pos=None, state_time=None):
    """The controller's inputs at t: a sensing vector and a joint state from the hand just
    received unless told otherwise."""
    return Inputs(t=t, hand=hand, grasp=grasp,
                  sensing_time=t if sensing_time is None else sensing_time,
                  digit_force=force or {}, joint_velocity=vel or {}, object_speed=obj,
                  joint_position=pos or {}, state_time=t if state_time is None else state_time)


def test_lateral_sequence_torques():
    c = GraspController(GRASPS)
    cmd = c.update(inputs(0.0, 0.0, "lateral"))
    assert cmd.state == State.NEUTRAL and c.sm.grasp == "lateral"
    assert cmd.actuator_torque["index"] == 0.0      # the flexed fingers' torque starts at 0
    assert dict((j, q) for j, m, q, _ in cmd.joints if m == "position")["thumb_cmc_abd"] == 0.15
    cmd = c.update(inputs(0.01, 0.5))
    assert cmd.state == State.CLOSING
    tq = []
    for k in range(2, 40):                  # no thumb motion: the speed loop raises torque
        tq.append(c.update(inputs(k * 0.01, 0.0)).actuator_torque["thumb"])
    assert np.all(np.diff(tq) >= 0) and tq[-1] > 0
    # Hold: the torque that holds the thumb's springs at its posture, plus the grip. At
    # this posture the thumb's IP spring pulls hardest: k (theta - theta0) / r, from the
    # bond graph's parameters (k 0.12 N m/rad, r 7 mm, pre-load 0.2 rad; motor pulley 1 cm).
    posture = {"thumb_cmc_flex": 0.3, "thumb_mcp_flex": 0.2, "thumb_ip_flex": 0.1}
    springs = 0.01 * (0.12 * (0.1 + 0.2) / 0.007)
    grip = GRASPS["lateral"].hold_torque
    cmd = c.update(inputs(0.4, 0.0, force={"thumb": 0.5}, pos=posture))
    assert cmd.state == State.HOLD
    assert cmd.actuator_torque["thumb"] == pytest.approx(springs + grip)
    cmd = c.update(inputs(0.41, 0.8, force={"thumb": 0.5}, pos=posture))
    assert cmd.state == State.SQUEEZE
    base = springs + grip
    assert cmd.actuator_torque["thumb"] == pytest.approx(base + 0.8 * (0.15 - base))
    # Back in Hold, wherever the Squeeze took the thumb: the torque of before, in balance
    # with the object where the thumb first touched it.
    cmd = c.update(inputs(0.42, 0.0, force={"thumb": 0.5},
                          pos={"thumb_cmc_flex": 0.6, "thumb_mcp_flex": 0.5,
                               "thumb_ip_flex": 0.4}))
    assert cmd.state == State.HOLD
    assert cmd.actuator_torque["thumb"] == pytest.approx(springs + grip)
    cmd = c.update(inputs(0.43, -0.5, force={"thumb": 0.5}))
    assert cmd.state == State.OPENING and cmd.actuator_torque["thumb"] == 0.0
    cmd = c.update(inputs(0.44, 0.0))
    assert cmd.state == State.NEUTRAL


def test_a_contact_made_while_the_user_still_closes_sets_up_the_hold_under_the_squeeze():
    """Contact and the user's signal in the same update: Closing, Hold, Squeeze at once.
    The Squeeze rests on the Hold's torque (the springs' share at the posture of the
    touch plus the grip), and so does the Hold it returns to."""
    c = GraspController(GRASPS)
    c.update(inputs(0.0, 0.0, "lateral"))
    c.update(inputs(0.01, 0.5))
    for k in range(2, 40):                  # the thumb has stopped: a touch is contact
        c.update(inputs(k * 0.01, 0.5))
    posture = {"thumb_cmc_flex": 0.3, "thumb_mcp_flex": 0.2, "thumb_ip_flex": 0.1}
    base = 0.01 * (0.12 * (0.1 + 0.2) / 0.007) + GRASPS["lateral"].hold_torque
    cmd = c.update(inputs(0.4, 0.8, force={"thumb": 0.5}, pos=posture))
    assert cmd.state == State.SQUEEZE
    assert cmd.actuator_torque["thumb"] == pytest.approx(base + 0.8 * (0.15 - base))
    cmd = c.update(inputs(0.41, 0.0, force={"thumb": 0.5}, pos=posture))
    assert cmd.state == State.HOLD
    assert cmd.actuator_torque["thumb"] == pytest.approx(base)


def test_the_flexed_digits_torque_rises_at_the_flexing_rate_to_the_flexed_torque():
    c = GraspController(GRASPS, ControllerParams(flexed_torque=0.12, flexing_rate=0.2))
    fingers = ("index", "middle", "ring", "little")
    seen = []
    for k in range(101):                                    # 1 s at 100 Hz
        cmd = c.update(inputs(k * 0.01, 0.0, "lateral"))
        assert len({cmd.actuator_torque[d] for d in fingers}) == 1     # all four alike
        seen.append(cmd.actuator_torque["index"])
    assert seen[0] == 0.0 and np.allclose(np.diff(seen[:60]), 0.2 * 0.01)
    assert seen[59] == pytest.approx(0.118) and seen[60:] == pytest.approx([0.12] * 41)
    assert cmd.actuator_torque["thumb"] == 0.0


def test_the_flexed_digits_torque_is_held_without_input_or_the_hands_state():
    c = GraspController(GRASPS)
    prm = c.params
    for k in range(11):
        c.update(inputs(k * 0.01, 0.0, "lateral"))

    def held(t0, t1, **missing):
        """The flexed fingers' torques from t0 to t1 [s] with the input or the hand's
        state last heard at t0, once that is over its timeout."""
        out = []
        for k in range(round(t0 * 100), round(t1 * 100)):
            cmd = c.update(inputs(k * 0.01, 0.0, **{m: t0 for m in missing}))
            if cmd.timed_out or cmd.state_stale:
                out.append(cmd.actuator_torque["index"])
        return out

    no_input = held(0.1, 0.9, sensing_time=True)                # 0.3 s of it timed out
    assert len(no_input) > 20 and len(set(no_input)) == 1 and no_input[0] < prm.flexed_torque
    rises = c.update(inputs(0.9, 0.0)).actuator_torque["index"]
    assert rises > no_input[0]                                  # input again: it rises
    no_state = held(0.91, 1.1, state_time=True)
    assert len(no_state) > 5 and len(set(no_state)) == 1 and no_state[0] < prm.flexed_torque


def test_digits_held_flexed_never_get_more_than_max_torque():
    c = GraspController(GRASPS, ControllerParams(flexed_torque=0.2, max_torque=0.1))
    for k in range(201):
        cmd = c.update(inputs(k * 0.01, 0.0, "lateral"))
        assert max(cmd.actuator_torque.values()) <= 0.1
    assert [cmd.actuator_torque[d] for d in ("index", "middle", "ring", "little")] == [0.1] * 4


def test_an_open_signal_releases_the_flexed_digits_until_the_hand_closes_again():
    """Over every state: the flexed digits are flexed in the selected grasp's Neutral,
    Closing, Hold and Squeeze, released in Extend and from Opening until the next
    Closing (or a grasp's selection), flexed again in the Neutral after an Extend."""
    c = GraspController(GRASPS)
    flexed, t = True, [0.0]

    def step(hand, grasp="lateral", force=None):
        """The state, and whether index and ring are flexing (their torque above 0)."""
        t[0] += 0.01
        cmd = c.update(inputs(t[0], hand, grasp, force=force))
        return cmd.state, cmd.actuator_torque["index"] > 0, cmd.actuator_torque["ring"] > 0

    step(0.0)
    assert step(0.0) == (State.NEUTRAL, flexed, flexed)        # selected: preshaped
    assert step(-0.5) == (State.EXTEND, False, False)
    assert step(0.0) == (State.NEUTRAL, flexed, flexed)        # back to the preshape
    assert step(0.5) == (State.CLOSING, flexed, flexed)
    assert step(-0.5) == (State.NEUTRAL, flexed, flexed)       # an interrupted Closing
    assert step(0.5)[0] == State.CLOSING
    for _ in range(40):                                        # the thumb stops on it
        state, index, _ = step(0.0, force={"thumb": 0.5})
    assert (state, index) == (State.HOLD, flexed)
    assert step(0.5, force={"thumb": 0.5}) == (State.SQUEEZE, flexed, flexed)
    assert step(-0.5, force={"thumb": 0.5}) == (State.OPENING, False, False)   # released
    assert step(0.0) == (State.NEUTRAL, False, False)          # and stays released
    assert step(-0.5) == (State.EXTEND, False, False)
    assert step(0.0) == (State.NEUTRAL, False, False)
    # Another grasp's selection preshapes it: the tripod's ring and little flex, its
    # closing index does not.
    assert step(0.0, "tripod") == (State.NEUTRAL, False, flexed)
    assert step(-0.5, "tripod") == (State.EXTEND, False, False)
    assert step(0.0, "tripod") == (State.NEUTRAL, False, flexed)
    assert step(0.5, "tripod") == (State.CLOSING, False, flexed)   # index before its delay


def test_a_regrasp_during_opening_flexes_the_released_digits_again():
    c = GraspController(GRASPS)
    _hold(c)
    assert c.update(inputs(10.5, -0.5, force={"thumb": 0.5})).actuator_torque["index"] == 0.0
    cmd = c.update(inputs(10.51, 0.5))
    assert cmd.state == State.CLOSING
    assert cmd.actuator_torque["index"] == pytest.approx(c.params.flexing_rate * 0.01)


def test_contact_ends_closing_only_once_the_object_stops_the_digit():
    """A closing digit that touches the object while it still moves (resting against it
    when Closing began, or sliding along it) is not yet contact; stopped by it, it is."""
    c = GraspController(GRASPS)
    c.update(inputs(0.0, 0.0, "lateral", force={"thumb": 0.5}))
    c.update(inputs(0.01, 0.5, force={"thumb": 0.5}))
    moving = {"thumb_cmc_flex": 1.0, "thumb_mcp_flex": 0.5}
    t = 0.02
    while t < 0.6:
        cmd = c.update(inputs(t, 0.0, force={"thumb": 0.5}, vel=moving))
        assert cmd.state == State.CLOSING, t
        t += 0.01
    t_stop = t
    # (Touching and moving for contact_time is contact too: a contact that chatters.)
    assert t_stop < c.params.contact_time
    while cmd.state == State.CLOSING and t < 2.0:
        cmd = c.update(inputs(t, 0.0, force={"thumb": 0.5}))
        t += 0.01
    assert cmd.state == State.HOLD
    assert t - t_stop == pytest.approx(c.params.stall_time, abs=0.015)
    # Touching and never still (chattering): contact after contact_time of touch.
    c = GraspController(GRASPS)
    c.update(inputs(0.0, 0.0, "lateral"))
    c.update(inputs(0.01, 0.5))
    t, k = 0.02, 0
    while c.sm.state == State.CLOSING and t < 3.0:
        wobble = {"thumb_cmc_flex": 0.5 if k % 2 else -0.5}
        c.update(inputs(t, 0.0, force={"thumb": 0.5}, vel=wobble))
        t, k = t + 0.01, k + 1
    assert c.sm.state == State.HOLD
    assert t - 0.02 == pytest.approx(c.params.contact_time, abs=0.015)


def test_slip_raises_the_hold_torque_up_to_the_maximum():
    c = GraspController(GRASPS)
    c.update(inputs(0.0, 0.0, "power"))
    c.update(inputs(0.01, 0.5, "power"))
    touch = {d: 1.0 for d in DIGITS}
    for k in range(2, 30):
        cmd = c.update(inputs(k * 0.01, 0.0, "power", force=touch))
    assert cmd.state == State.HOLD
    before = cmd.actuator_torque["index"]
    for k in range(30, 400):
        cmd = c.update(inputs(k * 0.01, 0.0, "power", force=touch, obj=0.05))
    assert cmd.actuator_torque["index"] > before
    assert max(cmd.actuator_torque.values()) <= c.params.max_torque


def test_loss_of_input_keeps_the_grip_and_starts_nothing():
    c = GraspController(GRASPS)
    c.update(inputs(0.0, 0.0, "lateral"))
    c.update(inputs(0.01, 0.5))
    for k in range(2, 31):                  # the thumb on the object, stopped by it
        cmd = c.update(inputs(k * 0.01, 0.0, force={"thumb": 1.0}))
    assert cmd.state == State.HOLD
    held = cmd.actuator_torque["thumb"]
    # No sensing vector after t = 0.3 s: once the 0.5 s timeout has passed, with the object
    # slipping and stale commands around, the grip is kept and the force does not rise.
    for k in range(81, 250):
        cmd = c.update(Inputs(t=k * 0.01, hand=0.9, grasp="tripod", sensing_time=0.3,
                              digit_force={"thumb": 1.0}, object_speed=0.1,
                              wrist_rotation=1.0, state_time=k * 0.01))
        assert cmd.state == State.HOLD and cmd.actuator_torque["thumb"] == held
        assert all(w == 0.0 for j, m, _, w in cmd.joints if m == "velocity")
    assert cmd.timed_out and c.sm.grasp == "lateral"
    # Input returns: it acts again.
    cmd = c.update(inputs(2.6, 0.9, force={"thumb": 1.0}))
    assert not cmd.timed_out and cmd.state == State.SQUEEZE


def test_without_input_a_lost_contact_does_not_drop_the_grip():
    c = GraspController(GRASPS)
    c.update(inputs(0.0, 0.0, "lateral"))
    c.update(inputs(0.01, 0.5))
    for k in range(2, 31):
        cmd = c.update(inputs(k * 0.01, 0.0, force={"thumb": 1.0}))
    assert cmd.state == State.HOLD
    held = cmd.actuator_torque["thumb"]
    # No sensing vector after 0.3 s and, from 1.0 s, the thumb touches nothing: a loss
    # would start a Closing from no torque; the grip is kept instead.
    for k in range(31, 200):
        cmd = c.update(inputs(k * 0.01, 0.0, sensing_time=0.3,
                              force={"thumb": 1.0} if k < 100 else {}))
        assert cmd.state == State.HOLD and cmd.actuator_torque["thumb"] == held
    # Input returns at 2.0 s: the loss is timed from then (loss_time), and decided.
    for k in range(200, 260):
        t = k * 0.01
        cmd = c.update(inputs(t, 0.0))
        if t - 1.99 < c.params.loss_time - 1e-9:
            assert cmd.state == State.HOLD, t
    assert cmd.state == State.CLOSING


def test_no_closing_and_no_decisions_without_the_hands_state():
    c = GraspController(GRASPS)
    # Never heard the hand: the close signal starts Closing, but the thumb gets no torque
    # and its speed loop does not wind up, however long it lasts; the wrist stays still.
    c.update(inputs(0.0, 0.0, "lateral", state_time=-1.0))
    for k in range(1, 60):
        cmd = c.update(Inputs(t=k * 0.01, hand=0.5 if k < 10 else 0.0, grasp="lateral",
                              sensing_time=k * 0.01, wrist_rotation=1.0,
                              digit_force={"thumb": 1.0}))
        assert cmd.state_stale and cmd.state == State.CLOSING
        assert cmd.actuator_torque["thumb"] == 0.0 and c.integral["thumb"] == 0.0
        assert all(w == 0.0 for _, m, _, w in cmd.joints if m == "velocity")
    # The hand is heard: Closing goes on from rest, the speed loop rising from 0.
    moving = {"thumb_cmc_flex": 1.0}
    tq = [c.update(inputs(0.6 + k * 0.01, vel=moving)).actuator_torque["thumb"]
          for k in range(1, 20)]
    assert not c.state_stale and 0.0 < tq[0] < tq[-1] <= c.params.max_torque
    # A joint state older than state_timeout: the torque is held, no contact is decided
    # from the stale touch, and once the hand is heard again the touch counts afresh.
    last, stale_steps, held = 0.8, 0, None
    for k in range(1, 50):
        t = 0.8 + k * 0.01
        cmd = c.update(inputs(t, force={"thumb": 1.0}, state_time=last))
        assert cmd.state == State.CLOSING
        assert cmd.state_stale == (t - last > c.params.state_timeout)
        if cmd.state_stale:
            assert cmd.actuator_torque["thumb"] == held
            stale_steps += 1
        else:
            held = cmd.actuator_torque["thumb"]
    assert stale_steps > 30 and held > 0
    for k in range(1, 31):              # touching and stopped: Contact after stall_time
        cmd = c.update(inputs(1.3 + k * 0.01, force={"thumb": 1.0}))
        if k * 0.01 < c.params.stall_time - 1e-9:
            assert cmd.state == State.CLOSING
    assert cmd.state == State.HOLD
    # Holding with a stale state, touching nothing, the object moving: no loss decided, no
    # slip increase; the grip is kept.
    grip = cmd.actuator_torque["thumb"]
    for k in range(1, 80):
        cmd = c.update(inputs(1.6 + k * 0.01, obj=0.5, state_time=1.45))
        assert cmd.state == State.HOLD and cmd.actuator_torque["thumb"] == pytest.approx(grip)
    # Heard again, touching nothing: the loss is timed from the last stale update
    # (loss_time), not from the last touch.
    last_stale = 1.6 + 79 * 0.01
    for k in range(1, 40):
        t = 2.4 + k * 0.01
        cmd = c.update(inputs(t))
        if t - last_stale < c.params.loss_time - 1e-9:
            assert cmd.state == State.HOLD
    assert cmd.state == State.CLOSING


def test_unknown_grasp_ignored_and_wrist_limits():
    c = GraspController(GRASPS)
    c.update(inputs(0.0, 0.0, "frisbee"))
    assert c.sm.grasp == ""
    inp = inputs(0.01, 0.0, "")
    inp.wrist_rotation = 1.0
    inp.joint_position = {"wrist_rotation": c.hand.joint("wrist_rotation").upper}
    cmd = c.update(inp)
    w = {j: v for j, m, _, v in cmd.joints if m == "velocity"}
    assert w["wrist_rotation"] == 0.0                  # at its limit
    inp.wrist_rotation = -0.5
    assert {j: v for j, m, _, v in c.update(inp).joints if m == "velocity"}["wrist_rotation"] \
        == pytest.approx(-0.5 * c.params.max_wrist_speed)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1),
                          st.sampled_from(["", "lateral", "tripod", "power", "x"]),
                          st.booleans(), st.booleans(), st.floats(0, 0.2), st.booleans()),
                min_size=1, max_size=80))
def test_invariants_of_the_controller(seq):
    c = GraspController(GRASPS)
    t = 0.0
    for hand, grasp, touch, drop_input, obj, drop_state in seq:
        t += 0.01
        prev_state, prev_grasp = c.sm.state, c.sm.grasp
        prev_torque = dict(c.torque)
        cmd = c.update(Inputs(t=t, hand=hand, grasp=grasp,
                              sensing_time=t - (1.0 if drop_input else 0.0),
                              digit_force={d: 1.0 for d in DIGITS} if touch else {},
                              object_speed=obj, wrist_rotation=0.5,
                              state_time=t - (1.0 if drop_state else 0.0)))
        assert all(0.0 <= v <= c.params.max_torque for v in cmd.actuator_torque.values())
        assert cmd.state_stale == drop_state
        if drop_state:
            # No decision on feedback: no Contact (Closing -> Hold), no Lost (-> Closing
            # from Hold or Squeeze); a closing digit's torque only held, or 0 on entry.
            assert not (prev_state == State.CLOSING and cmd.state == State.HOLD)
            assert not (prev_state in (State.HOLD, State.SQUEEZE) and cmd.state == State.CLOSING)
            assert all(w == 0.0 for _, m, _, w in cmd.joints if m == "velocity")
            if cmd.state == State.CLOSING:
                for d in c.grasp.closing:
                    assert cmd.actuator_torque[d] == (prev_torque[d] if prev_state == State.CLOSING
                                                      else 0.0)
        if cmd.state in (State.CLOSING, State.HOLD, State.SQUEEZE):
            assert c.sm.grasp
        if c.sm.grasp != prev_grasp:
            assert prev_state in (State.NEUTRAL, State.EXTEND, State.OPENING)
        if drop_input:
            assert cmd.timed_out
            # No transition but to keep holding: Closing that makes contact holds; the grip
            # is never dropped for a loss (it would start a Closing from no torque).
            assert cmd.state == prev_state \
                or (prev_state == State.CLOSING and cmd.state == State.HOLD)


def _hold(c):
    """Drive a controller into Hold on the lateral grasp; the time reached [s]."""
    posture = {"thumb_cmc_flex": 0.3, "thumb_mcp_flex": 0.2, "thumb_ip_flex": 0.1}
    c.update(inputs(10.0, 0.0))
    c.update(inputs(10.01, 0.5))
    for k in range(2, 40):
        c.update(inputs(10.0 + k * 0.01, 0.0))
    cmd = c.update(inputs(10.4, 0.0, force={"thumb": 0.5}, pos=posture))
    assert cmd.state == State.HOLD and cmd.actuator_torque["thumb"] > 0.05
    return 10.4


def test_a_clock_that_goes_back_restarts_the_controller_in_neutral_without_torque():
    # The simulated hand (the clock's source) restarted: time starts again near 0, and
    # what was received on the old timeline lies in the future.
    c = GraspController(GRASPS)
    t_hold = _hold(c)
    fingers = c.torque["index"]
    cmd = c.update(inputs(0.005, 0.8, sensing_time=t_hold, state_time=t_hold))
    assert c.clock_restarts == 1
    assert cmd.state == State.NEUTRAL and c.sm.grasp == "lateral"
    assert cmd.actuator_torque["thumb"] == 0.0            # no torque on the new hand
    assert fingers > 0 and cmd.actuator_torque["index"] == 0.0   # nor on its flexed ones
    assert cmd.timed_out and cmd.state_stale              # stamps from the future: none
    # Nothing moves until input comes on the new timeline; then a close signal closes.
    for k in range(1, 20):
        cmd = c.update(inputs(0.005 + k * 0.01, 0.8, sensing_time=t_hold, state_time=t_hold))
        assert cmd.state == State.NEUTRAL and cmd.actuator_torque["thumb"] == 0.0
    cmd = c.update(inputs(0.3, 0.8))
    assert cmd.state == State.CLOSING and c.clock_restarts == 1


def test_a_clock_that_goes_forward_or_stays_is_no_restart():
    c = GraspController(GRASPS)
    t = _hold(c)
    for dt in (0.0, 0.0, 0.01, 5.0):                    # stalls, and a jump ahead
        t += dt
        c.update(inputs(t, 0.0, force={"thumb": 0.5}))
    assert c.clock_restarts == 0 and c.sm.state == State.HOLD
