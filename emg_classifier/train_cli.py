"""``emg-train``: build a training set from a calibration session, train the LDA, print the
evaluation on held-out data, and write a model file.

    emg-train synthetic [--config config/calibration.yaml] --out model.json
    emg-train bag CALIBRATION_BAG [--heldout BAG] --out model.json
    emg-train csv FOLDER --sample-rate 1000 [--heldout FOLDER] --out model.json
    emg-train evaluate MODEL RECORDING [--sample-rate 1000]
    emg-train adapt MODEL RECORDING --out MODEL2 [--sample-rate 1000]

synthetic
    a calibration session of the synthetic forearm scripted by the config file, evaluated
    on its held-out session (another day, electrodes shifted).
bag
    a rosbag2 bag with raw EMG on ``/emg/raw`` and the cued intent on ``/emg/intent`` (as
    ``emg_source`` or a cueing tool publishes it); held out: ``--heldout``, or else the
    last repetition of every class.
csv
    one CSV per class and repetition, ``<class>_<repetition>.csv`` (rows samples, columns
    channels, volts); held out: ``--heldout``, or else each class's highest repetition.
evaluate
    the accuracy of a model on a labelled recording (a bag with its cues, or a folder of
    CSV files as above, ``--sample-rate`` given), through the pipeline the model was
    trained with; the same report as the training's held-out evaluation.
adapt
    the model re-calibrated to a new session from a short labelled recording (as for
    evaluate): the ring's rotation from its gestures and, with more than one gesture, the
    class statistics of the classes it holds weighed against the stored ones
    (:mod:`emg_classifier.adaptation`); with one gesture (a synchronisation gesture), the
    rotation only.

Raw recordings go through the same filters, windows and features as the live node. The
pipeline and training settings come from the config file (``pipeline``, ``training``).
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import fields
from pathlib import Path

import numpy as np

from emg_classifier.adaptation import AdaptationConfig, adapt
from emg_classifier.evaluation import format_report, quality_fault
from emg_classifier.lda import DegenerateTrainingData
from emg_classifier.model import ClassifierModel
from emg_classifier.pipeline import PipelineConfig
from emg_classifier.training import (LabelledWindows, TrainingConfig, assess, augmented_windows,
                                     csv_sessions, synthetic_session, train, windows_of)
from emg_hand_sim.common.command import command_main
from emg_hand_sim.common.files import FileFault, load_yaml
from emg_hand_sim.common.paths import config_path
from emg_hand_sim.forearm.recording import recording_from_bag
from emg_hand_sim.forearm.synthesis import ForearmConfig


def default_config() -> Path:
    """The package's calibration protocol, ``config/calibration.yaml``."""
    return config_path("", "calibration.yaml")


def load_config(path) -> dict:
    try:
        cfg = load_yaml(path, "calibration file")
    except FileFault as exc:
        raise SystemExit(f"emg-train: {exc}")
    if cfg is not None and not isinstance(cfg, dict):
        raise SystemExit(f"emg-train: calibration file {path} is not a mapping")
    return cfg or {}


#: [1] The held-out accuracy below which a calibration is refused, where the calibration
#: file does not say (``acceptance.min_accuracy``).
MIN_ACCURACY = 0.8


def min_accuracy_of(cfg: dict) -> float:
    """The calibration file's ``acceptance.min_accuracy``, checked to be in [0, 1]."""
    value = (cfg.get("acceptance") or {}).get("min_accuracy", MIN_ACCURACY)
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not 0.0 <= value <= 1.0:
        raise SystemExit(f"emg-train: acceptance.min_accuracy = {value!r}: a number in [0, 1]")
    return float(value)


def pipeline_of(cfg: dict) -> PipelineConfig:
    known = {f.name for f in fields(PipelineConfig)}
    bad = set(cfg.get("pipeline", {})) - known
    if bad:
        raise SystemExit(f"emg-train: unknown pipeline setting(s) {sorted(bad)}")
    return PipelineConfig(**cfg.get("pipeline", {}))


