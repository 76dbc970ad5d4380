"""The grasp controller: the Fig. 3 state machine driving preshape, closing, hold, squeeze
and the wrist (pure Python, the core of the ``grasp_controller`` node).

Per update (the node calls it at a fixed rate):

* Preshape: the grasp's preshape joints are driven to their targets (position mode, at
  ``preshape_speed``) in every state; ``Extend`` opens wider (thumb fully abducted,
  fingers spread); the digits the grasp holds flexed get a torque rising at
  ``flexing_rate`` to ``flexed_torque`` (at most ``max_torque``; held where it is
  without input or the hand's state): they flex onto what lies in the hand rather than
  strike it.
* Closing: each closing actuator starts after its delay (the grasp's relative timing) and
  is driven at a fixed closing speed (the sum of its flexion joints' velocities follows
  ``closing_speed``): the torque that holds its springs at its posture, fed forward, plus
  an integrating speed loop, within [0, ``max_torque``];
  a digit in contact stops closing and holds. ``CONTACT`` once a touching closing digit
  has stopped moving (below ``stall_speed`` for ``stall_time``: the object stops it) or
  has touched for ``contact_time`` (a contact that chatters), and every closing digit
  touches the object or has stopped, or one has touched it for ``settle_time``.
* Hold: each closing digit at the torque that holds its springs at the posture where it
  first touched the object (its bond graph's
  :meth:`~emg_hand_sim.hand.bond_graph.DigitBondGraph.holding_torque`, from the measured joint
  angles; where it stopped, for a digit that touches nothing) plus the grasp's hold
  torque, the grip; the grip is raised by ``slip_gain`` while slip is detected: the
  object (``object/pose``) moving faster than ``slip_speed`` in the world frame (the
  hand's base is fixed; the object's motion with a turning wrist counts too; a real hand
  would use a slip sensor). ``LOST`` when no
  closing digit has touched the object for ``loss_time``.
* Squeeze: Hold's torque + |H| x (``max_torque`` - Hold's torque); a contact made while
  the user still closes sets up the Hold first, and the Squeeze rests on it.
* A closing digit that touches the object before ``CONTACT`` gets Hold's torque.
* Neutral, Extend, Opening: closing digits at 0 torque (their springs open them).
* Release: Opening releases the flexed digits too (0 torque), and they stay released in
  the Neutral after it, until the next Closing or the selection of a grasp: the open
  hand lets go of the object the preshape would otherwise clamp onto the palm. A
  controller that starts afresh (a restart of the hand, a resume in Neutral) starts with
  them released: a restart flexes no digit.
* Wrist: velocity commands, sensing vector x ``max_wrist_speed``, 0 at a joint limit in
  the direction of motion.
* Safety: without a sensing vector for ``input_timeout``, the controller starts no new
  motion and keeps its current grip: no transition but to keep holding (a Closing that
  makes contact goes to Hold; no loss is decided, it is timed afresh when input returns),
  torques frozen (no squeeze, no slip increase), wrist stopped; it resumes when input
  returns.
* Safety: without a joint state from the hand for ``state_timeout`` (or before the first),
  the controller acts on no feedback it does not have: the closing digits' torques are
  held where they are (a digit whose Closing began meanwhile stays at 0, so the hand
  does not close blind and its speed loop does not wind up), no contact or loss is
  decided, the grip is not raised for slip, and the wrist stops. The user's transitions
  still happen; Closing goes on when joint states return.
* Restart of the controller's process: a controller given its predecessor's snapshot
  (:mod:`grasp_controller.resume`) that was holding resumes the Hold at the saved torques
  (a Squeeze as the Hold under it). The hand must confirm it: once joint states come, a
  closing digit must touch the object within ``loss_time``, or the controller drops the
  Hold and goes to Neutral without torque (never to Closing: it does not close on an
  object it cannot feel). A snapshot older than the resume timeout, of another grasp
  library, or from a clock ahead of its own (the hand restarted too) is not resumed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from emg_hand_sim.common.clock import CLOCK_BACK_TOLERANCE, ClockSteps
from emg_hand_sim.hand.bond_graph import hand_bond_graphs
from emg_hand_sim.hand.model import DIGITS, HandModel
from grasp_controller.grasps import Grasp
from grasp_controller.resume import Snapshot
from grasp_controller.state_machine import GraspStateMachine, Input, State, classify


@dataclass(frozen=True)
class ControllerParams:
    threshold: float = 0.1            # [1] |H| below which there is no signal
    closing_speed: float = 2.0        # [rad/s] summed flexion speed of a closing digit
    closing_gain: float = 0.1         # [N m / rad] integral gain of the speed loop
    max_torque: float = 0.15          # [N m] never exceeded
    flexed_torque: float = 0.15       # [N m] digits held flexed (at most max_torque)
    flexing_rate: float = 0.15        # [N m/s] how fast the flexed digits' torque rises
    preshape_speed: float = 2.0       # [rad/s]
    contact_force: float = 0.01       # [N] a digit touches when its contact force exceeds it
    stall_speed: float = 0.05         # [rad/s] a closing digit below it has stopped
    stall_time: float = 0.2           # [s]
    settle_time: float = 0.3          # [s] a closing digit touching this long: Hold
    # [s] a closing digit touching this long is in contact, stopped or not (contact
    # that chatters)
    contact_time: float = 1.0
    loss_time: float = 0.3            # [s] no contact this long in Hold: lost
    slip_speed: float = 0.01          # [m/s]
    slip_gain: float = 0.05           # [N m / s]
    max_wrist_speed: float = 1.5      # [rad/s]
    input_timeout: float = 0.5        # [s]
    state_timeout: float = 0.1        # [s] no joint state from the hand this long: stale


@dataclass
class Inputs:
    t: float                                   # [s]
    hand: float | None = None                  # H of the latest sensing vector (None: none)
    grasp: str = ""
    wrist_rotation: float = 0.0
    wrist_flexion: float = 0.0
    sensing_time: float | None = None          # [s] when the latest sensing vector came
    state_time: float | None = None            # [s] when the hand's latest joint state came
    joint_position: dict = field(default_factory=dict)
    joint_velocity: dict = field(default_factory=dict)
    digit_force: dict = field(default_factory=dict)    # actuator -> contact force [N]
    object_speed: float | None = None          # [m/s]

    @classmethod
    def of(cls, t: float, sensing, sensing_time, state_time, joint_position: dict,
           joint_velocity: dict, digit_force: dict, object_speed) -> "Inputs":
        """The inputs at ``t`` from the latest sensing vector ``sensing`` (anything with
        ``hand``, ``grasp``, ``wrist_rotation`` and ``wrist_flexion``; None: none yet) and
        the hand's latest state: how the node and the trials build them alike."""
        return cls(t=t, hand=sensing.hand if sensing else None,
                   grasp=sensing.grasp if sensing else "",
                   wrist_rotation=sensing.wrist_rotation if sensing else 0.0,
                   wrist_flexion=sensing.wrist_flexion if sensing else 0.0,
                   sensing_time=sensing_time, state_time=state_time,
                   joint_position=joint_position, joint_velocity=joint_velocity,
                   digit_force=digit_force, object_speed=object_speed)


