"""Offline evaluation of a classifier's decisions (pure Python).

* accuracy: fraction of windows classified as their true class;
* per-class recall: that fraction for each true class;
* confusion matrix: ``confusion[i][j]`` windows of true class ``i`` decided as ``j``;
* active error rate: the error rate over windows whose true class is not ``rest`` (errors
  during intended motion, the ones a user feels most);
* instability: the fraction of consecutive window pairs of one hold (same ``group``) whose
  decisions differ — how often the decision flickers while the intent does not change.

:func:`quality_fault` says why a calibration is not good enough to drive a hand: a
held-out accuracy below the calibration file's ``acceptance.min_accuracy``, with the
classes it confuses most.
"""
from __future__ import annotations

import numpy as np


def evaluate(true, pred, classes=None, groups=None, rest: str = "rest") -> dict:
    true = np.asarray(true).astype(str)
    pred = np.asarray(pred).astype(str)
    classes = [str(c) for c in (classes if classes is not None else np.unique(true))]
    index = {c: i for i, c in enumerate(classes)}
    conf = np.zeros((len(classes), len(classes)), dtype=int)
    for t, p in zip(true, pred):
        if t in index and p in index:
            conf[index[t], index[p]] += 1
    correct = true == pred
    active = true != rest
    recall = {c: (float(correct[true == c].mean()) if np.any(true == c) else float("nan"))
              for c in classes}
    if groups is None:
        groups = np.zeros(len(true), dtype=int)
    groups = np.asarray(groups)
    same = groups[1:] == groups[:-1]
    changes = (pred[1:] != pred[:-1]) & same
    return {
        "windows": int(len(true)),
        "accuracy": float(correct.mean()) if len(true) else float("nan"),
        "active_error_rate": float(1 - correct[active].mean()) if active.any() else float("nan"),
        "instability": float(changes.sum() / max(1, same.sum())),
        "recall": recall,
        "classes": classes,
        "confusion": conf.tolist(),
    }


def format_report(ev: dict) -> str:
    lines = [f"windows {ev['windows']}, accuracy {ev['accuracy'] * 100:.2f} %, active error rate "
             f"{ev['active_error_rate'] * 100:.2f} %, instability {ev['instability'] * 100:.2f} %",
             "per-class recall:"]
    for c in ev["classes"]:
        lines.append(f"  {c:<18} {ev['recall'][c] * 100:6.2f} %")
    w = max(len(c) for c in ev["classes"])
    lines.append("confusion matrix (rows: true, columns: decided):")
    short = [c.replace("select_", "s_").replace("wrist_", "w_")[:7] for c in ev["classes"]]
    lines.append(" " * (w + 2) + " ".join(f"{s:>7}" for s in short))
    for c, row in zip(ev["classes"], ev["confusion"]):
        lines.append(f"  {c:<{w}} " + " ".join(f"{v:7d}" for v in row))
    return "\n".join(lines)


#: How many of the most confused pairs a refused calibration names.
CONFUSED_SHOWN = 3


def most_confused(ev: dict, n: int = CONFUSED_SHOWN) -> list[tuple[str, str, float]]:
    """The ``n`` largest confusions of an evaluation: (true class, class decided, share
    of the true class's windows), largest first."""
    conf = np.asarray(ev["confusion"], dtype=float)
    totals = conf.sum(axis=1, keepdims=True)
    share = np.divide(conf, totals, out=np.zeros_like(conf), where=totals > 0)
    np.fill_diagonal(share, 0.0)
    order = np.argsort(share, axis=None)[::-1][:n]
    classes = ev["classes"]
    return [(classes[i], classes[j], float(share[i, j]))
            for i, j in zip(*np.unravel_index(order, share.shape)) if share[i, j] > 0]


def quality_fault(ev: dict, min_accuracy: float) -> str | None:
    """Why a calibration whose held-out evaluation is ``ev`` is not good enough to drive
    a hand (None: it is): its accuracy below ``min_accuracy``, with chance level and the
    classes it confuses most."""
    accuracy = ev["accuracy"]
    if accuracy >= min_accuracy:
        return None
    pairs = ", ".join(f"{t} decided as {d} in {s * 100:.0f} %" for t, d, s in most_confused(ev))
    return (f"held-out accuracy {accuracy * 100:.2f} % is below min_accuracy "
            f"{min_accuracy * 100:g} % (chance: {100 / len(ev['classes']):.1f} % for "
            f"{len(ev['classes'])} classes); most confused: {pairs or 'none'}")