def training_of(cfg: dict) -> tuple[TrainingConfig, list]:
    t = dict(cfg.get("training", {}))
    shifts = t.pop("shift_augmentation", [0.0])
    if t.get("shrinkage") in ("none", None):
        t["shrinkage"] = None
    return TrainingConfig(**t), [float(s) for s in shifts]


def forearm_of(d: dict) -> ForearmConfig:
    known = set(ForearmConfig.field_names())
    bad = set(d) - known
    if bad:
        raise SystemExit(f"emg-train: unknown forearm setting(s) {sorted(bad)}")
    return ForearmConfig(**d)


def hold_out_last(data: LabelledWindows) -> tuple[LabelledWindows, LabelledWindows]:
    """Split off the last hold (cue segment) of every class."""
    test = np.zeros(len(data.labels), dtype=bool)
    for cls in np.unique(data.labels):
        g = data.groups[data.labels == cls]
        test |= (data.labels == cls) & (data.groups == g.max())
    return data.subset(~test), data.subset(test)


def synthetic_sets(a, cfg: dict, pipe, shifts, ex):
    """Training and held-out windows of a synthetic calibration session, and its name."""
    proto = cfg.get("protocol", {})
    classes = cfg.get("classes")
    kw = dict(repetitions=int(proto.get("repetitions", 3)),
              levels=tuple(proto.get("levels", (0.3, 0.7))),
              hold=float(proto.get("hold", 3.0)), rest=float(proto.get("rest", 1.5)))
    rec = synthetic_session(forearm_of(cfg.get("forearm", {})), classes, **kw)
    train_set = augmented_windows(rec, pipe, shifts, ex)
    kw["repetitions"] = int(proto.get("heldout_repetitions", 1))
    held = synthetic_session(forearm_of(cfg.get("heldout_forearm", cfg.get("forearm", {}))),
                             classes, seed_order=1, **kw)
    return (train_set, windows_of(held, pipe, ex),
            f"synthetic forearm session ({a.config or default_config()})")


def bag_sets(a, cfg: dict, pipe, shifts, ex):
    """Training and held-out windows of a calibration bag (its last repetition of each
    class held out, unless a held-out bag is given), and its name."""
    if not a.path:
        raise SystemExit("emg-train bag: give the calibration bag")
    rec = recording_from_bag(a.path)
    if not rec.labels:
        raise SystemExit(f"emg-train: {a.path} has no intent cues on /emg/intent")
    if a.heldout:
        return (augmented_windows(rec, pipe, shifts, ex),
                windows_of(recording_from_bag(a.heldout), pipe, ex), f"bag {a.path}")
    train_set, test_set = hold_out_last(windows_of(rec, pipe, ex))
    if shifts != [0.0]:
        print("emg-train: shift augmentation needs a separate held-out bag; not used",
              file=sys.stderr)
    return train_set, test_set, f"bag {a.path}"


def csv_sets(a, cfg: dict, pipe, shifts, ex):
    """Training and held-out windows of a folder of ``<class>_<rep>.csv`` files (the last
    repetition of each class held out, unless a held-out folder is given), and its name."""
    if not a.path or a.sample_rate <= 0:
        raise SystemExit("emg-train csv: give the folder and --sample-rate")
    sessions = csv_sessions(a.path, a.sample_rate)
    if a.heldout:
        train_recs = [r for _, r in sessions]
        test_recs = [r for _, r in csv_sessions(a.heldout, a.sample_rate)]
    else:
        last = {}
        for rep, r in sessions:
            last[r.labels[0][1]] = max(last.get(r.labels[0][1], rep), rep)
        train_recs = [r for rep, r in sessions if rep != last[r.labels[0][1]]]
        test_recs = [r for rep, r in sessions if rep == last[r.labels[0][1]]]
        if not train_recs:
            raise SystemExit("emg-train csv: need at least two repetitions per class")
    # Each file starts with the class held: no transition to exclude but the filters'.
    train_set = LabelledWindows.concat([augmented_windows(r, pipe, shifts, 0.0)
                                        for r in train_recs])
    test_set = LabelledWindows.concat([windows_of(r, pipe, 0.0) for r in test_recs])
    return train_set, test_set, f"CSV sessions {a.path}"