@dataclass
class Command:
    actuator_torque: dict            # actuator -> [N m]
    joints: list                     # (name, mode "position"/"velocity", position, velocity)
    state: State
    changed: bool
    timed_out: bool
    in_contact: list
    state_stale: bool = False        # no recent joint state from the hand


class GraspController:
    def __init__(self, grasps: dict, params: ControllerParams = ControllerParams(),
                 hand: HandModel | None = None, bond_graphs: dict | None = None):
        self.grasps = grasps
        self.params = params
        self.hand = hand or HandModel()
        # The digits' bond graphs (by default those of the simulated hand's default
        # design): their springs' pull.
        self.bond_graph = bond_graphs or hand_bond_graphs(self.hand)
        self.clock_restarts = 0       # times the clock went back (its source restarted)
        self._clock = ClockSteps()
        self._restart(GraspStateMachine())

    def _restart(self, sm: GraspStateMachine, t: float = 0.0) -> None:
        """Start afresh: the state machine ``sm``, no torque, nothing timed."""
        self.sm = sm
        self.torque = {d: 0.0 for d in DIGITS}
        self.hold = {d: 0.0 for d in DIGITS}
        self.spring = {d: 0.0 for d in DIGITS}   # [N m] holding its springs, per digit
        self.integral = {d: 0.0 for d in DIGITS}  # [N m] the speed loop's integral
        self.timed_out = False
        self.state_stale = True
        self._stalled_since = {}
        self._touch_since = {}
        self._contact_seen = t
        self.hand_input = 0.0
        self.flexed_released = True    # the flexed digits at 0 until a Closing or a grasp
        self.flexing = 0.0             # [N m] the flexed digits' torque, rising to its level
        self._resumed_at = None        # [s] a resumed Hold not yet confirmed, timed from
        # None, or a resumed Hold's "pending", "confirmed", "dropped" or "released"
        self.resume_status = None

    def snapshot(self, t: float, wall_time: float) -> Snapshot:
        """What the controller holds at ``t`` [s] (wall clock ``wall_time`` [s])."""
        closing = self.grasp.closing if self.grasp else ()
        return Snapshot(self.sm.state.title, self.sm.grasp,
                        {d: self.spring[d] for d in closing},
                        {d: self.hold[d] for d in closing}, t, wall_time, self.flexing)

    def resume(self, snap: Snapshot, t: float, wall_time: float, max_age: float) -> str:
        """Take over a predecessor's snapshot at ``t`` [s] (wall clock ``wall_time`` [s]);
        what was done, in words. Only a holding snapshot of a known grasp, at most
        ``max_age`` [s] old and not ahead of this clock, resumes a Hold (pending until
        the hand confirms it)."""
        g = self.grasps.get(snap.grasp)
        if g is None:
            return f"not resumed: grasp '{snap.grasp}' is not in the library"
        if wall_time - snap.wall_time > max_age:
            return (f"not resumed: saved {wall_time - snap.wall_time:.1f} s ago (over "
                    f"{max_age:g} s)")
        if t < snap.clock_time - CLOCK_BACK_TOLERANCE:
            return (f"not resumed: saved at {snap.clock_time:.3f} s, ahead of this clock "
                    f"({t:.3f} s): the hand restarted")
        self._restart(GraspStateMachine(snap.grasp), t)
        if not snap.holding:
            return (f"resumed in Neutral with grasp {snap.grasp} (the predecessor was in "
                    f"{snap.state})")
        self.sm.state = self.sm.previous = State.HOLD
        self.sm.entered_at = t
        top = self.params.max_torque
        self.flexed_released = False       # the Hold's flexed digits hold the object too
        self.flexing = min(snap.flexed, self.params.flexed_torque, top)
        for d in g.closing:
            self.spring[d] = min(snap.spring.get(d, 0.0), top)
            self.hold[d] = min(snap.hold.get(d, 0.0), top - self.spring[d])
            self.torque[d] = self.spring[d] + self.hold[d]
        self._resumed_at, self.resume_status = t, "pending"
        return (f"resumed the Hold of grasp {snap.grasp} (the predecessor was in "
                f"{snap.state}); awaiting the hand's contact")

    def _confirm_resumed(self, t: float, touching: list) -> None:
        """Confirm a resumed Hold by a closing digit's touch within ``loss_time`` of the
        hand's state (timed afresh while it is stale), or drop it: Neutral, no torque."""
        if self._resumed_at is None:
            return
        if self.state_stale:
            self._resumed_at = t
        elif any(d in touching for d in self.grasp.closing):
            self._resumed_at, self.resume_status = None, "confirmed"
        elif t - self._resumed_at > self.params.loss_time:
            self._restart(GraspStateMachine(self.sm.grasp), t)
            self.resume_status = "dropped"

    @property
    def grasp(self) -> Grasp | None:
        return self.grasps.get(self.sm.grasp)

    def spring_torque(self, d: str, inp: Inputs) -> float:
        """The actuator torque [N m] that holds digit d's springs at its measured posture."""
        bg = self.bond_graph[d]
        theta = [inp.joint_position.get(j, lo) for j, lo in zip(bg.joints, bg.lower)]
        return bg.holding_torque(theta)

    def digit_speed(self, d: str, inp: Inputs) -> float:
        return sum(inp.joint_velocity.get(j, 0.0) for j in self.hand.flexion_joints(d))

    def update(self, inp: Inputs) -> Command:
        """One control period: the state machine's transitions, then the torques and joint
        commands of the state it is in."""
        t = inp.t
        last = self._clock.last
        if self._clock.back(t):
            # The clock went back: its source (the simulated hand) restarted, and the hand
            # is a new one. Start afresh in Neutral with no torque, the grasp kept.
            self.clock_restarts += 1
            self._restart(GraspStateMachine(self.sm.grasp), t)
        dt = 0.0 if last is None else max(0.0, t - last)
        prm = self.params
        self.timed_out = not _fresh(inp.sensing_time, t, prm.input_timeout)
        self.state_stale = not _fresh(inp.state_time, t, prm.state_timeout)
        touching = [d for d, f in inp.digit_force.items() if f > self.params.contact_force]
        self._confirm_resumed(t, touching)
        if not self.timed_out:
            if inp.grasp and inp.grasp != self.sm.grasp and inp.grasp in self.grasps:
                self.sm.feed(Input.GRASP, t, inp.grasp)
                if self.sm.grasp == inp.grasp:      # selected: its preshape flexes
                    self.flexed_released = False
            self.hand_input = inp.hand if inp.hand is not None else 0.0
        changed = self._contact_events(inp, touching)
        if changed:
            self._entered(inp)
        # The user's signal (not while input is missing: no new motion then). A Hold the
        # contact has just begun was set up first, if the signal goes on into a Squeeze.
        if not self.timed_out and self.sm.feed(classify(inp.hand, self.params.threshold), t):
            self._entered(inp)
            changed = True
        if changed:
            if self._resumed_at is not None:        # the user left a resumed Hold
                self._resumed_at, self.resume_status = None, "released"
        self.torque = self._torques(inp, touching, dt)
        closing = list(self.grasp.closing) if self.grasp else []
        return Command(self.torque, self._preshape() + self._wrist(inp), self.sm.state,
                       changed, self.timed_out, sorted(set(touching) & set(closing)),
                       self.state_stale)

    def _contact_events(self, inp: Inputs, touching: list) -> bool:
        """Feed CONTACT (Closing) or LOST (Hold, Squeeze) when the closing digits say so;
        whether the state changed. Without the hand's state nothing is decided: stall and
        touch times start afresh, and the loss is timed from when the hand is heard; nor
        is a loss decided without input."""
        t, g = inp.t, self.grasp
        if self.state_stale:
            self._stalled_since, self._touch_since = {}, {}
            self._contact_seen = t
            return False
        if self.sm.state == State.CLOSING and g:
            return self._closing_made_contact(inp, touching) and self.sm.feed(Input.CONTACT, t)
        if self.sm.state in (State.HOLD, State.SQUEEZE):
            # Without input the grip is kept: a loss, which would start a Closing from no
            # torque, is timed afresh once input returns.
            if self.timed_out or any(d in touching for d in (g.closing if g else ())):
                self._contact_seen = t
            elif t - self._contact_seen > self.params.loss_time:
                return self.sm.feed(Input.LOST, t)
        return False

    def _closing_made_contact(self, inp: Inputs, touching: list) -> bool:
        """Whether Closing has made contact: a touching closing digit has stopped (or
        touched for ``contact_time``), every closing digit has started, and every one
        touches or has stopped, or one has touched for ``settle_time``."""
        prm, t, g = self.params, inp.t, self.grasp
        closing = list(g.closing)
        for d in closing:
            moving = abs(self.digit_speed(d, inp)) > prm.stall_speed
            self._stalled_since[d] = None if moving else (self._stalled_since.get(d) or t)
            if d in touching:
                self._touch_since.setdefault(d, t)
            else:
                self._touch_since.pop(d, None)
        in_c = [d for d in closing if d in touching]
        started = [d for d in closing if t - self.sm.entered_at >= g.closing[d]]
        stalled = [d for d in closing if self._stalled_since.get(d) is not None
                   and t - self._stalled_since[d] >= prm.stall_time]
        # Contact is a touch the closing has made firm: the object stops the digit. A digit
        # that already rested against the object (the thumb's metacarpal on the box before
        # the lateral grasp closes) does not end Closing by that touch.
        counted = [d for d in in_c if d in stalled or t - self._touch_since[d] >= prm.contact_time]
        settled = any(t - self._touch_since[d] >= prm.settle_time for d in counted)
        return bool(counted) and len(started) == len(closing) and (
            all(d in in_c or d in stalled for d in closing) or settled)

    def _entered(self, inp: Inputs) -> None:
        """What entering the new state resets: a Closing starts its digits from 0 and
        flexes the flexed ones, an Opening releases them; a Hold reached from Closing fixes
        each closing digit's hold torque and spring share."""
        g, state = self.grasp, self.sm.state
        if state in (State.CLOSING, State.OPENING):
            self.flexed_released = state == State.OPENING
        if state == State.CLOSING:
            self._stalled_since, self._touch_since = {}, {}
            for d in (g.closing if g else ()):
                self.torque[d] = self.spring[d] = self.integral[d] = 0.0
        if state == State.HOLD and self.sm.previous == State.CLOSING:
            self._contact_seen = inp.t
            for d in g.closing:
                self.hold[d] = g.hold_torque
                # The springs' share at the posture where the digit first touched the object
                # (its torque since, in equilibrium with the object), or, for a digit that
                # touches nothing, where it stopped. Fixed for the Hold and after a Squeeze:
                # recomputed as the digit flexes further, it would feed back on itself, and
                # the digit would wrap on and push the object away.
                if self.spring[d] == 0.0:
                    self.spring[d] = self.spring_torque(d, inp)

    def _torques(self, inp: Inputs, touching: list, dt: float) -> dict:
        """Every actuator's torque [N m] in the current state, within [0, max_torque]."""
        g, state, prm = self.grasp, self.sm.state, self.params
        tq = dict(self.torque)
        self.flexing = self._flexing_torque(dt)
        for d in DIGITS:
            if g is not None and d in g.flexed:
                tq[d] = self.flexing
                continue
            if not g or d not in g.closing:
                tq[d] = 0.0
                continue
            if state == State.CLOSING:
                tq[d] = self._closing_torque(d, inp, touching, dt, tq[d])
            elif state == State.HOLD:
                tq[d] = self._hold_torque(d, inp, dt, tq[d])
            elif state == State.SQUEEZE:
                if not self.timed_out:
                    base = min(self.spring[d] + max(self.hold[d], g.hold_torque), prm.max_torque)
                    tq[d] = base + abs(self.hand_input) * (prm.max_torque - base)
            else:
                tq[d] = 0.0
            tq[d] = float(np.clip(tq[d], 0.0, prm.max_torque))
            self.hold[d] = min(self.hold[d], prm.max_torque)
        return tq

    def _flexing_torque(self, dt: float) -> float:
        """The flexed digits' torque [N m]: 0 in Extend and while released, else rising at
        ``flexing_rate`` to ``flexed_torque`` (at most ``max_torque``), so that the digits
        flex onto what lies in the hand rather than strike it; held where it is without
        input or the hand's state."""
        prm = self.params
        if self.sm.state == State.EXTEND or self.flexed_released:
            return 0.0
        if self.timed_out or self.state_stale:
            return self.flexing
        return min(self.flexing + prm.flexing_rate * dt, prm.flexed_torque, prm.max_torque)

    def _closing_torque(self, d: str, inp: Inputs, touching: list, dt: float,
                        current: float) -> float:
        """A closing digit's torque: 0 before its delay; Hold's torque once it touches; else
        the springs' pull at its posture fed forward plus the speed loop's integral (which
        supplies the rest: friction at speed, weight), within [0, max_torque]. Held where
        it is without input or the hand's state."""
        prm, t, g = self.params, inp.t, self.grasp
        if self.timed_out or self.state_stale:
            return current
        if t - self.sm.entered_at < g.closing[d]:
            return 0.0
        if d in touching:
            if self._touch_since.get(d) == t or self.spring[d] == 0.0:
                self.spring[d] = self.spring_torque(d, inp)    # at the first touch
            self.hold[d] = g.hold_torque
            return self.spring[d] + self.hold[d]
        ff = self.spring_torque(d, inp)
        err = prm.closing_speed - self.digit_speed(d, inp)
        self.integral[d] = float(np.clip(self.integral[d] + prm.closing_gain * err * dt,
                                         -ff, prm.max_torque - ff))
        return ff + self.integral[d]

    def _hold_torque(self, d: str, inp: Inputs, dt: float, current: float) -> float:
        """A holding digit's torque: its springs' share plus the grip, raised while the
        object slips (not without input or the hand's state); kept without input."""
        prm = self.params
        if self.hold[d] <= 0:
            self.hold[d] = self.grasp.hold_torque
        slipping = inp.object_speed is not None and inp.object_speed > prm.slip_speed
        if slipping and not self.timed_out and not self.state_stale:
            self.hold[d] += prm.slip_gain * dt
        return current if self.timed_out else self.spring[d] + self.hold[d]

    def _preshape(self) -> list:
        """The grasp's preshape joints' position commands; Extend opens wider (thumb fully
        abducted, fingers spread twice as far)."""
        joints = []
        for j, q in (self.grasp.preshape.items() if self.grasp else ()):
            if self.sm.state == State.EXTEND:
                jt = self.hand.joint(j)
                if j == "thumb_cmc_abd":
                    q = jt.upper
                elif j.endswith("_mcp_abd") and not j.startswith("thumb"):
                    q = float(np.clip(2.0 * q, jt.lower, jt.upper))
            joints.append((j, "position", q, self.params.preshape_speed))
        return joints

    def _wrist(self, inp: Inputs) -> list:
        """The wrist joints' velocity commands: the signal x ``max_wrist_speed``, 0 without
        input or the hand's state, and 0 at a joint limit in the direction of motion."""
        joints = []
        for j, value in (("wrist_rotation", inp.wrist_rotation),
                         ("wrist_flexion", inp.wrist_flexion)):
            w = 0.0 if self.timed_out or self.state_stale or not math.isfinite(value) \
                else value * self.params.max_wrist_speed
            jt = self.hand.joint(j)
            q = inp.joint_position.get(j, 0.0)
            if (q >= jt.upper and w > 0) or (q <= jt.lower and w < 0):
                w = 0.0
            joints.append((j, "velocity", 0.0, w))
        return joints


def _fresh(received: float | None, t: float, timeout: float) -> bool:
    """Whether something received at ``received`` [s] is fresh at ``t``: at most
    ``timeout`` old, and not from the future (a clock that went back)."""
    return received is not None and 0.0 <= t - received <= timeout
