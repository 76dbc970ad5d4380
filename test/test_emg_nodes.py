"""emg_source and emg_features as separate processes from their installed executables."""
import array
import time

import numpy as np
import pytest
import yaml
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from harness import Collector, share, spin_until, wait_matched


def scenario_file(tmp_path, steps):
    f = tmp_path / "scenario.yaml"
    f.write_text(yaml.safe_dump({"name": "test", "steps": steps}))
    return f


def test_features_follow_a_scripted_intent(graph, ros_node, tmp_path):
    from myo_hand.msg import EmgFeatures, EmgRaw, UserIntent
    scen = scenario_file(tmp_path, [
        {"intent": "rest", "level": 0.0, "duration": 1.0},
        # 1.013 s: not a whole number of 25 ms chunks (nor of 25 ms window increments).
        {"intent": "hand_close", "level": 0.8, "duration": 1.013},
        {"intent": "rest", "level": 0.0, "duration": 1.0},
    ])
    feats = Collector(ros_node, EmgFeatures, "/emg/features")
    raws = Collector(ros_node, EmgRaw, "/emg/raw")
    intents = Collector(ros_node, UserIntent, "/emg/intent", QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    fe = graph.start("emg_features", params_files=[share("config", "emg_features.yaml")])
    wait_matched(ros_node, feats.sub, procs=[fe])
    src = graph.start("emg_source", params_files=[share("config", "emg_source.yaml")],
                      params={"scenario_file": str(scen), "exit_when_done": True,
                              "wait_for_subscribers": 2},   # emg_features and this test
                      node_name="emg_source")
    spin_until(ros_node, lambda: not src.alive() and len(feats.msgs) > 0, 30,
               "the scenario to finish", procs=[fe])
    assert src.popen.returncode == 0, src.output()
    # Every window of the chunks published reaches us: the last window ends with the last
    # sample of the last chunk, or less than one increment before it. (The features node
    # may have matched the source after its first chunks: discovery here takes up to ~3 s.)

    def last_sample():
        r = raws.msgs[-1]
        return r.header.stamp.sec + r.header.stamp.nanosec * 1e-9 + (r.num_samples - 1) / 1000

    def last_end():
        h = feats.msgs[-1].header.stamp
        return h.sec + h.nanosec * 1e-9
    spin_until(ros_node, lambda: feats.msgs and last_end() > last_sample() - 0.025 - 1e-6, 10,
               "the last feature window", [fe],
               detail=lambda: f"last window ends {last_end():.3f}, "
                              f"last sample {last_sample():.3f}")
    m0 = feats.msgs[0]
    assert list(m0.feature_names) == ["MAV", "ZC", "SSC", "WL", "RMS"]
    assert list(m0.channel_names) == [f"ch{i}" for i in range(8)]
    assert m0.window_length == pytest.approx(0.2) and m0.window_increment == pytest.approx(0.025)
    # One features message per increment of the EMG published, none lost once we listen.
    # The 3.013 s scenario alone gives (3.013 - 0.2) // 0.025 + 1 = 113 windows, one fewer
    # when the windows' grid (the source's samples from its first chunk) starts the first
    # one later.
    n = len(feats.msgs)
    assert n >= 112, n
    idx = [m.window_index for m in feats.msgs]
    assert idx == list(range(idx[0], idx[0] + n))
    # On the grid: every window starts a whole number of increments after the source's
    # first sample (raw chunk 0: its stamp minus sequence x num_samples samples).
    r = raws.msgs[0]
    t0 = r.header.stamp.sec + r.header.stamp.nanosec * 1e-9 - r.sequence * r.num_samples / 1000
    first = feats.msgs[0].window_start
    k = (first.sec + first.nanosec * 1e-9 - t0) / 0.025
    assert abs(k - round(k)) < 1e-3, k
    # Stamps: the end of each window, 25 ms apart, and window_start 0.2 s - 1 sample before.
    ends = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in feats.msgs])
    starts = np.array([m.window_start.sec + m.window_start.nanosec * 1e-9 for m in feats.msgs])
    assert np.allclose(np.diff(ends), 0.025, atol=1e-6)
    assert np.allclose(ends - starts, 0.199, atol=1e-6)
    # The intent cue marks when hand_close began; MAV rises there on the flexor channels.
    cue = [i for i in intents.msgs if i.intent == "hand_close"]
    assert cue, [i.intent for i in intents.msgs]
    t_close = cue[0].header.stamp.sec + cue[0].header.stamp.nanosec * 1e-9
    mav = np.array([np.asarray(m.values).reshape(5, 8)[0] for m in feats.msgs])
    rest = mav[ends < t_close - 0.05].mean(axis=0)
    close = mav[(ends > t_close + 0.3) & (ends < t_close + 0.95)].mean(axis=0)
    assert close.max() > 5 * rest.max(), (rest, close)
    # The intent changes on the sample the scenario names, not at the next chunk: the cues
    # are 1.013 s apart (a chunked cue would be 1.0 or 1.025 s), each on a sample.
    stamps = [i.header.stamp.sec + i.header.stamp.nanosec * 1e-9 for i in intents.msgs]
    names = [i.intent for i in intents.msgs]
    assert names[-2:] == ["hand_close", "rest"], names
    assert stamps[-1] - stamps[-2] == pytest.approx(1.013, abs=1e-6)
    k = (t_close - t0) * 1000.0
    assert abs(k - round(k)) < 1e-3, k
    # The first raw chunk is stamped with the time of its first sample; chunks are 25 ms.
    r = raws.msgs[0]
    assert r.num_samples == 25 and r.sample_rate == 1000.0 and len(r.data) == 200


