"""Recorded EMG sessions: rosbag2 bags (via ``rosbags``) and plain CSV / NPZ sample files.

Pure Python (no rclpy): used by the replay node, by the training command and by the
figure tools, so that they work on any machine with the bags alone.

CSV files
    One row per sample, one column per channel, values in volts; a first line that does
    not parse as numbers is taken as the channel names. The sample rate is not in the
    file: give it (``sample_rate``).
NPZ files
    ``samples`` (or ``data``): array (samples, channels) in volts; ``sample_rate``: [Hz];
    optional ``channel_names``.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np

from emg_hand_sim.common.paths import PACKAGE, msg_dir
from emg_hand_sim.common.stamps import header_sec

#: [s] The length of a published raw-EMG chunk: it divides the features' window increment,
#: so that every window ends with a chunk.
CHUNK_DURATION = 0.025


def typestore():
    """A rosbags typestore of ROS 2 Jazzy with the package's own messages registered."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for f in sorted(msg_dir().glob("*.msg")):
        types.update(get_types_from_msg(f.read_text(), f"{PACKAGE}/msg/{f.stem}"))
    store.register(types)
    return store


@dataclass
class BagMessage:
    topic: str
    msgtype: str
    log_time_ns: int      # receive time the recorder logged
    raw: bytes            # CDR-serialised message


class RecordingError(ValueError):
    """A recording that cannot be read: truncated, corrupt, or not a recording."""


def _bag_errors():
    """What rosbags raises for a bag it cannot read (a directory without metadata.yaml:
    FileNotFoundError)."""
    from rosbags.highlevel import AnyReaderError
    from rosbags.rosbag2 import ReaderError
    return AnyReaderError, ReaderError, FileNotFoundError


def _unreadable(path, exc) -> str:
    """What is wrong with a bag, and what rescues the readable part of one that has its
    storage files (:mod:`emg_hand_sim.forearm.bag_recovery`)."""
    path = Path(path)
    files = [*path.glob("*.mcap"), *path.glob("*.db3")] if path.is_dir() else []
    hint = ""
    if files and not (path / "metadata.yaml").exists():
        hint = "; it was never closed (its recorder killed?): bag-recover rescues what it holds"
    elif files or path.suffix == ".mcap":
        hint = "; bag-recover rescues what its complete records hold"
    return f"{path}: not a readable rosbag2 bag ({exc}){hint}"


def iter_bag(path, topics=None) -> Iterator[BagMessage]:
    """Every message of a rosbag2 bag (mcap or sqlite3), in log-time order; a bag that
    cannot be read raises :class:`RecordingError` naming it."""
    from rosbags.highlevel import AnyReader
    path = Path(path)
    try:
        with AnyReader([path], default_typestore=typestore()) as reader:
            conns = [c for c in reader.connections if topics is None or c.topic in topics]
            for conn, t, raw in reader.messages(connections=conns):
                yield BagMessage(conn.topic, conn.msgtype, int(t), bytes(raw))
    except _bag_errors() as exc:
        raise RecordingError(_unreadable(path, exc)) from None


def read_bag(path, topics=None) -> dict[str, list]:
    """Deserialise the given topics of a bag: {topic: [(log_time_ns, message), ...]}; a bag
    that cannot be read raises :class:`RecordingError` naming it."""
    from rosbags.highlevel import AnyReader
    out: dict[str, list] = {}
    try:
        with AnyReader([Path(path)], default_typestore=typestore()) as reader:
            conns = [c for c in reader.connections if topics is None or c.topic in topics]
            for conn, t, raw in reader.messages(connections=conns):
                out.setdefault(conn.topic, []).append(
                    (int(t), reader.deserialize(raw, conn.msgtype)))
    except _bag_errors() as exc:
        raise RecordingError(_unreadable(path, exc)) from None
    return out


@dataclass
class Recording:
    """A continuous multi-channel EMG recording."""

    samples: np.ndarray            # (n, channels) [V]
    sample_rate: float             # [Hz]
    channel_names: list[str]
    start_time: float = 0.0        # [s] time of sample 0
    labels: list[tuple[float, str, float]] | None = None  # (time, intent, level) cues


