"""Scripted user intent: a timed sequence of intents and contraction levels (pure Python).

A scenario file (YAML, in ``config/``) looks like::

    name: lateral_then_tripod
    loop: false            # start again from the first step after the last one
    steps:
      - {intent: rest, level: 0.0, duration: 1.0}     # duration in seconds
      - {intent: select_lateral, level: 0.6, duration: 0.6}
      - {intent: hand_close, level: 0.5, duration: 0.8}

Each step holds from its start for ``duration`` seconds. After the last step the
scenario stays at rest (or loops).
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from pathlib import Path

from emg_hand_sim.common.files import FileFault, load_yaml


@dataclass(frozen=True)
class Step:
    intent: str
    level: float
    duration: float


class ScenarioError(ValueError):
    pass


class Scenario:
    def __init__(self, steps: list[Step], name: str = "", loop: bool = False):
        if not steps:
            raise ScenarioError("a scenario needs at least one step")
        self.steps = list(steps)
        self.name = name
        self.loop = loop
        self.starts = []
        t = 0.0
        for s in self.steps:
            self.starts.append(t)
            t += s.duration
        self.duration = t

    @classmethod
    def from_dict(cls, data: dict, known_intents=None, where: str = "scenario") -> "Scenario":
        if not isinstance(data, dict) or "steps" not in data:
            raise ScenarioError(f"{where}: expected a mapping with 'steps'")
        steps = []
        for i, raw in enumerate(data["steps"] or []):
            if not isinstance(raw, dict):
                raise ScenarioError(f"{where}: step {i} is not a mapping")
            extra = set(raw) - {"intent", "level", "duration"}
            if extra:
                raise ScenarioError(f"{where}: step {i} has unknown key(s) {sorted(extra)}")
            intent = raw.get("intent")
            level = raw.get("level", 0.0)
            duration = raw.get("duration")
            if not isinstance(intent, str) or (known_intents is not None
                                               and intent not in known_intents):
                raise ScenarioError(f"{where}: step {i}: unknown intent {intent!r}; known: "
                                    f"{', '.join(known_intents or [])}")
            if not isinstance(level, (int, float)) or not (0.0 <= level <= 1.0) or \
                    not math.isfinite(level):
                raise ScenarioError(f"{where}: step {i}: level {level!r} outside [0, 1]")
            if not isinstance(duration, (int, float)) or not (0.0 < duration < 1e6):
                raise ScenarioError(f"{where}: step {i}: duration {duration!r} s must be > 0")
            steps.append(Step(intent, float(level), float(duration)))
        return cls(steps, name=str(data.get("name", "")), loop=bool(data.get("loop", False)))

    @classmethod
    def load(cls, path, known_intents=None) -> "Scenario":
        path = Path(path)
        try:
            data = load_yaml(path, "scenario")
        except FileFault as exc:
            raise ScenarioError(str(exc)) from None
        return cls.from_dict(data, known_intents, where=str(path))

    def intent_at(self, t: float) -> tuple[str, float]:
        """The intent (class, level) that holds at time ``t`` s after the start."""
        if t < 0:
            return ("rest", 0.0)
        if t >= self.duration:
            if not self.loop:
                return ("rest", 0.0)
            t = math.fmod(t, self.duration)
        i = bisect.bisect_right(self.starts, t) - 1
        s = self.steps[i]
        return (s.intent, s.level)

    def finished(self, t: float) -> bool:
        return not self.loop and t >= self.duration