SOURCES = {"synthetic": synthetic_sets, "bag": bag_sets, "csv": csv_sets}


def recording_windows(path, sample_rate: float, pipe, exclusion: float) -> LabelledWindows:
    """The labelled windows of a recording: a folder of CSV files (``sample_rate``
    needed) or a bag with its cues."""
    path = Path(path)
    if path.is_dir() and any(path.glob("*.csv")):
        if sample_rate <= 0:
            raise SystemExit(f"emg-train: the CSV files of {path} need --sample-rate")
        recs = [r for _, r in csv_sessions(path, sample_rate)]
        return LabelledWindows.concat([windows_of(r, pipe, 0.0) for r in recs])
    rec = recording_from_bag(path)
    if not rec.labels:
        raise SystemExit(f"emg-train: {path} has no intent cues on /emg/intent")
    return windows_of(rec, pipe, exclusion)


def recording_args(prog: str, description: str) -> argparse.ArgumentParser:
    """The arguments of the commands that take a model and a labelled recording."""
    ap = argparse.ArgumentParser(prog=prog, description=description)
    ap.add_argument("model", help="model file (emg-train's)")
    ap.add_argument("recording", help="bag, or folder of <class>_<rep>.csv files")
    ap.add_argument("--sample-rate", type=float, default=0.0, help="[Hz] of the CSV files")
    ap.add_argument("--transition-exclusion", type=float, default=0.3,
                    help="[s] windows this soon after a cue change are left out (bags)")
    return ap


def model_and_windows(a) -> tuple[ClassifierModel, LabelledWindows]:
    """The model of ``a.model`` and the labelled windows of ``a.recording`` through the
    pipeline it was trained with."""
    model = ClassifierModel.load(a.model)
    names = {f.name for f in fields(PipelineConfig)}
    pipe = PipelineConfig(**{k: v for k, v in model.pipeline.items() if k in names})
    data = recording_windows(a.recording, a.sample_rate, pipe, a.transition_exclusion)
    if list(data.channel_names) != list(model.channel_names):
        raise SystemExit(f"emg-train: {a.recording} has the channels "
                         f"{list(data.channel_names)}, the model {list(model.channel_names)}")
    unknown = sorted(set(data.labels) - set(model.classes))
    if unknown:
        print(f"emg-train: classes the model does not know, left out: {unknown}",
              file=sys.stderr)
    return model, data


def evaluate_model(argv) -> int:
    """``emg-train evaluate MODEL RECORDING``: print the model's accuracy on it."""
    a = recording_args("emg-train evaluate",
                       "a model's accuracy on a labelled recording").parse_args(argv)
    model, data = model_and_windows(a)
    print(f"model {a.model} on {a.recording}:")
    print(format_report(assess(model, data)))
    return 0


