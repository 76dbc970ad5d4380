"""Session re-calibration: the ring's rotation (against exact patterns and the synthetic
forearm's own rotated ring), the adaptive LDA (against an independent computation of its
weighted statistics), the model file's rotation, and ``emg-train adapt``."""
import hashlib
import json
import math

import numpy as np
import pytest

from emg_classifier.adaptation import AdaptationConfig, adapt
from emg_classifier.model import ClassifierModel, ModelFileError
from emg_classifier.pipeline import PipelineConfig
from emg_classifier.ring import estimate_rotation, rotate, rotation_matrix
from emg_classifier.train_cli import default_config, load_config, run as train_cli
from emg_classifier.training import LabelledWindows, assess, synthetic_session, windows_of
from emg_hand_sim.forearm.synthesis import ForearmConfig, SyntheticForearm

from harness import ROOT

DEFAULT = ROOT / "config" / "default_model.json"
#: The package's weighting (config/calibration.yaml)
WEIGHTS = AdaptationConfig.from_config(load_config(default_config()))


def ring_distance(a: float, b: float, channels: int) -> float:
    """[electrode spacings] between two rotations, the short way round."""
    d = (a - b) % channels
    return min(d, channels - d)


@pytest.mark.parametrize("channels", [7, 8, 16])
def test_a_whole_rotation_is_the_channels_rolled(channels):
    x = np.random.default_rng(channels).normal(size=(3, channels))
    for k in range(-channels, 2 * channels):
        assert np.allclose(rotate(x, float(k)), np.roll(x, k, axis=-1))


@pytest.mark.parametrize("channels", [8, 16])
def test_a_fractional_rotation_is_exact_for_the_rings_harmonics(channels):
    """A pattern of harmonics below the ring's Nyquist rate, rotated by s, is the pattern
    evaluated at c - s."""
    c = np.arange(channels)

    def pattern(shift):
        a = 2 * np.pi * (c - shift) / channels
        return 0.3 + np.cos(a - 0.4) - 0.5 * np.sin(2 * a) + 0.2 * np.cos(3 * a + 1.0)

    for s in (0.25, 1.5, 2.71, -3.3, 7.9):
        assert np.allclose(rotate(pattern(0.0), s), pattern(s), atol=1e-12)
    # Odd rings have no Nyquist term: rotations compose exactly.
    r = rotation_matrix(7, 1.2) @ rotation_matrix(7, 2.35)
    assert np.allclose(r, rotation_matrix(7, 3.55))


def volume_conduction(channels, centres, shift, kappa=2.5):
    """(K, 1, C) log amplitudes of muscles at ``centres`` [rad] on a ring rotated by
    ``shift`` spacings: log of exp(kappa cos(angle)), computed directly."""
    theta = 2 * np.pi * (np.arange(channels) + shift) / channels
    return np.stack([[kappa * np.cos(theta - phi)] for phi in centres])


@pytest.mark.parametrize("shift", [0.0, 0.4, 1.0, 2.7, 4.0, 5.55, 7.8])
def test_the_rotation_is_found_from_log_amplitude_patterns_despite_gains(shift):
    rng = np.random.default_rng(int(shift * 100))
    centres = [0.3, 2.0, 4.1]
    trained = volume_conduction(8, centres, 0.0)
    # Another day: an overall gain change (an offset of the log) and per-channel gains.
    new = volume_conduction(8, centres, shift) + 0.7 + rng.normal(0, 0.1, 8)
    assert ring_distance(estimate_rotation(new, trained), shift, 8) < 0.1


@pytest.fixture(scope="module")
def model():
    return ClassifierModel.load(DEFAULT)


def session(cfg, classes, hold, levels=(0.5,), seed_order=0):
    """Labelled windows of a synthetic session through the default pipeline."""
    rec = synthetic_session(cfg, classes, repetitions=1, levels=levels, hold=hold, rest=1.0,
                            seed_order=seed_order)
    return windows_of(rec, PipelineConfig(**ClassifierModel.load(DEFAULT).pipeline))


