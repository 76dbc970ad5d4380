"""Calibration: from a recorded or synthetic session to a trained, evaluated model.

Raw recordings go through the same :class:`~emg_classifier.pipeline.FeaturePipeline` as
the live ``emg_features`` node (same filters, windows and features, chunk by chunk), so a
model trained offline behaves the same online. Each window is labelled with the intent
cued at its last sample; windows that start less than ``transition_exclusion`` seconds
after a change of cue are left out (the user is still changing contraction then).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from emg_classifier.calibration import REST
from emg_classifier.evaluation import evaluate
from emg_classifier.lda import LDA
from emg_classifier.model import ClassifierModel
from emg_classifier.pipeline import FeaturePipeline, PipelineConfig, window_samples
from emg_hand_sim.forearm.recording import Recording, load_samples


@dataclass
class LabelledWindows:
    values: np.ndarray        # (n, F, C)
    labels: np.ndarray        # (n,) class names
    levels: np.ndarray        # (n,) cued contraction level (nan when unknown)
    times: np.ndarray         # (n,) [s] window end times
    groups: np.ndarray        # (n,) repetition / segment index, for hold-out splits
    feature_names: list
    channel_names: list
    sample_rate: float

    def subset(self, mask) -> "LabelledWindows":
        return LabelledWindows(self.values[mask], self.labels[mask], self.levels[mask],
                               self.times[mask], self.groups[mask], self.feature_names,
                               self.channel_names, self.sample_rate)

    @staticmethod
    def concat(parts: list["LabelledWindows"]) -> "LabelledWindows":
        p0 = parts[0]
        return LabelledWindows(np.concatenate([p.values for p in parts]),
                               np.concatenate([p.labels for p in parts]),
                               np.concatenate([p.levels for p in parts]),
                               np.concatenate([p.times for p in parts]),
                               np.concatenate([p.groups for p in parts]),
                               p0.feature_names, p0.channel_names, p0.sample_rate)


def shifted(rec: Recording, fraction: float) -> Recording:
    """The recording as a ring of electrodes rotated by ``fraction`` of the electrode
    spacing would have picked it up, by linear interpolation between neighbouring
    channels (electrode-shift augmentation; the channels must form a ring)."""
    if fraction == 0:
        return rec
    x = rec.samples
    nb = np.roll(x, -1 if fraction > 0 else 1, axis=1)
    a = abs(fraction)
    return Recording((1 - a) * x + a * nb, rec.sample_rate, rec.channel_names, rec.start_time,
                     rec.labels)


def augmented_windows(rec: Recording, pipeline: PipelineConfig, shifts=(0.0,),
                      transition_exclusion: float = 0.3) -> LabelledWindows:
    """:func:`windows_of` the recording and of its electrode-shifted versions."""
    return LabelledWindows.concat([windows_of(shifted(rec, f), pipeline, transition_exclusion)
                                   for f in shifts])


def windows_of(rec: Recording, pipeline: PipelineConfig, transition_exclusion: float = 0.3,
               chunk: float = 0.5) -> LabelledWindows:
    """Run a recording through the live pipeline, in chunks of ``chunk`` [s] (its windows
    are the stream's, however it is cut), and label its windows from the cues."""
    if not rec.labels:
        raise ValueError("the recording has no intent cues to label its windows with")
    p = FeaturePipeline(pipeline)
    n = max(1, int(round(chunk * rec.sample_rate)))
    out = []
    for k, i in enumerate(range(0, rec.samples.shape[0] - n + 1, n)):
        out += p.process(rec.sample_rate, rec.channel_names, n, rec.samples[i:i + n].ravel(),
                         rec.start_time + i / rec.sample_rate, k)
    cue_t = np.array([c[0] for c in rec.labels])
    starts = np.array([w.start_time for w in out])
    ends = np.array([w.end_time for w in out])
    idx = np.searchsorted(cue_t, ends, side="right") - 1
    keep = (idx >= 0) & (starts >= cue_t[np.maximum(idx, 0)] + transition_exclusion)
    labels = np.array([rec.labels[j][1] if j >= 0 else "" for j in idx])
    levels = np.array([rec.labels[j][2] if j >= 0 else np.nan for j in idx], dtype=float)
    values = np.stack([w.values for w in out]) if out else np.zeros((0, 0, 0))
    return LabelledWindows(values[keep], labels[keep], levels[keep], ends[keep],
                           np.maximum(idx, 0)[keep], p.feature_names, list(rec.channel_names),
                           rec.sample_rate)


# ---------------------------------------------------------------- sessions


def synthetic_session(forearm_cfg, classes, repetitions: int = 3, levels=(0.3, 0.7),
                      hold: float = 3.0, rest: float = 1.5, seed_order: int = 0) -> Recording:
    """A calibration session of the synthetic forearm: for every repetition and level, each
    class held for ``hold`` seconds, with ``rest`` seconds of rest between (the classic
    cue-and-hold protocol). The cues are the recording's labels."""
    from emg_hand_sim.forearm.synthesis import SyntheticForearm
    arm = SyntheticForearm(forearm_cfg)
    fs = forearm_cfg.sample_rate
    rng = np.random.default_rng(seed_order)
    parts, labels, t = [], [], 0.0
    chunk = int(round(0.02 * fs))

    def run(cls, level, seconds):
        # A segment in one call: the forearm's streams are the same however they are
        # cut (each of its random processes and filters carries its own state).
        nonlocal t
        arm.set_intent(cls, level)
        labels.append((t, cls, level))
        n = int(round(seconds * fs / chunk)) * chunk
        parts.append(arm.generate(n))
        t += n / fs

    active = [c for c in classes if c != "rest"]
    for _rep in range(repetitions):
        for level in levels:
            for cls in rng.permutation(active):
                run("rest", 0.0, rest)
                run(str(cls), float(level), hold)
    run("rest", 0.0, rest)
    # Rest is a class too: label a stretch of it as such (it is in the cues already).
    x = np.vstack(parts).astype(np.float32).astype(float)   # as the EmgRaw message carries it
    return Recording(x, fs, [f"ch{i}" for i in range(forearm_cfg.channels)], 0.0, labels)


_CSV_NAME = re.compile(r"^(?P<cls>.+?)_(?P<rep>\d+)$")


def csv_sessions(folder, sample_rate: float) -> list[tuple[int, Recording]]:
    """CSV files named ``<class>_<repetition>.csv`` (e.g. ``hand_close_2.csv``), one class
    held per file: [(repetition, recording labelled with that class), ...]."""
    out = []
    files = sorted(Path(folder).glob("*.csv"))
    if not files:
        raise ValueError(f"no CSV files in {folder}")
    for f in files:
        m = _CSV_NAME.match(f.stem)
        if not m:
            raise ValueError(f"{f.name}: expected <class>_<repetition>.csv")
        rec = load_samples(f, sample_rate)
        rec.labels = [(0.0, m.group("cls"), float("nan"))]
        out.append((int(m.group("rep")), rec))
    return out


# ---------------------------------------------------------------- training


@dataclass
class TrainingConfig:
    shrinkage: object = "auto"
    feature_transform: str = "log"
    amplitude_feature: str = "MAV"
    transition_exclusion: float = 0.3


def train(data: LabelledWindows, pipeline: PipelineConfig, cfg: TrainingConfig = TrainingConfig(),
          description: str = "") -> ClassifierModel:
    if cfg.amplitude_feature not in data.feature_names:
        raise ValueError(f"the amplitude feature {cfg.amplitude_feature} is not among the "
                         f"features {data.feature_names}")
    if data.values.shape[0] == 0:
        raise ValueError("no labelled windows to train on")
    # The window as the features node cuts it: whole samples at the stream's rate.
    window, increment = window_samples(pipeline, data.sample_rate)
    dummy = ClassifierModel(lda=LDA(), feature_names=list(data.feature_names),
                            channel_names=list(data.channel_names),
                            sample_rate=data.sample_rate,
                            window_length=window / data.sample_rate,
                            window_increment=increment / data.sample_rate,
                            pipeline={f.name: getattr(pipeline, f.name) for f in fields(pipeline)},
                            feature_transform=cfg.feature_transform,
                            amplitude_feature=cfg.amplitude_feature, description=description)
    x = dummy.vectorize(data.values)
    dummy.lda = LDA(shrinkage=cfg.shrinkage).fit(x, data.labels)
    # Level calibration: amplitude at level 1 per class (level_reference).
    amp = dummy.amplitude(data.values)
    rest = data.labels == REST
    dummy.rest_amplitude = float(np.median(amp[rest])) if rest.any() else 0.0
    for cls in dummy.classes:
        if cls != REST:
            sel = data.labels == cls
            dummy.level_calibration[cls] = level_reference(amp[sel], data.levels[sel],
                                                           dummy.rest_amplitude)
    return dummy


def level_reference(amplitude: np.ndarray, levels: np.ndarray, rest_amplitude: float) -> float:
    """[V] A class's amplitude at level 1 from its windows' amplitudes and cued levels, by
    least squares through the rest amplitude; without cued levels (CSV), the class's 95th
    percentile amplitude stands for full contraction."""
    a = amplitude - rest_amplitude
    if np.all(np.isfinite(levels)) and np.any(levels > 0):
        return rest_amplitude + float(np.sum(a * levels) / np.sum(levels * levels))
    return float(np.percentile(amplitude, 95))


def assess(model: ClassifierModel, data: LabelledWindows) -> dict:
    pred = model.lda.predict(model.vectorize(data.values))
    return evaluate(data.labels, pred, classes=model.classes, groups=data.groups)
