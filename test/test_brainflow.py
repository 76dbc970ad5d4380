"""The BrainFlow board stream (emg_hand_sim.devices.brainflow_board) without hardware:
BrainFlow's synthetic board, its playback of a file BrainFlow wrote, and a scripted board
for the faults a real one has (lost packages, garbage, silence). Only boards that need no
network."""
import time

import numpy as np
import pytest

from emg_hand_sim.devices.brainflow_board import (DRIFT_SPAN, MICROVOLT, PLAYBACK_FILE_BOARD,
                                                  RESYNC, SYNTHETIC_BOARD, BoardConnection,
                                                  BoardFault, BoardReader, BoardSpec,
                                                  Chunker, Samples)


def stream(connection, seconds, chunk_samples=6):
    """Open, read for ``seconds`` (every 20 ms), close: the chunks and the samples."""
    reader = BoardReader(connection)
    chunker = Chunker(connection.sample_rate, chunk_samples)
    connection.open()
    chunks, reads = [], []
    try:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            time.sleep(0.02)
            s = reader.read()
            reads.append(s)
            chunks += chunker.add(s, 0.0)
    finally:
        connection.close()
    return chunks, reads


def test_the_synthetic_board_streams_its_emg_channels_in_volts_on_a_sample_clock():
    from brainflow.board_shim import BoardShim
    c = BoardConnection(BoardSpec(SYNTHETIC_BOARD))
    assert c.channels == BoardShim.get_emg_channels(SYNTHETIC_BOARD)
    assert c.sample_rate == 250.0
    chunks, reads = stream(c, 1.5)
    assert sum(r.lost for r in reads) == 0 and sum(r.rejected for r in reads) == 0
    assert len(chunks) > 30
    stamps = np.array([s for s, _, _ in chunks])
    # Each chunk starts where the last ended, on the sample clock (not on arrival), to the
    # resolution of a float at Unix time (0.24 us).
    k = np.arange(len(stamps))
    assert np.abs(stamps - stamps[0] - k * 6 / 250.0).max() < 1e-6
    assert stamps[0] == pytest.approx(reads[0].first_time, abs=1e-6)
    assert [q for _, q, _ in chunks] == list(range(len(chunks)))
    data = np.vstack([rows for _, _, rows in chunks])
    assert data.shape[1] == len(c.channels)
    # BrainFlow gives microvolts (its synthetic EMG peaks near 1000 uV): volts now, under
    # the 10 mV no surface EMG reaches (in microvolts the peak would be hundreds).
    assert 1e-6 < np.abs(data).max() < 1e-2
    # The chunks hold the samples read, in order.
    read = np.vstack([r.data for r in reads])
    assert np.array_equal(data, read[:len(data)])


def test_a_playback_board_gives_back_the_file_brainflow_wrote_sample_for_sample(tmp_path):
    from brainflow.board_shim import BoardShim, BrainFlowInputParams
    from brainflow.data_filter import DataFilter
    shim = BoardShim(SYNTHETIC_BOARD, BrainFlowInputParams())
    shim.prepare_session()
    shim.start_stream()
    time.sleep(1.0)
    recorded = shim.get_board_data()
    shim.stop_stream()
    shim.release_session()
    path = tmp_path / "session.csv"
    DataFilter.write_file(recorded, str(path), "w")
    on_file = DataFilter.read_file(str(path))
    c = BoardConnection(BoardSpec(PLAYBACK_FILE_BOARD,
                                  {"file": str(path), "master_board": SYNTHETIC_BOARD}))
    assert c.sample_rate == 250.0 and c.channels == BoardShim.get_emg_channels(SYNTHETIC_BOARD)
    _, reads = stream(c, 1.6)
    played = np.vstack([r.data for r in reads if len(r.data)])
    expected = on_file[c.channels].T * MICROVOLT
    assert len(played) == len(expected) > 200
    assert np.array_equal(played, expected)


class ScriptedConnection:
    """A board that gives what the test scripted: rows 0 (package counter), 1-2 (EMG), 3
    (timestamp)."""

    sample_rate = 100.0
    channels = [1, 2]
    timestamp_row = 3
    counter_row = 0

    def __init__(self, reads):
        self.reads = list(reads)

    def read(self):
        if not self.reads:
            raise BoardFault("no more")
        return self.reads.pop(0)


def board_rows(counters, t0=1000.0, rate=100.0, value=1.0):
    n = len(counters)
    return np.vstack([np.asarray(counters, float), np.full(n, value), np.full(n, -value),
                      t0 + np.arange(n) / rate])