def load_samples(path, sample_rate: float = 0.0, channel_names=None) -> Recording:
    """Load a CSV or NPZ sample file (see module docstring)."""
    path = Path(path)
    if path.suffix.lower() == ".npz":
        with np.load(path, allow_pickle=False) as data:
            key = "samples" if "samples" in data else "data" if "data" in data else None
            if key is None:
                raise ValueError(f"{path}: NPZ needs an array 'samples' (samples x channels)")
            x = np.asarray(data[key], dtype=float)
            fs = float(data["sample_rate"]) if "sample_rate" in data else float(sample_rate)
            names = [str(n) for n in data["channel_names"]] if "channel_names" in data else None
    elif path.suffix.lower() in (".csv", ".txt"):
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
        names = None
        if rows:
            try:
                [float(v) for v in rows[0]]
            except ValueError:
                names = [v.strip() for v in rows[0]]
                rows = rows[1:]
        try:
            x = np.array([[float(v) for v in r] for r in rows if r], dtype=float)
        except ValueError as exc:
            raise ValueError(f"{path}: not a numeric CSV of samples: {exc}") from exc
        fs = float(sample_rate)
    else:
        raise ValueError(f"{path}: unknown sample file type (CSV or NPZ expected)")
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[0] == 0:
        raise ValueError(f"{path}: expected a 2-D array of samples x channels, got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{path}: contains NaN or infinite samples")
    if not fs > 0:
        raise ValueError(f"{path}: the sample rate is not in the file; give it (> 0 Hz)")
    if channel_names:
        names = list(channel_names)
    if names is None:
        names = [f"ch{i}" for i in range(x.shape[1])]
    if len(names) != x.shape[1]:
        raise ValueError(f"{path}: {len(names)} channel names for {x.shape[1]} columns")
    return Recording(x, fs, names)


def recording_from_bag(path, topic: str = "/emg/raw", intent_topic: str = "/emg/intent"
                       ) -> Recording:
    """Join the raw-EMG chunks of a bag into one recording, with the intent cues."""
    msgs = read_bag(path, {topic, intent_topic})
    chunks = msgs.get(topic, [])
    if not chunks:
        raise ValueError(f"{path}: no messages on {topic}")
    first = chunks[0][1]
    fs = float(first.sample_rate)
    names = list(first.channel_names)
    parts, last_seq = [], None
    for _, m in chunks:
        if m.sample_rate != fs or list(m.channel_names) != names:
            raise ValueError(f"{path}: the raw EMG changes format at sequence {m.sequence}")
        if last_seq is not None and m.sequence != last_seq + 1:
            raise ValueError(f"{path}: chunks {last_seq + 1}..{m.sequence - 1} are missing")
        last_seq = m.sequence
        parts.append(np.asarray(m.data, dtype=float).reshape(m.num_samples, len(names)))
    labels = [(header_sec(m.header), m.intent, float(m.level))
              for _, m in msgs.get(intent_topic, [])]
    return Recording(np.vstack(parts), fs, names, start_time=header_sec(first.header),
                     labels=labels or None)


class BagWriter:
    """Write CDR-serialised messages to a rosbag2 bag (mcap storage, as Jazzy writes).

    Connections are added on first use of a topic; message definitions (and type hashes)
    come from the typestore, the package's own messages included, so that any rosbag2
    tool can read the bag without this package.
    """

    def __init__(self, path, storage: str = "mcap"):
        from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
        self.path = Path(path)
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        try:
            self._writer = Writer(self.path, version=9, storage_plugin=plugin)
            self._writer.open()
        except WriterError as exc:         # the folder exists, or cannot be made
            raise RecordingError(f"{self.path}: {exc}") from None
        self._store = typestore()
        self._conns: dict[str, object] = {}
        self.counts: dict[str, int] = {}

    def add_topic(self, topic: str, msgtype: str, offered_qos=()) -> None:
        """``msgtype`` like ``myo_hand/msg/EmgRaw`` or ``sensor_msgs/msg/JointState``."""
        if topic not in self._conns:
            self._conns[topic] = self._writer.add_connection(
                topic, msgtype, typestore=self._store, offered_qos_profiles=offered_qos)
            self.counts[topic] = 0

    def write(self, topic: str, log_time_ns: int, raw: bytes) -> None:
        self._writer.write(self._conns[topic], int(log_time_ns), raw)
        self.counts[topic] += 1

    def flush(self) -> None:
        """Hand everything written so far to the operating system: a process killed from
        now on leaves it readable (:mod:`emg_hand_sim.forearm.bag_recovery`). The pending
        mcap chunk is closed and written (rosbags keeps up to 1 MiB of it in memory), or
        the sqlite3 transaction committed."""
        storage = self._writer.storage
        if hasattr(storage, "close_chunk"):
            if storage.chunk.bio.tell():
                storage.close_chunk()
            storage.bio.flush()
        else:
            storage.conn.commit()

    def close(self) -> None:
        self._writer.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