@pytest.mark.faults
def test_bad_parameter_fails_at_startup_naming_it(graph):
    proc = graph.start("emg_features", params={"window_length": -1.0}, node_name="emg_features")
    code = proc.wait_exit(20)
    assert code == 2
    out = proc.output()
    assert "window_length" in out and "0.01" in out and "2" in out, out


@pytest.mark.faults
def test_bad_scenario_fails_at_startup(graph, tmp_path):
    scen = scenario_file(tmp_path, [{"intent": "jump", "level": 0.5, "duration": 1.0}])
    proc = graph.start("emg_source", params={"scenario_file": str(scen)}, node_name="emg_source")
    assert proc.wait_exit(20) == 2
    assert "unknown intent 'jump'" in proc.output()


@pytest.mark.faults
def test_features_node_rejects_bad_chunks_and_keeps_running(graph, ros_node):
    from myo_hand.msg import EmgFeatures, EmgRaw
    from emg_classifier.pipeline import FeaturePipeline, PipelineConfig
    feats = Collector(ros_node, EmgFeatures, "/emg/features")
    qos = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
    pub = ros_node.create_publisher(EmgRaw, "/emg/raw", qos)
    fe = graph.start("emg_features", params_files=[share("config", "emg_features.yaml")])
    wait_matched(ros_node, feats.sub, procs=[fe])
    spin_until(ros_node, lambda: pub.get_subscription_count() >= 1, 20, "emg_features", [fe])
    rng = np.random.default_rng(5)
    names = [f"ch{i}" for i in range(8)]
    good = [rng.standard_normal((20, 8)) * 1e-4 for _ in range(40)]

    def chunk(seq, t, n_ch=8, fs=1000.0, data=None, n=20, chans=None):
        m = EmgRaw()
        m.header.stamp.sec, m.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
        m.sample_rate, m.num_samples, m.sequence = fs, n, seq
        m.channel_names = chans if chans is not None else names[:n_ch]
        m.data = array.array("f", np.asarray(data, np.float32).tobytes())
        return m

    t0 = 100.0

    def bad(k):
        """The malformed chunks sent after good chunk k (each in the place of chunk k+1)."""
        t, d = t0 + 0.02 * (k + 1), good[0].ravel()
        return [chunk(k + 1, t, n_ch=7, data=d[:140]),                          # channels
                chunk(k + 1, t, chans=[f"emg{i}" for i in range(8)], data=d),     # names
                chunk(k + 1, t, data=np.full(160, np.nan)),                       # NaN
                chunk(k + 1, t, data=np.r_[np.inf, np.zeros(159)]),               # Inf
                chunk(k + 1, t, data=np.r_[-np.inf, np.zeros(159)]),
                chunk(k + 1, t, fs=2000.0, data=d),                               # rate
                chunk(k + 1, t0 - 1.0, data=d),                                   # back
                chunk(k + 1, t + 1e6, data=d),                                    # ahead
                chunk(2 ** 63, t, data=d),                                        # sequence
                chunk(k + 1, t, data=np.zeros(150)),                              # size
                chunk(k + 1, t, data=[], n=0),                                    # empty
                chunk(k + 1, t, data=np.zeros(10 ** 6), n=20)]                    # 10^6
    n_bad = 0
    for k in range(40):
        pub.publish(chunk(k, t0 + 0.02 * k, data=good[k]))
        if 5 <= k < 5 + len(bad(0)):       # one malformed chunk after each good one
            pub.publish(bad(k)[k - 5])
            n_bad += 1
    # Every good chunk counts, as if the bad ones had never come: the windows are the
    # offline pipeline's on the good chunks alone, none flagged, the node alive.
    params = yaml.safe_load(open(share("config", "emg_features.yaml")))["emg_features"][
        "ros__parameters"]
    ref = FeaturePipeline(PipelineConfig(**{k: v for k, v in params.items()
                                            if k in PipelineConfig.__dataclass_fields__}))
    expected = [w for k in range(40) for w in ref.process(
        1000.0, tuple(names), 20, np.float32(good[k]).ravel().astype(float),
        t0 + 0.02 * k, k)]
    spin_until(ros_node, lambda: len(feats.msgs) >= len(expected), 15,
               f"{len(expected)} feature windows", [fe])
    assert len(feats.msgs) == len(expected) and fe.alive()
    assert [m.flags for m in feats.msgs] == [w.flags for w in expected]     # no gap
    for got, want in zip(feats.msgs, expected):
        assert np.allclose(np.asarray(got.values), want.values.ravel(), rtol=1e-5,
                           atol=1e-12), got.window_index
    fe.stop()
    log = fe.output()
    # One warning per kind of fault (rate-limited): the rest only counted.
    for text in ("7 channels", "NaN or infinite", "sample_rate changed", "goes back", "jumps",
                 "150 values"):
        assert text in log, (text, [ln for ln in log.splitlines() if "reject" in ln])
    assert f"received {40 + n_bad} raw chunks" in log and f"rejected {n_bad} chunks" in log, log


