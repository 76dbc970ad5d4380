"""The replay source: a recorded session, from a bag or a CSV/NPZ file, on the raw-EMG
contract, with nothing downstream changed."""
import array

import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message

from emg_classifier.dsp import StreamingFilter, plan_filters, sliding_windows
from emg_classifier.features import FeatureConfig, FeatureExtractor
from emg_hand_sim.forearm.synthesis import SyntheticForearm
from emg_hand_sim.forearm.recording import BagWriter, load_samples, recording_from_bag
from harness import Collector, share, spin_until, wait_matched


def synthetic_session(seconds=2.0):
    arm = SyntheticForearm()
    out, cues = [], []
    for k, (cls, lvl) in enumerate([("rest", 0.0), ("hand_open", 0.7), ("rest", 0.0)]):
        arm.set_intent(cls, lvl)
        cues.append((k * seconds / 3, cls, lvl))
        out.append(arm.generate(int(1000 * seconds / 3)))
    return np.vstack(out).astype(np.float32).astype(float), cues


def write_bag(path, x, cues, t0=50.0, flush_every=0):
    """A bag of the session; ``flush_every`` > 0: handed to the OS every that many chunks,
    as the recorder does at its flush period."""
    from myo_hand.msg import EmgRaw, UserIntent
    with BagWriter(path) as w:
        w.add_topic("/emg/raw", "myo_hand/msg/EmgRaw")
        w.add_topic("/emg/intent", "myo_hand/msg/UserIntent")
        for t, cls, lvl in cues:
            m = UserIntent()
            m.header.stamp.sec, m.header.stamp.nanosec = int(t0 + t), int(((t0 + t) % 1) * 1e9)
            m.intent, m.level = cls, lvl
            w.write("/emg/intent", int((t0 + t) * 1e9), serialize_message(m))
        for k in range(x.shape[0] // 20):
            m = EmgRaw()
            t = t0 + k * 0.02
            m.header.stamp.sec, m.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
            m.sample_rate, m.channel_names, m.num_samples, m.sequence = 1000.0, \
                [f"ch{i}" for i in range(8)], 20, k
            m.data = array.array("f", x[20 * k:20 * k + 20].astype(np.float32).tobytes())
            w.write("/emg/raw", int(t * 1e9), serialize_message(m))
            if flush_every and k % flush_every == flush_every - 1:
                w.flush()


def test_bag_round_trip_in_core(tmp_path):
    x, cues = synthetic_session(1.0)
    write_bag(tmp_path / "bag", x, cues)
    rec = recording_from_bag(tmp_path / "bag")
    n = (x.shape[0] // 20) * 20
    assert np.array_equal(rec.samples, x[:n]) and rec.sample_rate == 1000.0
    assert [c[1] for c in rec.labels] == ["rest", "hand_open", "rest"]
    assert rec.start_time == pytest.approx(50.0)


def test_csv_and_npz_loading(tmp_path):
    x = np.random.default_rng(0).standard_normal((100, 3))
    f = tmp_path / "s.csv"
    np.savetxt(f, x, delimiter=",", header="a,b,c", comments="")
    rec = load_samples(f, 500.0)
    assert rec.channel_names == ["a", "b", "c"] and np.allclose(rec.samples, x)
    with pytest.raises(ValueError, match="sample rate is not in the file"):
        load_samples(f)
    np.savez(tmp_path / "s.npz", samples=x, sample_rate=2000.0)
    rec = load_samples(tmp_path / "s.npz")
    assert rec.sample_rate == 2000.0 and rec.channel_names == ["ch0", "ch1", "ch2"]
    bad = tmp_path / "bad.csv"
    bad.write_text("1,2\n3,x\n")
    with pytest.raises(ValueError, match="not a numeric CSV"):
        load_samples(bad, 100.0)


def test_replayed_bag_is_the_recorded_stream(graph, ros_node, tmp_path):
    from myo_hand.msg import EmgRaw, UserIntent
    x, cues = synthetic_session(2.0)
    write_bag(tmp_path / "bag", x, cues)
    raws = Collector(ros_node, EmgRaw, "/emg/raw")
    intents = Collector(ros_node, UserIntent, "/emg/intent", QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    rep = graph.start("emg_replay", params={"source": str(tmp_path / "bag"), "rate": 2.0,
                                            "restamp": False}, node_name="emg_replay")
    spin_until(ros_node, lambda: not rep.alive(), 30, "the replay to finish")
    assert rep.popen.returncode == 0, rep.output()
    n = x.shape[0] // 20
    spin_until(ros_node, lambda: len(raws.msgs) >= n, 5, f"{n} chunks",
               detail=lambda: f"{len(raws.msgs)} received, "
                              f"first {raws.msgs[0].sequence if raws.msgs else None}")
    assert [m.sequence for m in raws.msgs] == list(range(n))
    got = np.vstack([np.asarray(m.data).reshape(20, 8) for m in raws.msgs])
    assert np.array_equal(got, x[:20 * n])
    assert raws.msgs[0].header.stamp.sec == 50          # stamps as recorded
    assert [m.intent for m in intents.msgs][-1] == "rest"


def test_csv_replay_through_features_node_equals_offline(graph, ros_node, tmp_path):
    from myo_hand.msg import EmgFeatures
    x, _ = synthetic_session(2.0)
    f = tmp_path / "session.csv"
    np.savetxt(f, x, delimiter=",", fmt="%.9e")
    xs = load_samples(f, 1000.0).samples.astype(np.float32).astype(float)
    feats = Collector(ros_node, EmgFeatures, "/emg/features")
    fe = graph.start("emg_features", params_files=[share("config", "emg_features.yaml")])
    wait_matched(ros_node, feats.sub, procs=[fe])
    rep = graph.start("emg_replay", params={"source": str(f), "sample_rate": 1000.0,
                                            "rate": 2.0}, node_name="emg_replay")
    spin_until(ros_node, lambda: not rep.alive(), 30, "the replay to finish", [fe])
    used = (xs.shape[0] // 20) * 20       # whole chunks only
    xs = xs[:used]
    inc = 25                              # config/emg_features.yaml: 25 ms at 1000 Hz
    n_expected = (used - 200) // inc + 1
    spin_until(ros_node, lambda: len(feats.msgs) >= n_expected, 10, "every window", [fe],
               detail=lambda: f"{len(feats.msgs)} of {n_expected}")
    y = StreamingFilter(plan_filters(1000.0).sos(), 8).process(xs)
    ref = FeatureExtractor(FeatureConfig(sample_rate=1000.0, increment=inc)).extract(
        sliding_windows(y, 200, inc))
    got = np.array([np.asarray(m.values).reshape(5, 8) for m in feats.msgs])
    assert got.shape == ref.shape
    assert np.allclose(got, ref, rtol=1e-9, atol=1e-15)


@pytest.mark.faults
def test_replay_without_source_fails_at_startup(graph):
    proc = graph.start("emg_replay")
    assert proc.wait_exit(20) == 2
    assert "parameter 'source' is required" in proc.output()


def _truncated_bag(tmp_path, flush_every=0):
    x, cues = synthetic_session(1.0)
    write_bag(tmp_path / "bag", x, cues, flush_every=flush_every)
    mcap = next((tmp_path / "bag").glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) // 2])          # a recording cut off half way
    return tmp_path / "bag", mcap


@pytest.mark.faults
def test_a_truncated_bag_is_a_recording_error_naming_it(tmp_path):
    from emg_hand_sim.forearm.recording import RecordingError, read_bag
    bag, mcap = _truncated_bag(tmp_path)
    with pytest.raises(RecordingError, match="not a readable rosbag2 bag"):
        read_bag(bag)
    with pytest.raises(RecordingError, match=str(bag)):
        recording_from_bag(bag)


@pytest.mark.faults
def test_replay_of_a_truncated_bag_is_one_line_and_exit_2(graph, tmp_path):
    bag, _ = _truncated_bag(tmp_path)
    proc = graph.start("emg_replay", params={"source": str(bag)}, node_name="emg_replay")
    assert proc.wait_exit(20) == 2
    out = proc.output()
    assert "Traceback" not in out, out
    ours = [line for line in out.splitlines() if "[myo_hand]" in line]
    assert len(ours) == 1 and "not a readable rosbag2 bag" in ours[0] and str(bag) in ours[0]


@pytest.mark.faults
def test_training_on_a_truncated_bag_is_one_line_and_exit_2(tmp_path):
    import subprocess
    from harness import executable
    bag, _ = _truncated_bag(tmp_path)
    r = subprocess.run([str(executable("emg-train")), "bag", str(bag), "--out",
                        str(tmp_path / "m.json")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert r.stderr.strip().count("\n") == 0 and "not a readable rosbag2 bag" in r.stderr, \
        r.stderr


@pytest.mark.faults
def test_replay_with_recover_publishes_what_a_truncated_bag_holds(graph, ros_node, tmp_path):
    from myo_hand.msg import EmgRaw
    from emg_hand_sim.forearm.bag_recovery import iter_readable
    bag, _ = _truncated_bag(tmp_path, flush_every=5)
    readable = [m for m in iter_readable(bag, {"/emg/raw"})]
    assert 5 <= len(readable) < 50           # the first half's complete chunks of 50
    raws = Collector(ros_node, EmgRaw, "/emg/raw")
    rep = graph.start("emg_replay", params={"source": str(bag), "recover": True,
                                            "rate": 2.0}, node_name="emg_replay")
    spin_until(ros_node, lambda: not rep.alive(), 30, "the replay to finish")
    assert rep.popen.returncode == 0, rep.output()
    spin_until(ros_node, lambda: len(raws.msgs) >= len(readable), 5, "the readable chunks")
    assert [m.sequence for m in raws.msgs] == list(range(len(readable)))