def test_lost_packages_make_the_next_chunk_start_later():
    # 0..9, then 13.. (3 lost), then across the counter's wrap at 256 with 2 lost.
    reads = [board_rows(range(10)), board_rows(range(13, 20)),
             board_rows([254, 255, 2, 3])]
    reader = BoardReader(ScriptedConnection(reads))
    chunker = Chunker(100.0, 4)
    chunks, lost = [], []
    for _ in reads:
        s = reader.read()
        lost.append(s.lost)
        chunks += chunker.add(s, 0.5)
    assert lost == [0, 3, 234 + 2]
    starts = [round((stamp - 1000.5) * 100) for stamp, _, _ in chunks]
    sizes = [len(rows) for _, _, rows in chunks]
    # Full chunks of 4 samples; before a gap what is pending goes out shorter; after it
    # the sample clock has moved on by the samples lost.
    assert starts[:3] == [0, 4, 8] and sizes[:3] == [4, 4, 2]
    assert starts[3] == 13
    assert [q for _, q, _ in chunks] == list(range(len(chunks)))
    assert np.all(np.vstack([r for _, _, r in chunks]) == [MICROVOLT, -MICROVOLT])


def test_a_repeated_package_is_not_a_loss():
    reader = BoardReader(ScriptedConnection([board_rows([5, 6, 6, 7])]))
    assert reader.read().lost == 0


def test_garbage_samples_are_rejected_and_the_rest_kept():
    rows = board_rows(range(8))
    rows[1, 2] = np.nan
    rows[2, 5] = np.inf
    s = BoardReader(ScriptedConnection([rows])).read()
    assert s.rejected == 2 and len(s.data) == 6 and np.isfinite(s.data).all()
    # The package counter says the two were lost: the chunks after them start later.
    assert s.lost == 2


def test_a_read_without_the_boards_rows_is_a_fault():
    with pytest.raises(BoardFault, match="rows"):
        BoardReader(ScriptedConnection([np.zeros((2, 5))])).read()


def test_a_board_that_does_not_open_is_a_fault():
    # A playback board with no file: BrainFlow refuses to prepare its session.
    c = BoardConnection(BoardSpec(PLAYBACK_FILE_BOARD, {"file": "/nonexistent/session.csv",
                                                        "master_board": SYNTHETIC_BOARD}))
    with pytest.raises(BoardFault, match="did not open"):
        c.open()
    c.close()


CALIBRATION = {
    # A short calibration of the synthetic forearm with the board's stream settings (8
    # channels at 250 Hz): the classifier needs a model for that stream to take it.
    "forearm": {"channels": 8, "sample_rate": 250.0, "session_seed": 1},
    "heldout_forearm": {"channels": 8, "sample_rate": 250.0, "session_seed": 2},
    "classes": ["rest", "hand_close"],
    "protocol": {"repetitions": 1, "levels": [0.5], "hold": 1.0, "rest": 1.0,
                 "heldout_repetitions": 1},
    "pipeline": {"window_length": 0.2, "window_increment": 0.025, "features": "hudgins_rms"},
    "training": {"shrinkage": "auto", "feature_transform": "log",
                 "transition_exclusion": 0.3, "shift_augmentation": [0.0]},
}