def test_source_on_simulated_time_sends_each_chunk_as_it_ends(graph, ros_node):
    """With use_sim_time, a chunk goes out at the first /clock step at or after its last
    sample, not up to a chunk later: the source's timer had started counting at time 0,
    before the clock, so its ticks fell anywhere within a chunk of the samples' grid. The
    clock here starts 10 ms off that grid (100.010 s) and steps 5 ms at half real time."""
    import rclpy
    from myo_hand.msg import EmgRaw
    from rosgraph_msgs.msg import Clock
    clock_pub = ros_node.create_publisher(Clock, "/clock", QoSProfile(depth=10))
    arrived = []          # (the clock when the chunk arrived, the chunk's end)
    now = [100.010]

    def on_raw(m):
        arrived.append((now[0], m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
                        + m.num_samples / m.sample_rate))
    ros_node.create_subscription(EmgRaw, "/emg/raw", on_raw,
                                 QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE))
    src = graph.start("emg_source", params_files=[share("config", "emg_source.yaml")],
                      params={"use_sim_time": True, "intent_source": "topic"},
                      node_name="emg_source")
    spin_until(ros_node, lambda: clock_pub.get_subscription_count() >= 1, 20,
               "emg_source on /clock", [src])

    def publish_clock():
        c = Clock()
        c.clock.sec, c.clock.nanosec = int(now[0]), int(round((now[0] % 1) * 1e9))
        clock_pub.publish(c)

    t_end = time.monotonic() + 20
    while len(arrived) < 60 and time.monotonic() < t_end:
        publish_clock()
        deadline = time.monotonic() + 0.01
        while time.monotonic() < deadline:
            rclpy.spin_once(ros_node, timeout_sec=0.002)
        now[0] += 0.005
    assert len(arrived) >= 60, (len(arrived), src.output())
    late = np.array([c - e for c, e in arrived[10:]])
    # Sent at the chunk's end: at the clock step of its last sample (0), or the next one if
    # the source or this test was slow; never later than three 5 ms steps (a timer that
    # counted from before the clock sent every chunk 20 ms late).
    assert np.percentile(late, 95) <= 0.005 + 1e-6, late
    assert np.all(late <= 0.015 + 1e-6) and np.all(late > -1e-6), late


