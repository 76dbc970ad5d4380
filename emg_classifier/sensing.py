"""From classified feature windows to the paper's sensing vector (pure Python).

Per window: the LDA's decision and posterior; a posterior below the rejection threshold
becomes ``rest`` (no motion); the published decision is the majority of the last
``vote_window`` decisions (ties go to the most recent of the tied classes); its
confidence is the current window's posterior of that class. The decision sets:

* a grasp selection ``select_<g>``: the intended grasp ``g`` once ``grasp_confirm``
  consecutive decisions agree on it (a dwell that keeps a passing misclassification, as
  between two motions, from changing the grasp); it persists until another is selected
  (the hand signals are 0 meanwhile);
* ``hand_close`` / ``hand_open``: H = +level / -level;
* ``wrist_pronation`` / ``wrist_supination``: wrist_rotation = +level / -level;
* ``wrist_flexion`` / ``wrist_extension``: wrist_flexion = +level / -level;
* ``rest``: every signal 0.

The level is the contraction level estimated from the window's amplitude, normalised by
the calibration (:meth:`ClassifierModel.level`).
"""
from __future__ import annotations

from collections import Counter, deque
from dataclasses import dataclass

import numpy as np

from emg_classifier.model import ClassifierModel

SIGNALS = {
    "hand_close": ("hand", 1.0), "hand_open": ("hand", -1.0),
    "wrist_pronation": ("wrist_rotation", 1.0), "wrist_supination": ("wrist_rotation", -1.0),
    "wrist_flexion": ("wrist_flexion", 1.0), "wrist_extension": ("wrist_flexion", -1.0),
}
SELECT = "select_"


@dataclass
class SensingVectorValues:
    """The values of one sensing vector (the message ``SensingVector`` carries them)."""

    grasp: str
    hand: float
    wrist_rotation: float
    wrist_flexion: float
    decision: str
    confidence: float
    rejected: bool


class SensingVectorBuilder:
    """Decisions, votes and grasp selection over successive feature windows."""

    def __init__(self, model: ClassifierModel, vote_window: int = 3,
                 rejection_threshold: float = 0.0, initial_grasp: str = "",
                 grasp_confirm: int = 1):
        if vote_window < 1 or grasp_confirm < 1:
            raise ValueError("vote_window and grasp_confirm must be >= 1")
        self.grasp_confirm = grasp_confirm
        self._select_run = ("", 0)
        self.model = model
        self.vote_window = vote_window
        self.rejection_threshold = rejection_threshold
        self.grasp = initial_grasp
        self._votes: deque[str] = deque(maxlen=vote_window)
        self._classes = model.classes

    def forget_votes(self) -> None:
        """Forget the decisions voted on and the run towards a grasp selection (after a
        stall: they are not the user's present ones); the grasp stays."""
        self._votes.clear()
        self._select_run = ("", 0)

    def update(self, values: np.ndarray) -> SensingVectorValues:
        """One features window (F, C) in message layout -> the sensing vector."""
        m = self.model
        x = m.vectorize(values)
        with np.errstate(over="ignore", invalid="ignore"):    # checked just below
            i, post = m.lda.predict_one(x)
            d = m.lda.decision_function(x)
        raw = self._classes[i]
        # A posterior below the threshold, or none at all (inputs beyond the model's
        # range make the decision function infinite): no motion.
        rejected = not (post >= self.rejection_threshold and np.all(np.isfinite(d)))
        self._votes.append("rest" if rejected else raw)
        counts = Counter(self._votes)
        best = max(counts.values())
        # Ties: the most recent of the tied classes.
        decision = next(c for c in reversed(self._votes) if counts[c] == best)
        confidence = _confidence(d, self._classes, decision)
        out = SensingVectorValues(self.grasp, 0.0, 0.0, 0.0, decision, confidence, rejected)
        if decision.startswith(SELECT):
            run = self._select_run
            self._select_run = (decision, run[1] + 1 if run[0] == decision else 1)
            if self._select_run[1] >= self.grasp_confirm:
                self.grasp = decision[len(SELECT):]
            out.grasp = self.grasp
            return out
        self._select_run = ("", 0)
        if decision in SIGNALS:
            field_, sign = SIGNALS[decision]
            level = m.level(decision, float(m.amplitude(values)))
            setattr(out, field_, sign * level)
        return out


def _confidence(d: np.ndarray, classes: list, decision: str) -> float:
    """The posterior of ``decision`` from the decision function ``d`` (for 'rest' without
    a rest class: 1 - the largest posterior); 0 where the posteriors are not finite."""
    if not np.all(np.isfinite(d)):
        return 0.0
    p = np.exp(d - d.max())
    p /= p.sum()
    return float(p[classes.index(decision)]) if decision in classes else float(1.0 - p.max())
