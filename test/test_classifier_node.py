"""emg_source -> emg_features -> emg_classifier as separate installed processes: the
sensing vector follows a scripted intent; bad features are rejected."""
import time

import pytest
import numpy as np
import yaml
from rclpy.qos import QoSProfile, ReliabilityPolicy

from emg_hand_sim.common import qos
from emg_hand_sim.common.discovery import linked
from emg_hand_sim.common.stamps import sec_to_stamp
from harness import Collector, share, spin_until, wait_linked, wait_matched


def stamp(h):
    return h.stamp.sec + h.stamp.nanosec * 1e-9


#: [s] From a cue to the first decision of its motion, on the EMG's clock, from rest: the
#: window (200 ms) must hold enough of the contraction (47-97 ms measured here; 72.5 ms
#: median, 91 ms max in the latency benchmark), within the 125 ms of Farrell and Weir.
DECISION_DELAY = 0.125
#: [s] The same from another motion: the window must be the new motion's more than the
#: old one's, whose muscles relax meanwhile (122-248 ms measured here).
SWITCH_DELAY = 0.3


def test_sensing_vector_follows_scripted_intent(graph, ros_node, tmp_path):
    from myo_hand.msg import SensingVector, UserIntent
    steps = [("rest", 0.0, 1.0), ("select_tripod", 0.6, 1.0), ("rest", 0.0, 1.0),
             ("hand_close", 0.3, 1.2), ("hand_close", 0.7, 1.2), ("rest", 0.0, 1.0),
             ("hand_open", 0.6, 1.2), ("wrist_pronation", 0.6, 1.2),
             ("wrist_extension", 0.6, 1.2), ("rest", 0.0, 1.0)]
    scen = tmp_path / "s.yaml"
    scen.write_text(yaml.safe_dump({"name": "t", "steps": [
        {"intent": i, "level": l, "duration": d} for i, l, d in steps]}))
    svs = Collector(ros_node, SensingVector, "/sensing_vector")
    cues = Collector(ros_node, UserIntent, "/emg/intent", qos.CUES)
    cl = graph.start("emg_classifier", params_files=[share("config", "emg_classifier.yaml")])
    fe = graph.start("emg_features", params_files=[share("config", "emg_features.yaml")])
    wait_matched(ros_node, svs.sub, procs=[cl])
    # The classifier takes the features node's output (its own side of that link, which
    # the source's view of the graph does not show) before the scenario starts.
    wait_linked(ros_node, cl, linked("emg_classifier"), procs=[cl, fe])
    src = graph.start("emg_source", params_files=[share("config", "emg_source.yaml")],
                      params={"scenario_file": str(scen), "exit_when_done": True,
                              "wait_for_topics": ["/emg/features:1"]}, node_name="emg_source")
    spin_until(ros_node, lambda: not src.alive(), 60, "the scenario", [cl, fe])
    spin_until(ros_node, lambda: len(cues.msgs) == len(steps), 10, "every step's cue", [cl, fe])
    assert [(m.intent, m.level) for m in cues.msgs] == [(i, lv) for i, lv, _ in steps]
    # The timeline is the cues' own: each step from its cue's stamp (the EMG's clock, on
    # which the windows are stamped too) to the next.
    bounds = [stamp(m.header) for m in cues.msgs]
    bounds.append(bounds[-1] + steps[-1][2])
    spin_until(ros_node, lambda: svs.msgs and stamp(svs.msgs[-1].header) > bounds[-1] - 0.1,
               10, "sensing vectors of the whole scenario", [cl, fe])
    t = np.array([stamp(m.header) for m in svs.msgs])
    # Each motion's first decision comes within DECISION_DELAY (from rest) or SWITCH_DELAY
    # (from another motion) of its cue, none before it.
    for k, (intent, _, _) in enumerate(steps):
        if intent == "rest" or (k and steps[k - 1][0] == intent):
            continue
        first = next(tt for m, tt in zip(svs.msgs, t) if tt >= bounds[k] - 0.2
                     and m.decision == intent)
        bound = DECISION_DELAY if steps[k - 1][0] == "rest" else SWITCH_DELAY
        assert bounds[k] < first <= bounds[k] + bound, (intent, first - bounds[k])
    dec = [m.decision for m in svs.msgs]
    first_sel = next(i for i, d in enumerate(dec) if d == "select_tripod")

    def during(k, margin=0.45):
        return [m for m, tt in zip(svs.msgs, t) if bounds[k] + margin < tt < bounds[k + 1]]

    # The grasp changes after grasp_confirm (8: 200 ms of windows) agreeing decisions,
    # then persists, also through passing misclassifications between motions.
    n = yaml.safe_load(open(share("config", "emg_classifier.yaml")))[
        "emg_classifier"]["ros__parameters"]["grasp_confirm"]
    assert n == 8
    assert [m.grasp for m in svs.msgs[first_sel:first_sel + n]] == [""] * (n - 1) + ["tripod"]
    assert all(m.grasp == "tripod" for m in svs.msgs[first_sel + n - 1:])
    close_lo = np.median([m.hand for m in during(3)])
    close_hi = np.median([m.hand for m in during(4)])
    assert 0.15 < close_lo < 0.45 and 0.55 < close_hi <= 1.0, (close_lo, close_hi)
    assert np.median([m.hand for m in during(6)]) < -0.4
    assert np.median([m.wrist_rotation for m in during(7)]) > 0.4
    assert np.median([m.wrist_flexion for m in during(8)]) < -0.4
    rest = during(5, margin=0.6)      # window 0.2 s + deactivation + vote after the cue
    assert rest and np.mean([m.hand == 0 and m.wrist_rotation == 0 for m in rest]) > 0.9
    conf = np.array([m.confidence for m in svs.msgs])
    assert np.all((conf >= 0) & (conf <= 1)) and np.median(conf) > 0.9