def test_the_sync_gesture_finds_the_forearms_rotation_and_restores_the_accuracy(model):
    """Another day's session with the ring turned by 100 degrees (2.22 spacings): the
    unadapted model fails; 2 s of one gesture give the rotation and, with it, the
    accuracy the model has on that day unturned."""
    day = ForearmConfig(session_seed=3)
    classes = model.classes
    unturned = assess(model, session(day, classes, 2.0, seed_order=11))["accuracy"]
    turned_day = day.with_(electrode_shift_deg=100.0)
    turned = session(turned_day, classes, 2.0, seed_order=11)
    assert assess(model, turned)["accuracy"] < 0.6
    sync = session(turned_day.with_(noise_seed=5), ["rest", "wrist_extension"], 2.0)
    adapted, report = adapt(model, sync, WEIGHTS)
    assert ring_distance(report.rotation, 100.0 * 8 / 360, 8) < 0.15
    assert report.updated == {}
    assert np.array_equal(adapted.lda.coef_, model.lda.coef_)     # the rotation only
    assert assess(adapted, turned)["accuracy"] >= unturned - 0.03


def test_a_rotation_that_decides_the_recording_worse_or_no_ring_keeps_the_models(
        model, monkeypatch):
    """Electrodes that are no ring (``ring`` false) keep the model's rotation; so does an
    estimate that decides the recording's windows worse than the model's rotation (here a
    wrong estimate forced on an unturned session)."""
    from emg_classifier import adaptation
    sync = session(ForearmConfig(session_seed=3, noise_seed=5), ["rest", "wrist_extension"],
                   2.0)
    kept, report = adapt(model, sync, WEIGHTS, ring=False)
    assert kept.rotation == 0.0 and "no ring" in report.summary()
    monkeypatch.setattr(adaptation, "session_rotation", lambda m, d: (4.0, ["wrist_extension"]))
    kept, report = adapt(model, sync, WEIGHTS)
    assert kept.rotation == 0.0 and "decides the recording worse" in report.summary()


def windows(rng, classes, n, channels=8, features=("MAV", "ZC", "SSC", "WL", "RMS")):
    """Random labelled windows of plausible magnitudes."""
    labels = np.repeat(classes, n)
    v = np.exp(rng.normal(-9, 0.5, (len(labels), len(features), channels)))
    v[:, 1:3] = rng.integers(5, 60, (len(labels), 2, channels))
    return LabelledWindows(v, labels, np.full(len(labels), 0.5), np.arange(len(labels)) * .025,
                           np.zeros(len(labels), int), list(features),
                           [f"ch{i}" for i in range(channels)], 1000.0)


def test_the_adapted_statistics_are_the_stated_weighting(model):
    """Means (1 - w) mu + w m, w = n / (n + prior_windows); covariance (1 - w) W + w S,
    w = N / (N + prior_windows_covariance); the discriminants of those; classes not in
    the recording unchanged: computed here independently."""
    rng = np.random.default_rng(4)
    held = ["rest", "hand_close", "wrist_flexion"]
    data = windows(rng, held, 30)
    cfg = AdaptationConfig(prior_windows=12.0, prior_windows_covariance=90.0)
    adapted, report = adapt(model, data, cfg)
    s = report.rotation
    shape = (len(model.feature_names), len(model.channel_names))
    v = data.values.copy()
    for i, f in enumerate(model.feature_names):
        if f in ("MAV", "RMS", "WL"):
            v[:, i] = np.log(v[:, i])
    x = np.einsum("nfc,dc->nfd", v, rotation_matrix(8, s)).reshape(len(v), -1)
    means, scatter = model.lda.means_.copy(), 0
    for cls in held:
        k = model.classes.index(cls)
        xc = x[data.labels == cls]
        means[k] = (12.0 * model.lda.means_[k] + 30 * xc.mean(0)) / 42.0
        scatter = scatter + (xc - xc.mean(0)).T @ (xc - xc.mean(0))
    cov = (90.0 * model.lda.covariance_ + scatter) / (90.0 + 90)
    assert np.allclose(adapted.lda.means_, means, rtol=1e-10, atol=1e-12)
    assert np.allclose(adapted.lda.covariance_, cov, rtol=1e-10, atol=1e-14)
    coef = np.linalg.solve(cov, means.T).T
    assert np.allclose(adapted.lda.coef_, coef, rtol=1e-6, atol=1e-6 * np.abs(coef).max())
    assert report.covariance_weight == pytest.approx(90 / 180)
    assert report.updated["hand_close"] == (30, pytest.approx(30 / 42))
    kept = [k for k, c in enumerate(model.classes) if c not in held]
    assert np.array_equal(adapted.lda.means_[kept], model.lda.means_[kept])
    assert adapted.rotation == s and shape == (5, 8)
    # Decisions go through the rotation: the adapted model on the raw windows is the LDA
    # of the rotated inputs.
    assert np.array_equal(adapted.lda.predict(adapted.vectorize(data.values)),
                          adapted.lda.predict(x))


