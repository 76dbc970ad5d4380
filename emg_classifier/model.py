"""Classifier model files: the LDA plus everything needed to use it on live features.

A model file (JSON) records the feature names, channel order, sample rate, window and
increment, the filter and feature settings it was trained with, the class names, the
feature transform, the ring's rotation since the training (:mod:`emg_classifier.ring`),
the contraction-level calibration, the LDA's sufficient statistics (class means, counts,
within-class covariance: what an adaptation needs) and the training evaluation, with a
SHA-256 of its content. Loading checks the format and the checksum, so that a corrupt or
truncated file is a clear :class:`ModelFileError`, and :meth:`ClassifierModel.check_stream`
says exactly what differs when live features do not match the model.
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from emg_classifier.lda import LDA
from emg_classifier.ring import rotate
from emg_hand_sim.common.files import FileFault, read_text

FORMAT = "myo_hand-lda-model"
VERSION = 2

#: Features whose logarithm is taken with ``feature_transform: log`` (amplitudes).
LOG_FEATURES = ("MAV", "RMS", "WL")
LOG_FLOOR = 1e-9   # [V] floor before the logarithm


class ModelFileError(ValueError):
    pass


class ModelMismatch(ValueError):
    pass


@dataclass
class ClassifierModel:
    lda: LDA
    feature_names: list[str]
    channel_names: list[str]
    sample_rate: float
    window_length: float
    window_increment: float
    pipeline: dict                      # PipelineConfig fields the features were made with
    feature_transform: str = "log"      # "log" or "none"
    level_calibration: dict = field(default_factory=dict)   # class -> amplitude at level 1
    rest_amplitude: float = 0.0         # [V] mean amplitude at rest
    amplitude_feature: str = "MAV"
    rotation: float = 0.0               # [electrode spacings] of the ring since the training
    evaluation: dict = field(default_factory=dict)
    description: str = ""

    @property
    def classes(self) -> list[str]:
        return [str(c) for c in self.lda.classes_]

    # ---------------------------------------------------------------- features
    def vectorize(self, values: np.ndarray) -> np.ndarray:
        """(windows, F, C) or (F, C) feature values in message layout -> LDA inputs: the
        transform, then each feature's pattern mapped back to the training ring."""
        return self.transform(values, self.rotation).reshape(np.shape(values)[:-2] + (-1,))

    def transform(self, values: np.ndarray, rotation: float = 0.0) -> np.ndarray:
        """(..., F, C) feature values transformed (the log of the amplitudes) and rotated
        by ``rotation`` electrode spacings, in message layout."""
        v = np.array(values, dtype=float)
        if self.feature_transform == "log":
            idx = [i for i, n in enumerate(self.feature_names) if n in LOG_FEATURES]
            v[..., idx, :] = np.log(np.maximum(v[..., idx, :], LOG_FLOOR))
        return rotate(v, rotation)

    def amplitude(self, values: np.ndarray) -> np.ndarray:
        """Mean over channels of the amplitude feature [V], per window."""
        i = self.feature_names.index(self.amplitude_feature)
        return np.asarray(values, dtype=float)[..., i, :].mean(axis=-1)

    def level(self, cls: str, amplitude: float) -> float:
        """Contraction level in [0, 1] of class ``cls`` from the window's amplitude."""
        ref = self.level_calibration.get(cls)
        if not ref or ref <= self.rest_amplitude:
            return 1.0
        return float(min(1.0, max(0.0, (amplitude - self.rest_amplitude) /
                                  (ref - self.rest_amplitude))))

    def check_stream(self, feature_names, channel_names, window_length=None,
                     window_increment=None, sample_rate=None) -> None:
        """Raise :class:`ModelMismatch` saying what differs from the training stream."""
        problems = []
        if list(feature_names) != self.feature_names:
            problems.append(f"feature names {list(feature_names)} != model's {self.feature_names}")
        if list(channel_names) != self.channel_names:
            problems.append(f"channels {list(channel_names)} != model's {self.channel_names}")
        for what, got, want in (("window length", window_length, self.window_length),
                                ("window increment", window_increment, self.window_increment),
                                ("sample rate", sample_rate, self.sample_rate)):
            if got is not None and not math.isclose(got, want, rel_tol=1e-6):
                problems.append(f"{what} {got:g} != model's {want:g}")
        if problems:
            raise ModelMismatch("features do not match the model: " + "; ".join(problems))

    # ---------------------------------------------------------------- files
    def to_dict(self) -> dict:
        return {"format": FORMAT, "version": VERSION, "description": self.description,
                "feature_names": self.feature_names, "channel_names": self.channel_names,
                "sample_rate": self.sample_rate, "window_length": self.window_length,
                "window_increment": self.window_increment, "pipeline": self.pipeline,
                "feature_transform": self.feature_transform,
                "amplitude_feature": self.amplitude_feature,
                "level_calibration": self.level_calibration,
                "rest_amplitude": self.rest_amplitude, "rotation": self.rotation,
                "lda": self.lda.to_dict(),
                "evaluation": self.evaluation}

    def save(self, path) -> None:
        body = self.to_dict()
        text = json.dumps(body, sort_keys=True)
        body["sha256"] = hashlib.sha256(text.encode()).hexdigest()
        Path(path).write_text(json.dumps(body, sort_keys=True, indent=1) + "\n")

    @classmethod
    def load(cls, path) -> "ClassifierModel":
        path = Path(path)
        try:
            text = read_text(path, "model file")
        except FileFault as exc:
            raise ModelFileError(str(exc)) from None
        try:
            body = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ModelFileError(f"model file {path} is corrupt or truncated (not valid JSON at "
                                 f"line {exc.lineno})") from exc
        if not isinstance(body, dict) or body.get("format") != FORMAT:
            raise ModelFileError(f"{path} is not a {FORMAT} file")
        if body.get("version") != VERSION:
            raise ModelFileError(f"{path}: model format version {body.get('version')} "
                                 f"(this software reads {VERSION}: retrain it with emg-train)")
        digest = body.pop("sha256", None)
        if digest != hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest():
            raise ModelFileError(f"model file {path} is corrupt: its checksum does not match")
        try:
            lda = LDA.from_dict(body["lda"])
            m = cls(lda=lda, feature_names=list(body["feature_names"]),
                    channel_names=list(body["channel_names"]),
                    sample_rate=float(body["sample_rate"]),
                    window_length=float(body["window_length"]),
                    window_increment=float(body["window_increment"]),
                    pipeline=dict(body["pipeline"]),
                    feature_transform=body["feature_transform"],
                    level_calibration={k: float(v) for k, v in body["level_calibration"].items()},
                    rest_amplitude=float(body["rest_amplitude"]),
                    amplitude_feature=body["amplitude_feature"],
                    rotation=float(body["rotation"]),
                    evaluation=body.get("evaluation", {}),
                    description=body.get("description", ""))
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"model file {path} is incomplete: {exc}") from exc
        n_in = len(m.feature_names) * len(m.channel_names)
        if m.lda.coef_.shape[1] != n_in:
            raise ModelFileError(f"model file {path}: LDA has {m.lda.coef_.shape[1]} inputs for "
                                 f"{len(m.feature_names)} features x "
                                 f"{len(m.channel_names)} channels")
        if not (math.isfinite(m.rotation) and 0.0 <= m.rotation < len(m.channel_names)):
            raise ModelFileError(f"model file {path}: ring rotation {m.rotation!r} outside "
                                 f"[0, {len(m.channel_names)}) electrode spacings")
        return m