def quiet(ros_node, procs, seconds=1.0):
    """Spin for ``seconds`` (what is still on its way arrives), the processes alive."""
    t0 = time.monotonic()
    spin_until(ros_node, lambda: time.monotonic() > t0 + seconds, seconds + 2, "quiet", procs)


def start_classifier(graph, ros_node):
    """The installed classifier with its default model, linked to this test's features
    publisher and sensing-vector collector: (model, collector, publisher, process)."""
    from myo_hand.msg import EmgFeatures, SensingVector
    from emg_classifier.model import ClassifierModel
    m = ClassifierModel.load(share("config", "default_model.json"))
    svs = Collector(ros_node, SensingVector, "/sensing_vector")
    pub = ros_node.create_publisher(EmgFeatures, "/emg/features",
                                    QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    cl = graph.start("emg_classifier", params_files=[share("config", "emg_classifier.yaml")])
    wait_matched(ros_node, svs.sub, procs=[cl])
    spin_until(ros_node, lambda: pub.get_subscription_count() >= 1, 20, "classifier", [cl])
    return m, svs, pub, cl


@pytest.mark.faults
def test_classifier_rejects_bad_features_and_keeps_running(graph, ros_node):
    from myo_hand.msg import EmgFeatures
    from emg_classifier.sensing import SensingVectorBuilder
    m, svs, pub, cl = start_classifier(graph, ros_node)
    rng = np.random.default_rng(4)
    base = np.array([1e-5] * 8 + [60.0] * 8 + [80.0] * 8 + [1e-4] * 8 + [1.2e-5] * 8)

    t0 = time.time()            # the classifier's clock: wall time

    def feat(k, values, names=None, channels=None, age=None):
        f = EmgFeatures(window_length=0.2, window_increment=0.025, sample_rate=1000.0,
                        window_index=k)
        # Stamped k ms after t0, to match decisions; or ``age`` [s] before now.
        f.header.stamp = sec_to_stamp(t0 + k * 1e-3 if age is None else time.time() - age,
                                      type(f.header.stamp))
        f.channel_names = channels or m.channel_names
        f.feature_names = names or m.feature_names
        f.values = list(values)
        return f

    good = [base * rng.uniform(0.5, 2.0, base.size) for _ in range(12)]
    nan, neg = base.copy(), base.copy()
    nan[3], neg[0] = np.nan, -1e-5
    bad = [nan, np.r_[np.inf, base[1:]], base[:-1], [], np.zeros(10 ** 6), neg,
           dict(names=["MAV", "ZC", "SSC", "WL", "VAR"]),
           dict(channels=[f"emg{i}" for i in range(8)])]
    # Between the good ones: each malformed message; then features of 1e308, taken (a
    # decision marked rejected), and two not taken: a stalled backlog's window (3 s old)
    # and one stamped on another clock (simulated time, a wall-clock classifier).
    sent = []                                     # (stamp sec, published, rejected)
    for k, values in enumerate(good):
        pub.publish(feat(k, values))
        sent.append((100 + k, True, None))
        if k < len(bad):
            b = bad[k]
            pub.publish(feat(50 + k, base, **b) if isinstance(b, dict) else feat(50 + k, b))
    pub.publish(feat(70, np.full(base.size, 1e308)))
    pub.publish(feat(71, good[0], age=3.0))
    pub.publish(feat(72, good[0], age=time.time() - 1.0))
    ref = SensingVectorBuilder(m, 1, 0.6, "", 8)
    want = [ref.update(np.asarray(v).reshape(len(m.feature_names), -1)) for v in good]
    spin_until(ros_node, lambda: len(svs.msgs) >= len(good) + 1, 10, "the sensing vectors",
               [cl])
    quiet(ros_node, [cl])
    assert cl.alive()
    assert [round((stamp(v.header) - t0) * 1e3) for v in svs.msgs] == list(range(12)) + [70]
    # The good messages' decisions are those of the good messages alone.
    assert [(v.decision, v.rejected) for v in svs.msgs[:12]] == \
        [(w.decision, w.rejected) for w in want]
    assert svs.msgs[12].rejected and svs.msgs[12].confidence == 0.0
    cl.stop()
    log = cl.output()
    for said in ("NaN or infinite", "39 values, expected 40", "'VAR'", "negative values",
                 "old by its EMG", "use_sim_time"):
        assert said in log, (said, log)
    assert "rejected features message 50" in log, log


def _mismatched(k=0):
    from myo_hand.msg import EmgFeatures
    f = EmgFeatures(window_length=0.2, window_increment=0.025, sample_rate=2000.0,
                    window_index=k)
    f.channel_names = [f"ch{i}" for i in range(8)]
    f.feature_names = ["MAV", "ZC", "SSC", "WL", "RMS"]
    f.values = [1.0] * 40
    return f


@pytest.mark.faults
def test_a_stream_that_never_matches_the_model_stops_the_node(graph, ros_node):
    from myo_hand.msg import EmgFeatures
    pub = ros_node.create_publisher(EmgFeatures, "/emg/features",
                                    QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    cl = graph.start("emg_classifier", params_files=[share("config", "emg_classifier.yaml")],
                     params={"mismatch_stop": 5}, node_name="emg_classifier")
    spin_until(ros_node, lambda: pub.get_subscription_count() >= 1, 20, "classifier", [cl])
    for k in range(4):
        pub.publish(_mismatched(k))
    time.sleep(1.0)
    assert cl.alive(), cl.output()          # four in a row are rejected, not fatal
    pub.publish(_mismatched(4))
    assert cl.wait_exit(20) == 2
    out = cl.output()
    assert "sample rate 2000 != model's 1000" in out and "5 messages in a row" in out, out


@pytest.mark.faults
def test_one_stray_first_message_is_rejected_and_the_stream_goes_on(graph, ros_node):
    from myo_hand.msg import EmgFeatures
    m, svs, pub, cl = start_classifier(graph, ros_node)
    pub.publish(_mismatched(0))
    t0 = time.time()
    for k in range(1, 4):
        f = EmgFeatures(window_length=0.2, window_increment=0.025, sample_rate=1000.0,
                        window_index=k, channel_names=m.channel_names,
                        feature_names=m.feature_names, values=[1e-5] * 40)
        f.header.stamp = sec_to_stamp(t0 + k * 1e-3, type(f.header.stamp))
        pub.publish(f)
    spin_until(ros_node, lambda: len(svs.msgs) >= 3, 10, "three sensing vectors", [cl])
    quiet(ros_node, [cl])
    assert cl.alive() and [round((stamp(m.header) - t0) * 1e3) for m in svs.msgs] == [1, 2, 3]
    assert "rejected features message 0" in cl.output()


@pytest.mark.faults
def test_corrupt_model_file_fails_at_startup(graph, tmp_path):
    bad = tmp_path / "m.json"
    bad.write_text(share("config", "default_model.json").read_text()[:500])
    cl = graph.start("emg_classifier", params={"model_file": str(bad)}, node_name="emg_classifier")
    assert cl.wait_exit(20) == 2
    out = cl.output()
    assert "model_file" in out and "corrupt or truncated" in out and "Traceback" not in out


@pytest.mark.faults
def test_an_adapted_models_rotation_is_said_and_one_outside_the_ring_stops_the_node(
        graph, tmp_path):
    """A model adapted to a turned ring (emg-train adapt) is taken, its rotation said at
    start-up; one whose rotation lies outside the ring stops the node with exit code 2."""
    import dataclasses
    from emg_classifier.model import ClassifierModel
    model = ClassifierModel.load(share("config", "default_model.json"))
    turned, outside = tmp_path / "turned.json", tmp_path / "outside.json"
    dataclasses.replace(model, rotation=2.5).save(turned)
    dataclasses.replace(model, rotation=8.0).save(outside)     # 8 channels: [0, 8)
    cl = graph.start("emg_classifier", params={"model_file": str(turned)},
                     node_name="emg_classifier")
    end = time.monotonic() + 30
    while "ring rotated by 2.50 electrode spacings" not in cl.output():
        assert cl.alive() and time.monotonic() < end, cl.output()
        time.sleep(0.1)
    cl.stop()
    bad = graph.start("emg_classifier", params={"model_file": str(outside)},
                      node_name="emg_classifier")
    assert bad.wait_exit(20) == 2
    out = bad.output()
    assert "model_file" in out and "ring rotation 8.0 outside [0, 8)" in out, out
    assert "Traceback" not in out
