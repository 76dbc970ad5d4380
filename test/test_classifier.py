"""Classifier core: the shipped model, accuracy on a held-out shifted session, model files,
the sensing vector, metrics, and the emg-train command on each kind of session."""
import json
import subprocess
import sys

import numpy as np
import pytest

from emg_classifier.evaluation import evaluate
from emg_classifier.model import ClassifierModel, ModelFileError, ModelMismatch
from emg_classifier.pipeline import PipelineConfig
from emg_classifier.sensing import SensingVectorBuilder
from emg_classifier.train_cli import run as train_cli
from emg_classifier.training import synthetic_session, windows_of
from emg_hand_sim.forearm.synthesis import ForearmConfig

from harness import ROOT

DEFAULT = ROOT / "config" / "default_model.json"


@pytest.fixture(scope="module")
def retrained(tmp_path_factory):
    out = tmp_path_factory.mktemp("model") / "model.json"
    assert train_cli(["synthetic", "--config", str(ROOT / "config" / "calibration.yaml"),
                      "--out", str(out)]) == 0
    return ClassifierModel.load(out)


def test_shipped_default_model_is_up_to_date(retrained):
    shipped = ClassifierModel.load(DEFAULT)
    assert shipped.classes == retrained.classes
    assert np.allclose(shipped.lda.coef_, retrained.lda.coef_, rtol=1e-9, atol=1e-12), \
        "config/default_model.json is stale: run tools/train_default_model.sh"


def test_accuracy_on_a_held_out_session_with_electrode_shift(retrained):
    ev = retrained.evaluation["heldout"]
    classes = ev["classes"]
    assert {"rest", "hand_open", "hand_close", "wrist_pronation", "wrist_supination",
            "wrist_flexion", "wrist_extension"} <= set(classes)
    assert sum(c.startswith("select_") for c in classes) >= 4
    assert ev["windows"] > 1000
    assert ev["accuracy"] >= 0.95, ev["accuracy"]
    # Independently of the stored figure: classify a fresh shifted session ourselves.
    rec = synthetic_session(ForearmConfig(session_seed=7, electrode_shift_deg=10.0),
                            retrained.classes, repetitions=1, seed_order=3)
    data = windows_of(rec, PipelineConfig(**retrained.pipeline))
    pred = retrained.lda.predict(retrained.vectorize(data.values))
    assert np.mean(pred == data.labels) >= 0.95


