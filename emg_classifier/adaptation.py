"""Session re-calibration: a model adapted to a new session from a short recording (pure
Python: numpy).

Two steps, as the field does it:

* the ring's rotation (:mod:`emg_classifier.ring`), from the recording's gestures; with a
  single gesture (the Myo armband's synchronisation gesture) this is all it does;
* an adaptive LDA: the class statistics the model keeps (means, the windows they stand
  for, the within-class covariance) updated from the recording's windows, mapped back to
  the training ring, the stored statistics acting as the prior. A class's mean becomes
  ``(1 - w) mu + w m`` with ``w = n / (n + prior_windows)`` (``m`` the mean of its ``n``
  new windows); the covariance becomes ``(1 - w) W + w S`` with
  ``w = N / (N + prior_windows_covariance)`` (``S`` the new windows' within-class
  covariance about their class means, over all ``N`` of them). Classes the recording
  does not hold keep their statistics. A class's contraction-level reference is weighted
  as its mean is.

No copy of the training data is needed: the model file holds the statistics.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from emg_classifier.lda import LDA
from emg_classifier.model import LOG_FEATURES, LOG_FLOOR, ClassifierModel
from emg_classifier.ring import estimate_rotation
from emg_classifier.training import REST, LabelledWindows, level_reference


@dataclass(frozen=True)
class AdaptationConfig:
    """How much the stored statistics weigh against the new windows (the calibration
    file's ``adaptation``, config/calibration.yaml)."""

    prior_windows: float                # [windows] a stored class mean counts as
    prior_windows_covariance: float     # [windows] the stored covariance counts as

    def __post_init__(self):
        for name in ("prior_windows", "prior_windows_covariance"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"adaptation setting '{name}' = {v!r}: a number >= 0")

    @classmethod
    def from_config(cls, cfg: dict, **overrides) -> "AdaptationConfig":
        """The weights of a calibration file's ``adaptation`` section, some overridden
        (``None`` overrides nothing)."""
        ad = cfg.get("adaptation", {})
        names = ("prior_windows", "prior_windows_covariance")
        missing = [n for n in names if n not in ad and overrides.get(n) is None]
        if missing:
            raise ValueError(f"the calibration file's 'adaptation' lacks {missing}")
        return cls(**{n: ad[n] if overrides.get(n) is None else overrides[n] for n in names})


@dataclass
class Adaptation:
    """What an adaptation found and did."""

    rotation: float                 # [electrode spacings] the ring's, in [0, C)
    channels: int
    gestures: list                  # the classes the rotation was estimated from
    updated: dict                   # class -> (new windows, weight of the new mean)
    covariance_weight: float        # weight of the new within-class covariance
    note: str = ""                  # why the rotation is not the estimate, if it is not

    @property
    def rotation_deg(self) -> float:
        """[deg] the rotation as an angle around the ring."""
        return 360.0 * self.rotation / self.channels

    def summary(self) -> str:
        """Lines for the terminal."""
        lines = [f"ring rotation {self.rotation:.2f} electrode spacings "
                 f"({self.rotation_deg:.1f} deg), "
                 + (self.note or f"from {', '.join(self.gestures)}")]
        if not self.updated:
            lines.append("one gesture: the rotation only, the class statistics unchanged")
        for cls, (n, w) in self.updated.items():
            lines.append(f"  {cls:<18} {n:4d} new windows, weight of the new mean {w:.2f}")
        if self.updated:
            lines.append("within-class covariance: weight of the new "
                         f"{self.covariance_weight:.2f}")
        return "\n".join(lines)


def class_means(model: ClassifierModel, data: LabelledWindows, rotation: float) -> dict:
    """The recording's windows of each class the model knows, as the model's LDA inputs
    mapped back by ``rotation``: {class: (n, F*C)}."""
    x = model.transform(data.values, rotation).reshape(len(data.labels), -1)
    return {c: x[data.labels == c] for c in model.classes if np.any(data.labels == c)}


def gestures_of(model: ClassifierModel, data: LabelledWindows) -> list:
    """The recording's gestures: its classes but rest that the model knows (at least one)."""
    gestures = [c for c in model.classes if c != REST and np.any(data.labels == c)]
    if not gestures:
        raise ValueError("the recording holds no gesture the model knows besides rest; "
                         f"the model's classes: {model.classes}")
    return gestures


def session_rotation(model: ClassifierModel, data: LabelledWindows) -> tuple[float, list]:
    """The ring's rotation from the recording's gestures, and those gestures. The
    patterns compared are those of the amplitude features (MAV, RMS, WL: the volume
    conduction's; the counts ZC and SSC follow it less closely), as logarithms, or of
    every feature if the model has none of them."""
    gestures = gestures_of(model, data)
    shape = (len(model.feature_names), len(model.channel_names))
    x = model.transform(data.values, 0.0)
    new = np.stack([x[data.labels == c].mean(axis=0) for c in gestures])
    old = np.stack([model.lda.means_[model.classes.index(c)].reshape(shape) for c in gestures])
    rows = [i for i, f in enumerate(model.feature_names) if f in LOG_FEATURES]
    if not rows:
        return estimate_rotation(new, old), gestures
    new, old = new[:, rows], old[:, rows]
    if model.feature_transform != "log":
        new, old = np.log(np.maximum(new, LOG_FLOOR)), np.log(np.maximum(old, LOG_FLOOR))
    return estimate_rotation(new, old), gestures


def decided_correctly(model: ClassifierModel, data: LabelledWindows, rotation: float) -> float:
    """The fraction of the recording's windows of the model's classes that the model,
    with the ring's rotation ``rotation``, decides as their class."""
    known = np.isin(data.labels, model.classes)
    x = model.transform(data.values[known], rotation).reshape(int(known.sum()), -1)
    return float(np.mean(model.lda.predict(x) == data.labels[known]))


def chosen_rotation(model: ClassifierModel, data: LabelledWindows, ring: bool) -> tuple:
    """The rotation to adopt, the gestures, and why it is not the estimate (or ""): the
    model's own without a ring (``ring`` false), or when the estimate decides the
    recording worse than it (electrodes that are no ring, a gesture unlike its training)."""
    if not ring:
        return model.rotation, gestures_of(model, data), "kept: the electrodes are no ring"
    estimate, gestures = session_rotation(model, data)
    with_estimate = decided_correctly(model, data, estimate)
    kept = decided_correctly(model, data, model.rotation)
    if with_estimate < kept:
        return model.rotation, gestures, (
            f"kept: the estimate {estimate:.2f} decides the recording worse "
            f"({with_estimate * 100:.1f} % against {kept * 100:.1f} %)")
    return estimate, gestures, ""


def adapt(model: ClassifierModel, data: LabelledWindows, cfg: AdaptationConfig,
          ring: bool = True) -> tuple[ClassifierModel, Adaptation]:
    """The model adapted to the session of ``data`` (labelled windows through the model's
    pipeline), and what was done; ``ring`` false for electrodes that are not a ring (the
    rotation stays the model's)."""
    if list(data.channel_names) != list(model.channel_names):
        raise ValueError(f"the recording has the channels {list(data.channel_names)}, the "
                         f"model {list(model.channel_names)}")
    rotation, gestures, note = chosen_rotation(model, data, ring)
    report = Adaptation(rotation, len(model.channel_names), gestures, {}, 0.0, note)
    adapted = replace(model, rotation=rotation, level_calibration=dict(model.level_calibration),
                      evaluation={})
    if len(gestures) > 1:
        _update_statistics(adapted, data, class_means(model, data, rotation), cfg, report)
    adapted.description = f"{model.description}; adapted: {report.summary().splitlines()[0]}"
    return adapted, report


def _update_statistics(model: ClassifierModel, data: LabelledWindows, windows: dict,
                       cfg: AdaptationConfig, report: Adaptation) -> None:
    """Weigh the new windows against the stored statistics (in place) and refit."""
    lda = model.lda
    means, counts = lda.means_.copy(), lda.counts_.copy()
    scatter = np.zeros_like(lda.covariance_)
    amp = model.amplitude(data.values)
    if REST in windows:
        w = len(windows[REST]) / (len(windows[REST]) + cfg.prior_windows)
        model.rest_amplitude = ((1.0 - w) * model.rest_amplitude
                                + w * float(np.median(amp[data.labels == REST])))
    for cls, x in windows.items():
        k = model.classes.index(cls)
        n, mean = len(x), x.mean(axis=0)
        w = n / (n + cfg.prior_windows)
        means[k] = (1.0 - w) * means[k] + w * mean
        counts[k] += n
        scatter += (x - mean).T @ (x - mean)
        report.updated[cls] = (n, w)
        if cls != REST:
            sel = data.labels == cls
            ref = level_reference(amp[sel], data.levels[sel], model.rest_amplitude)
            model.level_calibration[cls] = (1.0 - w) * model.level_calibration[cls] + w * ref
    total = sum(len(x) for x in windows.values())
    wc = total / (total + cfg.prior_windows_covariance)
    covariance = (1.0 - wc) * lda.covariance_ + wc * scatter / total
    report.covariance_weight = wc
    model.lda = LDA(shrinkage=lda.shrinkage).set_statistics(lda.classes_, means, covariance,
                                                            lda.priors_, counts)
