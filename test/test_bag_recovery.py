"""An unfinished bag (its recorder killed before it closed it): everything written up to
the last flush is read back exactly, and ``bag-recover`` makes a complete bag of it."""
import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from emg_hand_sim.forearm.bag_recovery import iter_readable, recover
from emg_hand_sim.forearm.recording import BagWriter, RecordingError, iter_bag, typestore

TOPICS = {"/a": "std_msgs/msg/String", "/b": "std_msgs/msg/Float64"}


def serialized(store, k: int):
    """Message ``k`` of the test stream: (topic, log time [ns], CDR bytes)."""
    topic = ("/a", "/b")[k % 2]
    cls = store.types[TOPICS[topic]]
    msg = cls(data=f"message {k}" * (k % 7)) if topic == "/a" else cls(data=k * 0.5)
    return topic, 1000 * k, bytes(store.serialize_cdr(msg, TOPICS[topic]))


def written(bag):
    return [(m.topic, m.log_time_ns, m.raw) for m in iter_readable(bag)]


def test_a_cut_bag_yields_every_message_up_to_its_last_flush(tmp_path):
    store = typestore()
    rng = np.random.default_rng(3)
    sent, flushed = [], []             # flushed: (file size, messages written) at each flush
    with BagWriter(tmp_path / "bag") as w:
        for topic, msgtype in TOPICS.items():
            w.add_topic(topic, msgtype)
        mcap = next((tmp_path / "bag").glob("*.mcap"))
        for k in range(2000):
            sent.append(serialized(store, k))
            w.write(*sent[-1])
            if rng.random() < 0.02:
                w.flush()
                flushed.append((mcap.stat().st_size, len(sent)))
        data = mcap.read_bytes()       # what a recorder killed now leaves on disk
    assert len(flushed) > 10 and len(data) == flushed[-1][0]
    for cut in sorted(rng.integers(0, len(data) + 1, 60)):
        (tmp_path / "cut").mkdir(exist_ok=True)
        (tmp_path / "cut" / "cut.mcap").write_bytes(data[:cut])
        got = written(tmp_path / "cut")
        at_least = max([n for size, n in flushed if size <= cut], default=0)
        at_most = min([n for size, n in flushed if size > cut], default=len(sent))
        assert at_least <= len(got) <= at_most, (cut, len(got), at_least, at_most)
        assert got == sent[:len(got)], cut


WRITER = textwrap.dedent("""
    import sys
    from emg_hand_sim.forearm.recording import BagWriter, typestore
    sys.path.insert(0, {test_dir!r})
    from test_bag_recovery import TOPICS, serialized
    store = typestore()
    w = BagWriter({bag!r}, storage={storage!r})
    for topic, msgtype in TOPICS.items():
        w.add_topic(topic, msgtype)
    for k in range(100000):
        w.write(*serialized(store, k))
        if k % 250 == 249:
            w.flush()
            print(k + 1, flush=True)
""")


@pytest.mark.faults
@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_a_writer_killed_leaves_what_it_flushed(tmp_path, storage):
    bag = tmp_path / "bag"
    code = WRITER.format(test_dir=os.path.dirname(__file__), bag=str(bag), storage=storage)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    flushed = [int(proc.stdout.readline()) for _ in range(8)]
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(RecordingError, match="never closed.*bag-recover"):
        list(iter_bag(bag))
    store = typestore()
    got = written(bag)
    assert len(got) >= flushed[-1]
    assert got == [serialized(store, k) for k in range(len(got))]


@pytest.mark.faults
def test_bag_recover_writes_a_complete_bag_of_what_is_readable(tmp_path):
    store = typestore()
    with BagWriter(tmp_path / "bag") as w:
        for topic, msgtype in TOPICS.items():
            w.add_topic(topic, msgtype)
        for k in range(500):
            w.write(*serialized(store, k))
    mcap = next((tmp_path / "bag").glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[:-100])         # the summary and footer cut off
    counts = recover(tmp_path / "bag", tmp_path / "recovered")
    assert counts == {"/a": 250, "/b": 250}
    back = [(m.topic, m.log_time_ns, m.raw) for m in iter_bag(tmp_path / "recovered")]
    assert back == [serialized(store, k) for k in range(500)]
    with pytest.raises(RecordingError, match="exists already"):
        recover(tmp_path / "bag", tmp_path / "recovered")


@pytest.mark.faults
def test_bag_recover_command_says_a_bad_source_in_one_line(tmp_path):
    from harness import executable
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "empty.mcap").write_bytes(b"\x89MCAP0\r\n")
    for src, said in ((tmp_path / "none", "no .mcap or .db3 file"),
                      (tmp_path / "empty", "no complete message")):
        r = subprocess.run([str(executable("bag-recover")), str(src), str(tmp_path / "out")],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and said in r.stderr, r.stderr
        assert r.stderr.strip().count("\n") == 0 and str(src) in r.stderr, r.stderr
