"""Guided calibration: the cues of a protocol (emg_classifier.calibration), and
``emg-calibrate`` on the live graph with the synthetic forearm following its cues."""
import subprocess

import pytest
import yaml

from emg_classifier.calibration import Cue, adaptation_schedule, cue_schedule, session_duration

PROTOCOL = {
    "forearm": {"channels": 8, "sample_rate": 1000.0},
    "classes": ["rest", "hand_open", "hand_close"],
    "protocol": {"repetitions": 2, "levels": [0.6], "hold": 1.2, "rest": 0.8},
    "pipeline": {"window_length": 0.2, "window_increment": 0.025, "features": "hudgins_rms"},
    "training": {"shrinkage": "auto", "feature_transform": "log",
                 "transition_exclusion": 0.3, "shift_augmentation": [0.0]},
}


def test_the_protocol_holds_every_class_at_every_level_with_a_rest_after_each():
    cues = cue_schedule({"classes": ["rest", "hand_open", "hand_close"],
                         "protocol": {"repetitions": 2, "levels": [0.3, 0.8], "hold": 2.0,
                                      "rest": 1.0}})
    held = [(c.intent, c.level) for c in cues if c.intent != "rest"]
    assert held == [("hand_open", 0.3), ("hand_close", 0.3), ("hand_open", 0.8),
                    ("hand_close", 0.8)] * 2
    assert cues[0] == Cue("rest", 0.0, 1.0)
    assert all(c.intent == "rest" for c in cues[::2]) and len(cues) == 2 * len(held) + 1
    assert session_duration(cues) == pytest.approx(8 * 2.0 + 9 * 1.0)
    assert Cue("hand_close", 0.5, 1).text() == "hand close, medium force"
    assert Cue("select_tripod", 0.9, 1).text() == "select tripod, strong force"
    assert Cue("wrist_flexion", 0.2, 1).text() == "wrist flexion, light force"


def test_the_adaptation_session_is_the_sync_gesture_or_every_class_once():
    cfg = {"classes": ["rest", "hand_open", "wrist_extension"],
           "adaptation": {"sync_gesture": "wrist_extension", "hold": 2.0, "rest": 1.0,
                          "level": 0.5}}
    assert adaptation_schedule(cfg, sync=True) == [
        Cue("rest", 0.0, 1.0), Cue("wrist_extension", 0.5, 2.0), Cue("rest", 0.0, 1.0)]
    every = adaptation_schedule(cfg, sync=False)
    assert [c.intent for c in every] == ["rest", "hand_open", "rest", "wrist_extension", "rest"]
    with pytest.raises(ValueError, match="sync gesture"):
        adaptation_schedule({**cfg, "classes": ["rest", "hand_open"]}, sync=True)
    with pytest.raises(ValueError, match="level"):
        adaptation_schedule({**cfg, "adaptation": {"level": 1.5}}, sync=True)


@pytest.mark.parametrize("bad", [{"classes": ["rest"]},
                                 {"classes": ["hand_open"], "protocol": {"hold": 0}}])
def test_a_protocol_without_classes_or_times_is_refused(bad):
    with pytest.raises(ValueError):
        cue_schedule(bad)


def test_emg_calibrate_cues_the_synthetic_forearm_records_and_trains(graph, tmp_path):
    from emg_classifier.model import ClassifierModel
    from emg_hand_sim.forearm.recording import recording_from_bag
    from harness import executable, share
    cfg = tmp_path / "protocol.yaml"
    cfg.write_text(yaml.safe_dump(PROTOCOL))
    src = graph.start("emg_source", params_files=[share("config", "emg_source.yaml")],
                      params={"intent_source": "topic", "wait_for_subscribers": 0},
                      node_name="emg_source")
    out, bag = tmp_path / "model.json", tmp_path / "session"
    r = subprocess.run([str(executable("emg-calibrate")), "--config", str(cfg), "--out",
                        str(out), "--bag", str(bag)], capture_output=True, text=True,
                       timeout=180)
    assert src.alive(), src.output()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "hand close, medium force" in r.stdout and "held-out evaluation" in r.stdout
    assert "windows " in r.stdout and "accuracy " in r.stdout
    rec = recording_from_bag(bag)
    cued = [c for _, c, _ in rec.labels]
    assert cued.count("hand_close") >= 2 and cued.count("hand_open") >= 2
    assert rec.samples.shape[1] == 8
    # The recording is long enough for the protocol (8.8 s) and the model is its own.
    assert rec.samples.shape[0] / rec.sample_rate > 8.5
    model = ClassifierModel.load(out)
    assert sorted(model.classes) == ["hand_close", "hand_open", "rest"]
    assert model.evaluation["heldout"]["accuracy"] > 0.8