def adapt_model(argv) -> int:
    """``emg-train adapt MODEL RECORDING --out MODEL2``: the model adapted to the
    recording's session."""
    ap = recording_args("emg-train adapt", "a model re-calibrated to a new session from a "
                        "short labelled recording")
    ap.add_argument("--out", required=True, help="adapted model file to write")
    ap.add_argument("--config", default=None, help="calibration file whose 'adaptation' "
                    "gives the weights (default: the package's)")
    ap.add_argument("--no-rotation", action="store_true",
                    help="electrodes that are not a ring: keep the model's rotation")
    ap.add_argument("--prior-windows", type=float, default=None,
                    help="[windows] a stored class mean counts as (overrides the file)")
    ap.add_argument("--prior-windows-covariance", type=float, default=None,
                    help="[windows] the stored covariance counts as (overrides the file)")
    a = ap.parse_args(argv)
    try:
        cfg = AdaptationConfig.from_config(
            load_config(a.config or default_config()), prior_windows=a.prior_windows,
            prior_windows_covariance=a.prior_windows_covariance)
    except ValueError as exc:
        raise SystemExit(f"emg-train adapt: {exc}")
    model, data = model_and_windows(a)
    try:
        adapted, report = adapt(model, data, cfg, ring=not a.no_rotation)
    except (ValueError, DegenerateTrainingData) as exc:
        raise SystemExit(f"emg-train adapt: {a.recording}: {exc}")
    adapted.evaluation = {"adaptation": {"recording": str(a.recording), "windows":
                                         int(len(data.labels)), "rotation": report.rotation},
                          "before": model.evaluation}
    adapted.save(a.out)
    print(f"model {a.model} adapted on {a.recording} ({len(data.labels)} windows):")
    print(report.summary())
    print(f"wrote {a.out}")
    return 0


COMMANDS = {"evaluate": evaluate_model, "adapt": adapt_model}


def run(argv=None) -> int:
    """``emg-train``: train, evaluate on the held-out windows, write the model (or, with
    ``evaluate``, evaluate a model)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] and argv[0] in COMMANDS:
        return COMMANDS[argv[0]](argv[1:])
    ap = argparse.ArgumentParser(prog="emg-train", description=__doc__.split("\n\n")[0],
                                 epilog="emg-train evaluate MODEL RECORDING: a model's "
                                 "accuracy on a labelled recording; emg-train adapt MODEL "
                                 "RECORDING --out MODEL2: a model re-calibrated to a new "
                                 "session (each with --help)")
    ap.add_argument("source", choices=tuple(SOURCES))
    ap.add_argument("path", nargs="?", help="bag or CSV folder (bag, csv)")
    ap.add_argument("--config", default=None, help="calibration config (YAML)")
    ap.add_argument("--heldout", default=None, help="held-out bag or CSV folder")
    ap.add_argument("--sample-rate", type=float, default=0.0, help="[Hz] of the CSV files")
    ap.add_argument("--out", required=True, help="model file to write")
    ap.add_argument("--force", action="store_true", help="write the model even when its "
                    "held-out accuracy is below the config's acceptance.min_accuracy")
    a = ap.parse_args(argv)
    cfg = load_config(a.config or default_config())
    pipe = pipeline_of(cfg)
    tcfg, shifts = training_of(cfg)
    train_set, test_set, desc = SOURCES[a.source](a, cfg, pipe, shifts,
                                                  tcfg.transition_exclusion)
    model = train(train_set, pipe, tcfg, description=desc)
    ev_train = assess(model, train_set)
    ev_test = assess(model, test_set)
    model.evaluation = {"training": ev_train, "heldout": ev_test}
    print(f"trained on {ev_train['windows']} windows ({len(model.classes)} classes, "
          f"{len(model.feature_names)} features x {len(model.channel_names)} channels); "
          f"training accuracy {ev_train['accuracy'] * 100:.2f} %")
    print("held-out evaluation:")
    print(format_report(ev_test))
    fault = quality_fault(ev_test, min_accuracy_of(cfg))
    if fault and not a.force:
        print(f"emg-train: refused: {fault}; {a.out} not written (--force writes it)",
              file=sys.stderr)
        return 1
    if fault:
        print(f"emg-train: written all the same (--force): {fault}", file=sys.stderr)
    model.save(a.out)
    print(f"wrote {a.out}")
    return 0


def main() -> None:
    """The ``emg-train`` executable: a bad recording, folder, config or model is one line on
    stderr and exit code 2."""
    command_main("emg-train", run)


if __name__ == "__main__":
    main()
