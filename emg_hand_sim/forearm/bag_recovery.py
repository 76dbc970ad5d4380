"""What an unfinished bag holds: the bag of a recorder that was killed or lost its power.

Pure Python (no rclpy). The recorder hands what it wrote to the operating system at its
``flush_period`` (:meth:`emg_hand_sim.forearm.recording.BagWriter.flush`); a recorder
killed at any instant leaves a bag without its ``metadata.yaml`` and, for mcap, without
the summary and footer that a rosbag2 reader opens it by. Its data up to the last flush
is intact: complete mcap chunks (read record by record with the ``mcap`` library, up to
the first incomplete one) or committed sqlite3 rows. :func:`iter_readable` yields them;
:func:`recover` writes them to a complete bag that any rosbag2 tool reads; ``bag-recover
SRC DST`` is the command.
"""
from __future__ import annotations

import argparse
import itertools
import sqlite3
import struct
import sys
from pathlib import Path
from typing import Iterator

from emg_hand_sim.forearm.recording import BagMessage, BagWriter, RecordingError


def storage_files(path) -> list[Path]:
    """The storage files of a bag directory (or the one ``.mcap`` / ``.db3`` file given),
    in name order; none found raises :class:`RecordingError`."""
    path = Path(path)
    if path.is_file() and path.suffix in (".mcap", ".db3"):
        return [path]
    files = sorted(path.glob("*.mcap")) + sorted(path.glob("*.db3")) if path.is_dir() else []
    if not files:
        raise RecordingError(f"{path}: no .mcap or .db3 file of a bag in it")
    return files


def _mcap_messages(path: Path, topics) -> Iterator[BagMessage]:
    """The messages of an mcap file in the order written, up to its first incomplete
    record."""
    from mcap.exceptions import McapError
    from mcap.reader import NonSeekingReader
    with open(path, "rb") as f:
        reader = NonSeekingReader(f, validate_crcs=True)
        try:
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                if topics is None or channel.topic in topics:
                    yield BagMessage(channel.topic, schema.name, int(message.log_time),
                                     bytes(message.data))
        except (McapError, struct.error, EOFError, ValueError):
            return                 # the incomplete tail: where the recorder was stopped


def _sqlite_messages(path: Path, topics) -> Iterator[BagMessage]:
    """The committed messages of a sqlite3 bag file, in the order written."""
    try:
        with sqlite3.connect(f"file:{path}", uri=True) as db:
            rows = db.execute("SELECT topics.name, topics.type, messages.timestamp, "
                              "messages.data FROM messages JOIN topics ON "
                              "messages.topic_id = topics.id ORDER BY messages.id").fetchall()
    except sqlite3.Error as exc:
        raise RecordingError(f"{path}: not a readable sqlite3 bag ({exc})") from None
    for topic, msgtype, t, data in rows:
        if topics is None or topic in topics:
            yield BagMessage(topic, msgtype, int(t), bytes(data))


def iter_readable(path, topics=None) -> Iterator[BagMessage]:
    """Every message an unfinished (or finished) bag holds in its complete records, in the
    order written; a directory without bag files raises :class:`RecordingError`."""
    for f in storage_files(path):
        read = _mcap_messages if f.suffix == ".mcap" else _sqlite_messages
        yield from read(f, topics)


def recover(src, dst, storage: str = "mcap") -> dict[str, int]:
    """Write what bag ``src`` holds to a complete bag ``dst`` (a new directory); the number
    of messages per topic."""
    dst = Path(dst)
    if dst.exists():
        raise RecordingError(f"{dst}: exists already")
    messages = iter_readable(src)
    first = next(messages, None)
    if first is None:
        raise RecordingError(f"{src}: no complete message in it")
    with BagWriter(dst, storage=storage) as out:
        for bm in itertools.chain([first], messages):
            out.add_topic(bm.topic, bm.msgtype)
            out.write(bm.topic, bm.log_time_ns, bm.raw)
        return dict(out.counts)


def main(argv=None) -> None:
    """``bag-recover SRC DST``: a bad or empty source is one line on stderr and exit 2."""
    parser = argparse.ArgumentParser(
        prog="bag-recover", description="Write what an unfinished rosbag2 bag (a recorder "
        "killed before it closed the bag) holds to a complete bag.")
    parser.add_argument("src", help="the unfinished bag directory, or its .mcap / .db3 file")
    parser.add_argument("dst", help="the complete bag to write (a new directory)")
    parser.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    a = parser.parse_args(argv)
    try:
        counts = recover(a.src, a.dst, a.storage)
    except (RecordingError, OSError) as exc:
        print(f"bag-recover: {exc}", file=sys.stderr)
        sys.exit(2)
    print(f"wrote {a.dst}: " + ", ".join(f"{t}: {n}" for t, n in sorted(counts.items())))


if __name__ == "__main__":
    main()