@pytest.mark.faults
def test_model_file_round_trip_and_corruption(tmp_path):
    m = ClassifierModel.load(DEFAULT)
    f = tmp_path / "m.json"
    m.save(f)
    again = ClassifierModel.load(f)
    assert np.array_equal(again.lda.coef_, m.lda.coef_) and again.classes == m.classes
    text = f.read_text()
    (tmp_path / "trunc.json").write_text(text[: len(text) // 2])
    with pytest.raises(ModelFileError, match="corrupt or truncated"):
        ClassifierModel.load(tmp_path / "trunc.json")
    body = json.loads(text)
    body["lda"]["intercept"][0] += 1.0
    (tmp_path / "edit.json").write_text(json.dumps(body))
    with pytest.raises(ModelFileError, match="checksum does not match"):
        ClassifierModel.load(tmp_path / "edit.json")
    (tmp_path / "other.json").write_text('{"format": "something else"}')
    with pytest.raises(ModelFileError, match="is not a myo_hand-lda-model file"):
        ClassifierModel.load(tmp_path / "other.json")
    with pytest.raises(ModelFileError, match="cannot read"):
        ClassifierModel.load(tmp_path / "missing.json")


def test_stream_mismatch_says_what_differs():
    m = ClassifierModel.load(DEFAULT)
    m.check_stream(m.feature_names, m.channel_names, 0.2, 0.025, 1000.0)
    with pytest.raises(ModelMismatch, match=r"feature names \['MAV', 'WL'\]"):
        m.check_stream(["MAV", "WL"], m.channel_names)
    with pytest.raises(ModelMismatch, match="channels .* != model's"):
        m.check_stream(m.feature_names, list(reversed(m.channel_names)))
    with pytest.raises(ModelMismatch, match="window length 0.25 != model's 0.2"):
        m.check_stream(m.feature_names, m.channel_names, 0.25, 0.025, 1000.0)
    with pytest.raises(ModelMismatch, match="sample rate 2000 != model's 1000"):
        m.check_stream(m.feature_names, m.channel_names, 0.2, 0.025, 2000.0)


def held_windows(cls, level, seconds=2.0, shift=0.0):
    """Steady-state feature windows of one class held at one level."""
    from emg_classifier.pipeline import FeaturePipeline
    from emg_hand_sim.forearm.synthesis import SyntheticForearm
    arm = SyntheticForearm(ForearmConfig(session_seed=9, electrode_shift_deg=shift))
    p = FeaturePipeline()
    arm.set_intent(cls, level)
    out = []
    for k in range(int(seconds / 0.02)):
        out += p.process(1000.0, [f"ch{i}" for i in range(8)], 20, arm.generate(20).ravel(),
                         k * 0.02, k)
    return [w.values for w in out[8:]]          # past onset


def test_sensing_vector_signs_levels_and_grasp_persistence():
    m = ClassifierModel.load(DEFAULT)
    b = SensingVectorBuilder(m, vote_window=3, rejection_threshold=0.6)
    svs = [b.update(v) for v in held_windows("select_tripod", 0.6)]
    assert svs[-1].grasp == "tripod" and svs[-1].hand == 0.0
    for cls, field, sign in [("hand_close", "hand", 1), ("hand_open", "hand", -1),
                             ("wrist_pronation", "wrist_rotation", 1),
                             ("wrist_supination", "wrist_rotation", -1),
                             ("wrist_flexion", "wrist_flexion", 1),
                             ("wrist_extension", "wrist_flexion", -1)]:
        lows = [getattr(b.update(v), field) for v in held_windows(cls, 0.3)]
        highs = [getattr(b.update(v), field) for v in held_windows(cls, 0.7)]
        lo, hi = np.median(lows[3:]), np.median(highs[3:])
        assert np.sign(lo) == sign and np.sign(hi) == sign, (cls, lo, hi)
        # Proportional to the contraction level: 0.3 and 0.7 within 0.12 of the truth.
        assert abs(abs(lo) - 0.3) < 0.12 and abs(abs(hi) - 0.7) < 0.12, (cls, lo, hi)
        assert b.grasp == "tripod"                    # persists through other motions
    rest = [b.update(v) for v in held_windows("rest", 0.0)]
    assert all(r.hand == 0 and r.wrist_rotation == 0 and r.wrist_flexion == 0 for r in rest[3:])
    assert rest[-1].grasp == "tripod"


def test_vote_and_rejection():
    m = ClassifierModel.load(DEFAULT)
    close = held_windows("hand_close", 0.7, 1.5)
    opn = held_windows("hand_open", 0.7, 1.5)
    assert len(close) >= 3 and len(opn) >= 3
    b = SensingVectorBuilder(m, vote_window=3)
    seq = [b.update(v).decision for v in close[:3] + opn[:1] + close[:1] + opn[:3]]
    # Votes of 3: a single opposite decision is outvoted (c c c [o] c -> c); two of the
    # last three take over (c o o -> o).
    assert seq == ["hand_close"] * 5 + ["hand_open"] * 3
    never = SensingVectorBuilder(m, vote_window=1, rejection_threshold=1.01)
    out = never.update(close[0])
    assert out.rejected and out.decision == "rest" and out.hand == 0.0


def test_grasp_changes_only_after_confirmation():
    m = ClassifierModel.load(DEFAULT)
    tripod = held_windows("select_tripod", 0.6, 1.0)
    pinch = held_windows("select_pinch", 0.6, 1.0)
    b = SensingVectorBuilder(m, vote_window=1, grasp_confirm=3)
    assert [b.update(v).grasp for v in tripod[:4]] == ["", "", "tripod", "tripod"]
    # Two pinch decisions are not enough; a rest in between restarts the count.
    rest = held_windows("rest", 0.0, 0.6)
    seq = [b.update(v).grasp for v in pinch[:2] + rest[:1] + pinch[:2]]
    assert seq == ["tripod"] * 5
    assert b.update(pinch[2]).grasp == "pinch"


def test_forgotten_votes_neither_outvote_the_present_nor_finish_a_selection():
    m = ClassifierModel.load(DEFAULT)
    close = held_windows("hand_close", 0.7, 1.5)
    opn = held_windows("hand_open", 0.7, 1.5)
    pinch = held_windows("select_pinch", 0.6, 1.0)
    b = SensingVectorBuilder(m, vote_window=3, grasp_confirm=3)
    [b.update(v) for v in opn[:3]]
    b.forget_votes()               # a stall: the open decisions are the backlog's
    assert b.update(close[0]).decision == "hand_close"
    kept = SensingVectorBuilder(m, vote_window=3)
    [kept.update(v) for v in opn[:3]]
    assert kept.update(close[0]).decision == "hand_open"     # without forgetting
    [b.update(v) for v in pinch[:2]]
    b.forget_votes()
    assert [b.update(v).grasp for v in pinch[:3]] == ["", "", "pinch"]


def test_metrics_on_a_known_example():
    true = ["rest", "rest", "close", "close", "close", "open", "open"]
    pred = ["rest", "close", "close", "open", "close", "open", "open"]
    groups = [0, 0, 1, 1, 1, 2, 2]
    ev = evaluate(true, pred, classes=["rest", "close", "open"], groups=groups)
    assert ev["accuracy"] == pytest.approx(5 / 7)
    assert ev["active_error_rate"] == pytest.approx(1 / 5)
    assert ev["recall"] == {"rest": 0.5, "close": pytest.approx(2 / 3), "open": 1.0}
    assert ev["confusion"] == [[1, 1, 0], [0, 2, 1], [0, 0, 2]]
    # Pairs within a hold: (r,c) (c,o) (o,c) (o,o) -> 3 of 4 change.
    assert ev["instability"] == pytest.approx(3 / 4)


def test_emg_train_from_csv_files(tmp_path, capsys):
    from emg_hand_sim.forearm.synthesis import SyntheticForearm
    folder = tmp_path / "csv"
    folder.mkdir()
    for rep in (1, 2):
        arm = SyntheticForearm(ForearmConfig(session_seed=rep))
        for cls in ("rest", "hand_open", "hand_close", "wrist_flexion"):
            arm.set_intent(cls, 0.6)
            np.savetxt(folder / f"{cls}_{rep}.csv", arm.generate(3000), delimiter=",")
    out = tmp_path / "csv_model.json"
    assert train_cli(["csv", str(folder), "--sample-rate", "1000", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "held-out evaluation" in text and "confusion matrix" in text
    m = ClassifierModel.load(out)
    assert sorted(m.classes) == ["hand_close", "hand_open", "rest", "wrist_flexion"]
    assert m.evaluation["heldout"]["accuracy"] > 0.9


def test_emg_train_from_a_bag(tmp_path):
    import array
    from rclpy.serialization import serialize_message
    from myo_hand.msg import EmgRaw, UserIntent
    from emg_hand_sim.forearm.recording import BagWriter
    rec = synthetic_session(ForearmConfig(), ["rest", "hand_open", "hand_close", "wrist_flexion"],
                            repetitions=2, levels=(0.5,), hold=2.0, rest=1.0)
    with BagWriter(tmp_path / "bag") as w:
        w.add_topic("/emg/raw", "myo_hand/msg/EmgRaw")
        w.add_topic("/emg/intent", "myo_hand/msg/UserIntent")
        for t, cls, lvl in rec.labels:
            m = UserIntent(intent=cls, level=lvl)
            m.header.stamp.sec, m.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
            w.write("/emg/intent", int(t * 1e9), serialize_message(m))
        for k in range(rec.samples.shape[0] // 20):
            m = EmgRaw(sample_rate=1000.0, channel_names=rec.channel_names, num_samples=20,
                       sequence=k)
            t = k * 0.02
            m.header.stamp.sec, m.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
            m.data = array.array("f", rec.samples[20 * k:20 * k + 20].astype(np.float32).tobytes())
            w.write("/emg/raw", int(t * 1e9), serialize_message(m))
    out = tmp_path / "bag_model.json"
    code = subprocess.run([sys.executable, "-m", "emg_classifier.train_cli", "bag",
                           str(tmp_path / "bag"), "--out", str(out)], cwd=ROOT,
                          capture_output=True, text=True,
                          env={**__import__("os").environ, "PYTHONPATH": str(ROOT) + ":" +
                               __import__("os").environ.get("PYTHONPATH", "")})
    assert code.returncode == 0, code.stderr
    m = ClassifierModel.load(out)
    assert m.evaluation["heldout"]["accuracy"] > 0.9 and len(m.classes) == 4


def test_a_model_trained_at_250_hz_matches_the_stream_the_features_node_sends():
    # At 250 Hz the 25 ms increment is 6 whole samples, 24 ms: the model records the window
    # the pipeline cuts, so the classifier accepts the features node's messages.
    from emg_classifier.pipeline import FeaturePipeline
    from emg_classifier.training import TrainingConfig, train
    cfg = PipelineConfig(lowpass=100.0)               # below 0.95 x the 125 Hz Nyquist
    rec = synthetic_session(ForearmConfig(sample_rate=250.0), ["rest", "hand_open"],
                            repetitions=1, levels=(0.5,), hold=2.0, rest=1.0)
    model = train(windows_of(rec, cfg), cfg, TrainingConfig())
    assert model.window_increment == pytest.approx(0.024) and model.sample_rate == 250.0
    p = FeaturePipeline(cfg)
    names = rec.channel_names
    windows = [w for k in range(20) for w in p.process(
        250.0, names, 10, rec.samples[10 * k:10 * k + 10].ravel(), k * 0.04, k)]
    assert windows
    model.check_stream(p.feature_names, names, p.window / 250.0, p.increment / 250.0, 250.0)


@pytest.mark.faults
def test_features_beyond_the_models_range_are_a_rejected_decision():
    # Finite but absurd features (1e308 counts) make the decision function infinite: the
    # decision is rejected (no motion), with a finite confidence, and the next window is
    # classified as before.
    m = ClassifierModel.load(DEFAULT)
    b = SensingVectorBuilder(m, vote_window=1, rejection_threshold=0.6)
    close = held_windows("hand_close", 0.7)
    before = b.update(close[-1])
    absurd = np.full_like(np.asarray(close[-1], dtype=float), 1e308)
    sv = b.update(absurd)
    assert sv.rejected and sv.decision == "rest" and sv.hand == 0.0
    assert 0.0 <= sv.confidence <= 1.0
    after = b.update(close[-1])
    assert after.decision == before.decision == "hand_close" and not after.rejected


def test_emg_train_evaluate_gives_the_trainings_held_out_report(tmp_path, capsys):
    """A model trained on CSV files, then evaluated alone on its held-out files: the same
    report the training printed; on a recording of other channels, one line and exit 2."""
    from emg_hand_sim.forearm.synthesis import SyntheticForearm
    folder, held = tmp_path / "csv", tmp_path / "held"
    folder.mkdir()
    held.mkdir()
    for rep in (1, 2, 3):
        arm = SyntheticForearm(ForearmConfig(session_seed=rep))
        for cls in ("rest", "hand_open", "hand_close"):
            arm.set_intent(cls, 0.6)
            x = arm.generate(2000)
            np.savetxt(folder / f"{cls}_{rep}.csv", x, delimiter=",")
            if rep == 3:
                np.savetxt(held / f"{cls}_{rep}.csv", x, delimiter=",")
    model = tmp_path / "model.json"
    assert train_cli(["csv", str(folder), "--sample-rate", "1000", "--out", str(model)]) == 0
    trained = capsys.readouterr().out
    report = trained.split("held-out evaluation:\n")[1].split("\nwrote")[0]
    assert train_cli(["evaluate", str(model), str(held), "--sample-rate", "1000"]) == 0
    evaluated = capsys.readouterr().out
    assert evaluated.split(":\n", 1)[1].strip() == report.strip()
    assert "windows " in evaluated and "accuracy " in evaluated
    # Four channels are not the model's eight.
    other = tmp_path / "other"
    other.mkdir()
    np.savetxt(other / "rest_1.csv", np.zeros((2000, 4)), delimiter=",")
    with pytest.raises(SystemExit, match="channels"):
        train_cli(["evaluate", str(model), str(other), "--sample-rate", "1000"])


def test_a_calibration_below_the_bound_is_faulted_naming_its_confusions():
    from emg_classifier.evaluation import evaluate, most_confused, quality_fault
    true = ["rest"] * 10 + ["hand_open"] * 10 + ["hand_close"] * 10
    pred = ["rest"] * 10 + ["rest"] * 6 + ["hand_open"] * 4 + ["hand_open"] * 3 + \
        ["hand_close"] * 7
    ev = evaluate(true, pred, classes=["rest", "hand_open", "hand_close"])
    assert ev["accuracy"] == pytest.approx(21 / 30)
    assert most_confused(ev) == [("hand_open", "rest", 0.6), ("hand_close", "hand_open", 0.3)]
    said = quality_fault(ev, 0.8)
    assert said.startswith("held-out accuracy 70.00 % is below min_accuracy 80 % (chance: "
                           "33.3 % for 3 classes); most confused: hand_open decided as rest "
                           "in 60 %, hand_close decided as hand_open in 30 %")
    assert quality_fault(ev, 0.7) is None


def test_emg_train_refuses_a_chance_level_calibration_unless_forced(tmp_path, capsys):
    from emg_classifier.train_cli import run
    rng = np.random.default_rng(3)
    folder = tmp_path / "noise"
    folder.mkdir()
    for cls in ("rest", "hand_open", "hand_close"):      # the same noise for every class
        for rep in range(3):
            np.savetxt(folder / f"{cls}_{rep}.csv", rng.standard_normal((1500, 4)) * 1e-4,
                       delimiter=",")
    out = tmp_path / "m.json"
    args = ["csv", str(folder), "--sample-rate", "1000", "--out", str(out)]
    assert run(args) == 1 and not out.exists()
    assert "refused: held-out accuracy" in capsys.readouterr().err
    assert run(args + ["--force"]) == 0 and out.exists()
    assert "written all the same" in capsys.readouterr().err
