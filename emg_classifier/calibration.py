"""A guided calibration session's cues (pure Python, no rclpy): the protocol of a
calibration file (``classes`` and ``protocol``: repetitions, levels, hold and rest
times, as ``emg-train`` reads them) as the sequence of cues ``emg-calibrate`` shows and
publishes, as LibEMG's and BioPatRec's screens guide a user: every class held at every
level, a rest after each, the whole repeated; and a new day's short session (its
``adaptation``): the synchronisation gesture, or every class once.
"""
from __future__ import annotations

from dataclasses import dataclass

REST = "rest"


@dataclass(frozen=True)
class Cue:
    """One segment of the session: hold ``intent`` at ``level`` for ``duration`` [s]."""

    intent: str
    level: float
    duration: float

    def text(self) -> str:
        """What the user is told: 'hand close, medium force' or 'rest'."""
        if self.intent == REST:
            return "rest"
        name = self.intent.replace("select_", "select ").replace("_", " ")
        return f"{name}, {force_word(self.level)} force"


def force_word(level: float) -> str:
    """A contraction level as a word: light (< 0.4), medium (< 0.7) or strong."""
    return "light" if level < 0.4 else "medium" if level < 0.7 else "strong"


def cue_schedule(cfg: dict) -> list[Cue]:
    """The session's cues from a calibration file's ``classes`` and ``protocol``: for each
    repetition, each level and each class but rest, the class held then a rest."""
    proto = cfg.get("protocol", {})
    classes = [c for c in cfg.get("classes", []) if c != REST]
    if not classes:
        raise ValueError("the calibration file names no class to hold (besides rest)")
    reps = int(proto.get("repetitions", 3))
    levels = [float(x) for x in proto.get("levels", (0.3, 0.7))]
    hold, rest = float(proto.get("hold", 3.0)), float(proto.get("rest", 1.5))
    if reps < 1 or not levels or hold <= 0 or rest <= 0:
        raise ValueError("the protocol needs repetitions >= 1, levels, hold > 0 and rest > 0")
    cues = [Cue(REST, 0.0, rest)]
    for _ in range(reps):
        for level in levels:
            for cls in classes:
                cues += [Cue(cls, level, hold), Cue(REST, 0.0, rest)]
    return cues


def adaptation_schedule(cfg: dict, sync: bool) -> list[Cue]:
    """A new day's short session from a calibration file's ``adaptation``: the sync
    gesture alone (``sync``), or every class once, each held ``hold`` s at ``level``
    with a rest after it."""
    ad = cfg.get("adaptation", {})
    classes = [c for c in cfg.get("classes", []) if c != REST]
    gesture = ad.get("sync_gesture", "wrist_extension")
    if sync:
        classes = [gesture]
    if not classes or gesture not in cfg.get("classes", []):
        raise ValueError(f"the calibration file's classes {cfg.get('classes')} must include "
                         f"the sync gesture '{gesture}'")
    hold, rest = float(ad.get("hold", 2.0)), float(ad.get("rest", 1.0))
    level = float(ad.get("level", 0.5))
    if hold <= 0 or rest <= 0 or not 0 < level <= 1:
        raise ValueError("the adaptation needs hold > 0, rest > 0 and a level in (0, 1]")
    cues = [Cue(REST, 0.0, rest)]
    for cls in classes:
        cues += [Cue(cls, level, hold), Cue(REST, 0.0, rest)]
    return cues


def session_duration(cues: list[Cue]) -> float:
    """[s] the whole session."""
    return sum(c.duration for c in cues)