def test_the_synthetic_board_drives_the_features_and_the_classifier(graph, ros_node, tmp_path):
    """emg_brainflow on BrainFlow's synthetic board into emg_features and emg_classifier,
    three processes: the chunks on the board's sample clock, one features message per
    window increment, a sensing vector per window, no warnings."""
    import yaml
    from myo_hand.msg import EmgFeatures, EmgRaw, SensingVector

    from emg_classifier.train_cli import run as train_cli
    from harness import Collector, share, spin_until, wait_matched
    cal = tmp_path / "calibration.yaml"
    cal.write_text(yaml.safe_dump(CALIBRATION))
    model = tmp_path / "board_model.json"
    assert train_cli(["synthetic", "--config", str(cal), "--out", str(model)]) == 0
    raws = Collector(ros_node, EmgRaw, "/emg/raw")
    feats = Collector(ros_node, EmgFeatures, "/emg/features")
    svs = Collector(ros_node, SensingVector, "/sensing_vector")
    fe = graph.start("emg_features", params_files=[share("config", "emg_features.yaml")])
    cl = graph.start("emg_classifier", params_files=[share("config", "emg_classifier.yaml")],
                     params={"model_file": str(model)}, node_name="emg_classifier")
    bf = graph.start("emg_brainflow", params_files=[share("config", "emg_brainflow.yaml")],
                     params={"channels": list(range(1, 9))}, node_name="emg_brainflow")
    procs = [fe, cl, bf]
    wait_matched(ros_node, svs.sub, procs=procs)
    spin_until(ros_node, lambda: len(svs.msgs) > 0, 30, "the first sensing vector", procs)
    t0, n_feats, n_raws = time.monotonic(), len(feats.msgs), len(raws.msgs)
    spin_until(ros_node, lambda: time.monotonic() - t0 > 3.0, 10, "3 s of the stream", procs)
    # What the board streamed in those 3 s (BrainFlow's synthetic board keeps its own
    # pace, which a loaded machine slows: 59-100 % of 250 Hz of wall time seen), and what
    # the features node made of it.
    windows, chunks = len(feats.msgs) - n_feats, len(raws.msgs) - n_raws
    for p in procs:
        assert p.alive(), p.output()
    raw = raws.msgs[-40:]
    assert {m.num_samples for m in raw} == {6} and {m.sample_rate for m in raw} == {250.0}
    assert list(raw[0].channel_names) == [f"ch{i}" for i in range(8)]
    stamps = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in raw])
    assert np.abs(np.diff(stamps) - 6 / 250.0).max() < 1e-6
    assert np.all(np.diff([m.sequence for m in raw]) == 1)
    # The window increment is 6 samples at 250 Hz (24 ms): a window every 24 ms of the
    # stream, none missing, one per chunk of 6 samples the board sent; and the features
    # node keeps up: its last window ends at most 0.5 s of the stream before the last
    # chunk does. (How many arrive within the 3 s is no measure of that: a node that lags
    # at the start catches up within them, 130 windows for 101 chunks on a loaded
    # machine.)
    last = feats.msgs[-100:]
    assert np.all(np.diff([m.window_index for m in last]) == 1)
    ends = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in last])
    assert np.abs(np.diff(ends) - 6 / 250.0).max() < 1e-6
    assert chunks > 40 and windows > 40, (windows, chunks)
    behind = stamps[-1] + 6 / 250.0 - ends[-1]
    assert -6 / 250.0 < behind < 0.5, behind
    assert feats.msgs[-1].sample_rate == 250.0
    assert len(svs.msgs) > 100
    for p in procs:                     # no warning while streaming
        assert "WARN" not in p.output() and "ERROR" not in p.output(), p.output()


def test_an_unknown_board_or_a_playback_without_file_stops_the_node_with_exit_2(graph):
    for params in ({"board_id": 999}, {"board_id": PLAYBACK_FILE_BOARD}):
        p = graph.start("emg_brainflow", params=params, node_name="emg_brainflow")
        p.popen.wait(timeout=30)
        out = p.output()
        assert p.popen.returncode == 2, out
        assert ("board_id" in out or "'file'" in out) and "Traceback" not in out, out


def write_board_file(path, seconds: float) -> None:
    """A file of ``seconds`` of BrainFlow's synthetic board, as its playback board reads."""
    from brainflow.board_shim import BoardShim, BrainFlowInputParams
    from brainflow.data_filter import DataFilter
    shim = BoardShim(SYNTHETIC_BOARD, BrainFlowInputParams())
    shim.prepare_session()
    shim.start_stream()
    time.sleep(seconds)
    DataFilter.write_file(shim.get_board_data(), str(path), "w")
    shim.stop_stream()
    shim.release_session()


@pytest.mark.faults
def test_a_board_that_does_not_open_is_retried_until_it_streams(graph, ros_node, tmp_path,
                                                                record_property):
    """A playback board whose file is not there yet: the node says so (rate-limited), keeps
    running and trying, and streams once the file appears."""
    record_property("tried", "emg_brainflow on a board that does not open, then does")
    from myo_hand.msg import EmgRaw

    from harness import Collector, spin_until, wait_matched
    path = tmp_path / "later.csv"
    raws = Collector(ros_node, EmgRaw, "/emg/raw")
    bf = graph.start("emg_brainflow", params={"board_id": PLAYBACK_FILE_BOARD,
                                              "file": str(path), "reconnect_period": 0.5},
                     node_name="emg_brainflow")
    wait_matched(ros_node, raws.sub, procs=[bf])
    spin_until(ros_node, lambda: "did not open" in bf.output(), 20, "the failed open", [bf])
    t_end = time.monotonic() + 3.0
    spin_until(ros_node, lambda: time.monotonic() > t_end, 5, "3 s more", [bf])
    assert bf.alive() and not raws.msgs
    assert bf.output().count("did not open") <= 3        # said, not every 0.5 s
    write_board_file(path, 1.0)
    spin_until(ros_node, lambda: len(raws.msgs) >= 20, 20, "chunks from the board", [bf])
    assert bf.alive()