@pytest.mark.parametrize("node", ["emg_source", "emg_features", "emg_replay", "bag_recorder",
                                  "emg_classifier", "hand_sim", "grasp_controller"])
@pytest.mark.faults
def test_a_parameter_file_that_is_not_yaml_is_one_line_and_exit_2(graph, tmp_path, node):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"{node}:\n  ros__parameters:\n    rate: [1, 2\n")
    proc = graph.start(node, params_files=[bad])
    assert proc.wait_exit(20) == 2
    out = proc.output()
    assert "Traceback" not in out, out
    said = [line for line in out.splitlines() if line.startswith("[")]
    assert len(said) == 1 and "[myo_hand]" in said[0] and str(bad) in said[0], out
    assert "is not YAML" in said[0] and "at line" in said[0], said


@pytest.mark.faults
def test_source_rejects_bad_intent_commands_and_takes_the_next_good_one(graph, ros_node):
    from myo_hand.msg import UserIntent
    from emg_hand_sim.common import qos
    cues = Collector(ros_node, UserIntent, "/emg/intent", qos.CUES)
    pub = ros_node.create_publisher(UserIntent, "/emg/intent_command", qos.INTENT_COMMAND)
    src = graph.start("emg_source", params_files=[share("config", "emg_source.yaml")],
                      params={"intent_source": "topic", "wait_for_subscribers": 0,
                              "wait_for_topics": [""]})
    wait_matched(ros_node, cues.sub, procs=[src])
    spin_until(ros_node, lambda: pub.get_subscription_count() >= 1, 20, "emg_source", [src])
    bad = [("pinch", 0.5), ("", 0.5), ("x" * 100000, 0.5), ("hand_open", float("nan")),
           ("hand_open", float("inf")), ("hand_open", 1e308), ("hand_open", -0.1),
           ("hand_open", 1.5)]
    for k, (intent, level) in enumerate(bad):
        pub.publish(UserIntent(intent=intent, level=level))
        good = ("hand_close", 0.4 + 0.05 * k) if k % 2 == 0 else ("rest", 0.0)
        pub.publish(UserIntent(intent=good[0], level=good[1]))
        spin_until(ros_node, lambda: cues.msgs and (cues.msgs[-1].intent, cues.msgs[-1].level)
                   == good, 5, f"the good command after bad #{k}", [src])
    # No cue but the good ones: the bad ones changed nothing.
    assert all(m.intent in ("rest", "hand_close") and 0.0 <= m.level <= 1.0 for m in cues.msgs)
    assert src.alive()
    src.stop()
    out = src.output()
    assert "unknown intent 'pinch'" in out and "outside [0, 1]" in out, out