def test_a_recording_without_a_gesture_or_of_other_channels_is_refused(model):
    rng = np.random.default_rng(1)
    with pytest.raises(ValueError, match="no gesture"):
        adapt(model, windows(rng, ["rest"], 10), WEIGHTS)
    with pytest.raises(ValueError, match="channels"):
        adapt(model, windows(rng, ["rest", "hand_close"], 10, channels=4), WEIGHTS)
    with pytest.raises(ValueError, match="prior_windows"):
        AdaptationConfig(prior_windows=-1.0, prior_windows_covariance=1.0)
    with pytest.raises(ValueError, match="lacks"):
        AdaptationConfig.from_config({"adaptation": {"prior_windows": 3}})


def test_the_rotation_is_kept_in_the_model_file_and_checked(model, tmp_path):
    f = tmp_path / "m.json"
    ClassifierModel(**{**vars(model), "rotation": 2.5}).save(f)
    again = ClassifierModel.load(f)
    assert again.rotation == 2.5
    assert np.array_equal(again.lda.covariance_, model.lda.covariance_)
    assert np.array_equal(again.lda.counts_, model.lda.counts_)
    for bad in (8.0, -0.5, math.nan):
        body = json.loads(f.read_text())
        body.pop("sha256")
        body["rotation"] = bad          # a valid checksum over a bad value
        body["sha256"] = hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()
        (tmp_path / "bad.json").write_text(json.dumps(body))
        with pytest.raises(ModelFileError, match="ring rotation"):
            ClassifierModel.load(tmp_path / "bad.json")
    # A file of the format before the statistics were kept: refused, saying what to do.
    body = json.loads(f.read_text())
    body["version"] = 1
    (tmp_path / "old.json").write_text(json.dumps(body))
    with pytest.raises(ModelFileError, match="version 1 .*retrain"):
        ClassifierModel.load(tmp_path / "old.json")


def write_csv(folder, cfg, classes, samples, rep=1):
    folder.mkdir(exist_ok=True)
    arm = SyntheticForearm(cfg)
    for cls in classes:
        arm.set_intent(cls, 0.6)
        np.savetxt(folder / f"{cls}_{rep}.csv", arm.generate(samples), delimiter=",")


def test_emg_train_adapt_writes_a_model_that_evaluates_better(tmp_path, capsys):
    """On CSV files of a turned ring: ``emg-train adapt`` writes the adapted model, which
    ``emg-train evaluate`` finds better than the original on a held-out recording; a bad
    recording is one line and exit 2."""
    classes = ClassifierModel.load(DEFAULT).classes
    day = ForearmConfig(session_seed=4, electrode_shift_deg=200.0)
    write_csv(tmp_path / "short", day.with_(noise_seed=8), classes, 1500)
    write_csv(tmp_path / "held", day.with_(noise_seed=9), classes[:7], 2000, rep=2)
    out = tmp_path / "adapted.json"
    assert train_cli(["adapt", str(DEFAULT), str(tmp_path / "short"), "--sample-rate", "1000",
                      "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "ring rotation" in said and f"wrote {out}" in said
    adapted = ClassifierModel.load(out)
    assert ring_distance(adapted.rotation, 200.0 * 8 / 360, 8) < 0.15

    def accuracy(model_file):
        assert train_cli(["evaluate", str(model_file), str(tmp_path / "held"),
                          "--sample-rate", "1000"]) == 0
        text = capsys.readouterr().out
        return float(text.split("accuracy ")[1].split(" %")[0])

    assert accuracy(DEFAULT) < 60.0
    assert accuracy(out) > 95.0
    with pytest.raises(SystemExit, match="sample-rate"):
        train_cli(["adapt", str(DEFAULT), str(tmp_path / "short"), "--out", str(out)])
