"""The re-calibration study (pure Python): a model trained on one day's session, used on
another day's sessions with the ring turned by any angle, as it is, after the
synchronisation gesture, after a short recording of every class, and against a full new
calibration of that day.

The other day is another session of the synthetic forearm (``session_seed``: other
per-channel gains and noise; the same subject); each of its recordings is its own
realisation (``noise_seed``). ``make adaptation`` runs it over the whole turn
(``tools/adaptation_table.py``) and docs/classifier.md shows the table and the plot.
"""
from __future__ import annotations

from dataclasses import dataclass

from emg_classifier.adaptation import AdaptationConfig, adapt
from emg_classifier.calibration import REST
from emg_classifier.model import ClassifierModel
from emg_classifier.pipeline import PipelineConfig
from emg_classifier.training import (TrainingConfig, assess, augmented_windows,
                                     synthetic_session, train, windows_of)
from emg_hand_sim.forearm.synthesis import ForearmConfig

#: The conditions of a row, in order.
CONDITIONS = ("unadapted", "sync gesture", "1 s of every class", "2 s of every class",
              "full calibration")


@dataclass(frozen=True)
class StudyDay:
    """The other day and its recordings."""

    session_seed: int = 3           # the day: gains and noise
    evaluation_noise: int = 0       # the realisation of the evaluation session (0: own)
    adaptation_noise: int = 5       # of the short recordings
    calibration_noise: int = 6      # of the full calibration
    sync_gesture: str = "wrist_extension"
    sync_hold: float = 2.0          # [s]
    level: float = 0.5              # [1] of the short recordings
    rest: float = 1.0               # [s] between their gestures
    noise_scale: float = 1.0        # [1] every noise source of the day scaled by this


def short_recording(model, day: ForearmConfig, classes, hold: float, study: StudyDay):
    """Labelled windows of a short session: each of ``classes`` held ``hold`` s once."""
    rec = synthetic_session(day.with_(noise_seed=study.adaptation_noise), classes,
                            repetitions=1, levels=(study.level,), hold=hold, rest=study.rest,
                            seed_order=3)
    return windows_of(rec, PipelineConfig(**model.pipeline))


def full_calibration(model, day: ForearmConfig, protocol: dict, training: TrainingConfig,
                     shifts, study: StudyDay) -> ClassifierModel:
    """A model trained afresh on a full calibration session of ``day`` (the protocol of
    the calibration file)."""
    pipe = PipelineConfig(**model.pipeline)
    rec = synthetic_session(day.with_(noise_seed=study.calibration_noise), model.classes,
                            repetitions=int(protocol.get("repetitions", 3)),
                            levels=tuple(protocol.get("levels", (0.3, 0.7))),
                            hold=float(protocol.get("hold", 3.0)),
                            rest=float(protocol.get("rest", 1.5)))
    return train(augmented_windows(rec, pipe, shifts, training.transition_exclusion), pipe,
                 training)


def accuracies_at(model: ClassifierModel, shift_deg: float, protocol: dict,
                  training: TrainingConfig, shifts, cfg: AdaptationConfig,
                  study: StudyDay = StudyDay()) -> dict:
    """{condition: accuracy} on the other day's evaluation session with the ring turned by
    ``shift_deg``, and the rotations the adaptations found [deg]."""
    day = ForearmConfig(session_seed=study.session_seed,
                        electrode_shift_deg=shift_deg).with_noise_scale(study.noise_scale)
    evaluation = windows_of(synthetic_session(day.with_(noise_seed=study.evaluation_noise),
                                              model.classes, repetitions=1, seed_order=11),
                            PipelineConfig(**model.pipeline))
    out = {"unadapted": assess(model, evaluation)["accuracy"]}
    found = {}
    recordings = {"sync gesture": ([REST, study.sync_gesture], study.sync_hold),
                  "1 s of every class": (model.classes, 1.0),
                  "2 s of every class": (model.classes, 2.0)}
    for name, (classes, hold) in recordings.items():
        adapted, report = adapt(model, short_recording(model, day, classes, hold, study), cfg)
        out[name] = assess(adapted, evaluation)["accuracy"]
        found[name] = report.rotation_deg
    fresh = full_calibration(model, day, protocol, training, shifts, study)
    out["full calibration"] = assess(fresh, evaluation)["accuracy"]
    return {"accuracy": out, "rotation": found}