def test_emg_calibrate_without_an_emg_source_is_one_line_and_exit_2(tmp_path):
    from harness import executable
    cfg = tmp_path / "protocol.yaml"
    cfg.write_text(yaml.safe_dump(PROTOCOL))
    r = subprocess.run([str(executable("emg-calibrate")), "--config", str(cfg), "--out",
                        str(tmp_path / "m.json"), "--wait", "3"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "no /emg/raw publisher" in r.stderr and "Traceback" not in r.stderr


def test_emg_calibrate_adapt_with_the_sync_gesture_finds_the_rings_rotation(graph, tmp_path):
    """Another day (session 3) with the ring turned by 100 degrees: the short session of the
    sync gesture alone gives the default model the rotation (2.22 electrode spacings)."""
    from emg_classifier.model import ClassifierModel
    from harness import executable, share
    src = graph.start("emg_source", params_files=[share("config", "emg_source.yaml")],
                      params={"intent_source": "topic", "wait_for_subscribers": 0,
                              "session_seed": 3, "electrode_shift_deg": 100.0},
                      node_name="emg_source")
    out = tmp_path / "today.json"
    r = subprocess.run([str(executable("emg-calibrate")), "--adapt",
                        str(share("config", "default_model.json")), "--sync", "--out", str(out),
                        "--bag", str(tmp_path / "sync")], capture_output=True, text=True,
                       timeout=120)
    assert src.alive(), src.output()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "wrist extension, medium force" in r.stdout and "ring rotation" in r.stdout
    rotation = ClassifierModel.load(out).rotation
    assert abs(rotation - 100.0 * 8 / 360) < 0.15, r.stdout


def test_emg_calibrate_sync_without_adapt_is_one_line_and_exit_2(tmp_path):
    from harness import executable
    r = subprocess.run([str(executable("emg-calibrate")), "--sync", "--out",
                        str(tmp_path / "m.json")], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--sync goes with --adapt" in r.stderr, r.stderr


@pytest.mark.slow
@pytest.mark.faults
def test_emg_calibrate_refuses_a_chance_level_calibration_unless_forced(
        graph, tmp_path, request):
    """A board whose signal ignores the cues (BrainFlow's synthetic board) calibrates a
    model at chance level: emg-calibrate says so, naming the accuracy and the confusion,
    and writes no model; with --force it writes it."""
    from emg_classifier.model import ClassifierModel
    from harness import executable, share
    request.node.user_properties.append(("tried", "emg-calibrate on a board that ignores "
                                         "the cues"))
    cfg = tmp_path / "protocol.yaml"
    cfg.write_text(yaml.safe_dump({**PROTOCOL,
                                   "forearm": {"channels": 8, "sample_rate": 250.0}}))
    bf = graph.start("emg_brainflow", params_files=[share("config", "emg_brainflow.yaml")],
                     params={"channels": list(range(1, 9))}, node_name="emg_brainflow")
    out = tmp_path / "model.json"
    for force in ([], ["--force"]):
        r = subprocess.run([str(executable("emg-calibrate")), "--config", str(cfg), "--out",
                            str(out), "--bag", str(tmp_path / f"session{len(force)}"),
                            *force], capture_output=True, text=True, timeout=180)
        assert bf.alive(), bf.output()
        assert "Traceback" not in r.stderr, r.stderr
        said = [line for line in r.stderr.splitlines() if "min_accuracy 80 %" in line]
        assert len(said) == 1 and "most confused:" in said[0], r.stdout + r.stderr
        if not force:
            assert r.returncode == 1 and "refused" in said[0] and not out.exists()
    assert r.returncode == 0 and ClassifierModel.load(out).evaluation["heldout"][
        "accuracy"] < 0.8
