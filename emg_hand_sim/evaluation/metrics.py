"""A trial's metrics from its record (pure Python); each is defined in
``docs/evaluation.md``."""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from emg_hand_sim.evaluation.trial import TrialRecord, node_parameters
from emg_hand_sim.hand.model import HandModel
from emg_hand_sim.system.grip import OBJECT, digits_force, grip_force_needed, gripping

#: [s] the end of the settle phase over which the grip is judged
JUDGED_OVER = 0.2
#: [s] after its cue's phase a Closing or Opening still counts as the cue's
CUE_GRACE = 0.5
HOLDING = ("HOLD", "SQUEEZE", "EXTEND")


@dataclass
class TrialMetrics:
    """One trial's outcome."""

    success: bool                   # the object gripped at the end of the settle phase
    time_to_hold: float             # [s] close cue to the first Hold (nan: none)
    hold_force: float               # [N] the digits' mean normal force on it in the hold phase
    peak_force: float               # [N] largest normal force on the object before opening
    slip: float                     # [m] the object's largest travel in the palm's frame
    unintended_transitions: int     # state changes no cue asked for
    wrong_selections: int           # grasps selected other than the trial's
    accuracy: float                 # [1] classified windows that match the user's intent
    actuator_work: float            # [J]
    wrist_turn: float               # [rad] the wrist's rotation in the disturbance

    def as_dict(self) -> dict:
        """The metrics by name."""
        return asdict(self)

    @classmethod
    def of_a_trial_that_raised(cls) -> "TrialMetrics":
        """The metrics of a trial that stopped with an error: failed, nothing measured."""
        nan = float("nan")
        return cls(False, nan, nan, nan, nan, 0, 0, nan, nan, nan)


def _phase_times(rec: TrialRecord) -> dict:
    """Each phase's (start, end) [s]."""
    starts = [(t, name) for t, name, _ in rec.cues] + [(rec.t[-1] + 1e-9, "")]
    return {name: (t, starts[i + 1][0]) for i, (t, name) in enumerate(starts[:-1])}


def object_force(contacts) -> float:
    """The normal force [N] on the object of one sample's contact triples."""
    return sum(f for _, b, f in contacts if b == OBJECT)


def trial_metrics(rec: TrialRecord, model: HandModel | None = None) -> TrialMetrics:
    """The metrics of one trial's record."""
    model = model or HandModel(rec.spec.sim.hand_length, rec.spec.sim.hand_breadth)
    phase = _phase_times(rec)
    t = np.asarray(rec.t)
    force = np.array([object_force(c) for c in rec.contacts])
    grip = np.array([digits_force(c, model) for c in rec.contacts])
    obj = rec.spec.obj
    needed = grip_force_needed(obj.mass, rec.spec.sim.contact.friction) if obj else 0.0
    s0, s1 = phase["settle"]
    judged = [c for tt, c in zip(t, rec.contacts) if s1 - JUDGED_OVER <= tt < s1]
    success = bool(obj) and bool(judged) and all(gripping(c, model, needed) for c in judged)
    close = phase["close"][0]
    held = [tt for tt, s in zip(t, rec.state) if tt >= close and s == "HOLD"]
    h0, h1 = phase["hold"]
    in_hold = (t >= h0) & (t < h1)
    d0, d1 = phase["disturbance"]
    turned = np.asarray(rec.wrist)[(t >= d0) & (t < d1)]
    return TrialMetrics(
        success=success, time_to_hold=float(held[0] - close) if held else float("nan"),
        hold_force=float(grip[in_hold].mean()) if in_hold.any() else 0.0,
        peak_force=float(force[t < phase["open"][0]].max(initial=0.0)),
        slip=_slip(rec, t, close, s1), unintended_transitions=_unintended(rec, phase),
        wrong_selections=_wrong_selections(rec), accuracy=decision_accuracy(rec),
        actuator_work=rec.actuator_work,
        wrist_turn=float(np.ptp(turned)) if turned.size else 0.0)


def _slip(rec: TrialRecord, t, close: float, end: float) -> float:
    """The object's largest distance [m], in the palm's frame, from where it was when the
    hand first held it, until ``end``; nan if the hand first held it after ``end``."""
    start = next((k for k, (tt, s) in enumerate(zip(t, rec.state))
                  if tt >= close and s == "HOLD"), None)
    if start is None or t[start] > end or rec.object_in_palm[start] is None:
        return float("nan")
    p0 = rec.object_in_palm[start]
    return max(float(np.linalg.norm(p - p0))
               for tt, p in zip(t[start:], rec.object_in_palm[start:])
               if tt <= end and p is not None)


def _unintended(rec: TrialRecord, phase: dict) -> int:
    """State changes no cue asked for: into Closing outside the close phase (and its
    grace), into Opening outside the open phase, into Neutral from anything but Opening,
    and back to Closing from holding."""
    c0, c1 = phase["close"]
    o0, o1 = phase["open"]
    count = 0
    for k in range(1, len(rec.state)):
        prev, new, tt = rec.state[k - 1], rec.state[k], rec.t[k]
        if prev == new:
            continue
        if new == "CLOSING":
            count += not (c0 <= tt <= c1 + CUE_GRACE) or prev in HOLDING
        elif new == "OPENING":
            count += not (o0 <= tt <= o1 + CUE_GRACE)
        elif new == "NEUTRAL":
            count += prev != "OPENING"
    return count


def _wrong_selections(rec: TrialRecord) -> int:
    """How often the controller took a grasp other than the trial's."""
    return sum(1 for k, g in enumerate(rec.grasp)
               if g and g != rec.spec.grasp and (k == 0 or rec.grasp[k - 1] != g))


def decision_accuracy(rec: TrialRecord) -> float:
    """The share of decisions equal to the intent the user had at the window's end, over
    the windows that lie wholly within one cue (a window straddling a change of intent
    is left out)."""
    window = float(node_parameters("emg_features")["window_length"])
    changes = np.array([t for t, _, _ in rec.cues])
    scored = [decision == intent for end, decision, intent in rec.decisions
              if not np.any((changes > end - window) & (changes <= end))]
    return float(np.mean(scored)) if scored else float("nan")
