"""Offline evaluation of a classifier's decisions (pure Python).

* accuracy: fraction of windows classified as their true class;
* per-class recall: that fraction for each true class;
* confusion matrix: ``confusion[i][j]`` windows of true class ``i`` decided as ``j``;
* active error rate: the error rate over windows whose true class is not ``rest`` (errors
  during intended motion, the ones a user feels most);
* instability: the fraction of consecutive window pairs of one hold (same ``group``) whose
  decisions differ — how often the decision flickers while the intent does not change.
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