@pytest.mark.faults
def test_a_board_that_stops_mid_stream_is_reopened_and_downstream_sees_it(
        graph, ros_node, tmp_path, record_property):
    """A playback board plays its file once and then streams nothing: the node says the
    board stopped, reopens it, and it streams again; the features node takes the new
    session as a gap or a new stream, flagged on its windows, never as the old one."""
    record_property("tried", "emg_brainflow on a board that stops streaming mid-stream")
    from myo_hand.msg import EmgFeatures, EmgRaw

    from harness import Collector, share, spin_until, wait_matched
    path = tmp_path / "session.csv"
    write_board_file(path, 3.0)
    # Transient local, as the recorder takes the stream: the chunks published before this
    # subscription matched come too (a slow start may match after the file has played).
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    raws = Collector(ros_node, EmgRaw, "/emg/raw", QoSProfile(
        depth=1000, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    feats = Collector(ros_node, EmgFeatures, "/emg/features")
    fe = graph.start("emg_features", params_files=[share("config", "emg_features.yaml")])
    bf = graph.start("emg_brainflow", params={"board_id": PLAYBACK_FILE_BOARD,
                                              "file": str(path), "reconnect_period": 0.5,
                                              "channels": list(range(1, 9))},
                     node_name="emg_brainflow")
    wait_matched(ros_node, raws.sub, procs=[bf, fe])
    spin_until(ros_node, lambda: "stopped streaming" in bf.output(), 30,
               "the board to stop mid-stream", [bf, fe])
    n_before = len(raws.msgs)
    spin_until(ros_node, lambda: bf.output().count("streaming") >= 3
               and len(raws.msgs) > n_before + 10, 30, "the reopened board's chunks", [bf, fe])
    assert n_before > 10, n_before                 # it had streamed before it stopped
    spin_until(ros_node, lambda: any(m.flags for m in feats.msgs), 15,
               "a window flagged for the new session", [bf, fe])
    assert bf.alive() and fe.alive()


def timed_reads(seconds, rate, host_rate, delays, per_read=10):
    """Samples of a board whose crystal makes ``rate`` nominal samples a second of
    ``host_rate`` real ones, read ``per_read`` at a time, each read's host timestamp
    delayed by the next of ``delays`` [s]."""
    n = int(seconds * host_rate)
    for k, i in enumerate(range(0, n, per_read)):
        yield Samples(np.zeros((per_read, 2)), 1000.0 + i / host_rate + delays[k % len(delays)],
                      0, 0)


def stamp_errors(chunker, reads, rate, host_rate):
    """[s] Each chunk's stamp minus the host time its first sample was taken."""
    errors, taken = [], 0
    for s in reads:
        for stamp, _, rows in chunker.add(s, 0.0):
            errors.append(stamp - (1000.0 + taken / host_rate))
            taken += len(rows)
    return np.array(errors)


@pytest.mark.parametrize("host_rate", [99.8, 100.2], ids=["slow", "fast"])
def test_a_drifting_board_clock_is_reanchored_and_its_stamps_stay_on_the_host_clock(
        host_rate):
    # 0.2 % off (2000 ppm, forty times a poor crystal's), 60 s: the counter alone would
    # end 0.12 s off the host clock, half of the classifier's stale_after.
    rate = 100.0
    chunker = Chunker(rate, 4)
    errors = stamp_errors(chunker, timed_reads(60.0, rate, host_rate, [0.0]), rate, host_rate)
    drift = abs(1.0 - rate / host_rate)                # [s/s]
    late = RESYNC + DRIFT_SPAN * drift + 0.01    # the span a drift is measured over
    assert chunker.shifts, chunker.shifts
    assert all(RESYNC < abs(d) < late and np.sign(d) == np.sign(host_rate - rate) * -1
               for d in chunker.shifts), chunker.shifts
    assert np.abs(errors).max() < late, np.abs(errors).max()


def test_transport_delays_of_a_true_clock_are_not_taken_for_drift():
    rate = 250.0
    rng = np.random.default_rng(1)
    delays = list(rng.uniform(0.0, 0.04, 97))        # USB / Bluetooth buffering
    chunker = Chunker(rate, 6)
    errors = stamp_errors(chunker, timed_reads(60.0, rate, rate, delays), rate, rate)
    assert not chunker.shifts
    assert np.abs(errors).max() < 0.041
