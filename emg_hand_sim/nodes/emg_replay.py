"""Node ``emg_replay``: publish a recorded EMG session on the raw-EMG contract.

Sources: a rosbag2 bag (its ``emg/raw`` chunks, exactly as recorded, and its intent
cues), or a CSV / NPZ file of samples (chunked like a device driver would). Downstream
nodes cannot tell it from the synthetic forearm or a real device: the proof that a
device plugs in with nothing downstream changed.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.serialization import deserialize_message

from emg_hand_sim.common import qos
from emg_hand_sim.common.messages import emg_raw
from emg_hand_sim.common.declare import declare_validated, parse_wait_topics
from emg_hand_sim.common.startup import main_for
from emg_hand_sim.common.params import Param, ParameterError
from emg_hand_sim.common.clock import ClockSteps
from emg_hand_sim.common.stamps import sec_to_stamp, stamp_to_sec
from emg_hand_sim.forearm.bag_recovery import iter_readable
from emg_hand_sim.forearm.recording import CHUNK_DURATION, load_samples, read_bag
from myo_hand.msg import EmgRaw, UserIntent

PARAMS = [
    Param("source", "", "", "bag directory / .mcap, or .csv / .npz sample file (required)"),
    Param("format", "auto", "", "source format", choices=("auto", "bag", "csv", "npz")),
    Param("bag_topic", "/emg/raw", "", "raw-EMG topic inside the bag"),
    Param("bag_intent_topic", "/emg/intent", "", "intent-cue topic inside the bag"),
    Param("recover", False, "", "a bag that was never closed or is truncated: replay what "
          "its complete records hold (false: refuse it)"),
    Param("replay_intent", True, "", "also publish the bag's intent cues on emg/intent"),
    Param("sample_rate", 0.0, "Hz", "sample rate of a CSV file (NPZ and bags carry theirs)",
          low=0.0, high=100000.0),
    Param("chunk_duration", CHUNK_DURATION, "s", "chunk length for CSV / NPZ sources", low=0.001,
          high=1.0),
    Param("rate", 1.0, "1", "playback speed (1 = as recorded)", low=0.01, high=100.0),
    Param("restamp", True, "", "shift the recorded timeline to start at the replay's "
          "start (false: stamps as recorded)"),
    Param("loop", False, "", "start again at the end"),
    Param("exit_when_done", True, "", "shut down after the last chunk"),
    Param("wait_for_subscribers", 1, "1", "start once this many listen on emg/raw",
          low=0, high=100),
    Param("wait_for_topics", [""], "", "also wait until the graph shows these subscriptions, "
          "each 'topic:count'; [''] for none"),
    Param("frame_id", "emg_replay", "", "frame_id for CSV / NPZ sources"),
]


class EmgReplay(Node):
    def __init__(self):
        super().__init__("emg_replay")
        params = declare_validated(self, PARAMS)
        self.params = params
        if not params["source"]:
            raise ParameterError("parameter 'source' is required: a bag, .csv or .npz path")
        path = Path(params["source"])
        fmt = params["format"]
        if fmt == "auto":
            suffix = path.suffix.lower()
            fmt = "csv" if suffix in (".csv", ".txt") else "npz" if suffix == ".npz" else "bag"
        self.items: list[tuple[float, object]] = []   # (time offset [s], message)
        try:
            if fmt == "bag":
                self._load_bag(path)
            else:
                self._load_samples(path)
        except (OSError, ValueError, KeyError) as exc:
            raise ParameterError(f"parameter 'source' = '{path}': {exc}") from exc
        if not any(isinstance(m, EmgRaw) for _, m in self.items):
            raise ParameterError(f"parameter 'source' = '{path}': no raw EMG in it")
        self.wait_topics = parse_wait_topics(params["wait_for_topics"])
        self.pub = self.create_publisher(EmgRaw, "emg/raw", qos.STREAM)
        self.intent_pub = self.create_publisher(UserIntent, "emg/intent", qos.CUES)
        self.next = 0
        self.t_start = None
        self.clock = ClockSteps()
        self.seq_offset = 0
        self.duration = self.items[-1][0] + 1e-9
        self.timer = self.create_timer(0.005, self.on_timer)
        n_raw = sum(isinstance(m, EmgRaw) for _, m in self.items)
        self.get_logger().info(f"replaying {n_raw} raw EMG chunks ({self.duration:.2f} s) from "
                               f"{path} ({fmt}) at {params['rate']:g}x")

    def _load_bag(self, path: Path) -> None:
        topics = {self.params["bag_topic"]}
        if self.params["replay_intent"]:
            topics.add(self.params["bag_intent_topic"])
        msgs = []
        if self.params["recover"]:
            for bm in iter_readable(path, topics):
                msgs.append(deserialize_message(
                    bm.raw, EmgRaw if bm.topic == self.params["bag_topic"] else UserIntent))
        else:       # by the bag's own message definitions: a bag of any EmgRaw version
            for topic, items in read_bag(path, topics).items():
                msgs += [self._message(topic, m) for _, m in items]
        raws = [m for m in msgs if isinstance(m, EmgRaw)]
        if not raws:
            return
        t0 = stamp_to_sec(raws[0].header.stamp)
        for m in msgs:
            # Intent cues published before the first chunk go out at once.
            self.items.append((max(0.0, stamp_to_sec(m.header.stamp) - t0), m))
        self.items.sort(key=lambda it: (it[0], not isinstance(it[1], UserIntent)))
        self.first_stamp = t0

    def _message(self, topic: str, m):
        """The rclpy message of a bag's message ``m`` on ``topic`` (as rosbags read it)."""
        stamp = stamp_to_sec(m.header.stamp)
        if topic != self.params["bag_topic"]:
            out = UserIntent(intent=m.intent, level=m.level)
            out.header.stamp = sec_to_stamp(stamp, type(out.header.stamp))
            return out
        rows = np.asarray(m.data, dtype=np.float32).reshape(int(m.num_samples), -1)
        return emg_raw(stamp, m.header.frame_id, m.sample_rate, m.channel_names, rows,
                       int(m.sequence), getattr(m, "source", ""))

    def _load_samples(self, path: Path) -> None:
        rec = load_samples(path, self.params["sample_rate"])
        fs = rec.sample_rate
        n = max(1, int(round(self.params["chunk_duration"] * fs)))
        for k, i in enumerate(range(0, rec.samples.shape[0] - n + 1, n)):
            m = emg_raw(i / fs, self.params["frame_id"], fs, rec.channel_names,
                        rec.samples[i:i + n], k, self.get_fully_qualified_name())
            self.items.append((i / fs, m))
        self.first_stamp = 0.0

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_timer(self) -> None:
        now = self.now()
        back = self.clock.back(now)
        if back and self.t_start is not None:
            # The clock went back (its source restarted): the replay goes on from where it
            # was, stamped on the new clock.
            self.t_start -= back
            self.get_logger().warning(f"the clock went back by {back:.3f} s: the replay "
                                      f"goes on from where it was")
        if self.t_start is None:
            if now <= 0 or self.pub.get_subscription_count() < self.params["wait_for_subscribers"]:
                return
            if not all(self.count_subscribers(t) >= n for t, n in self.wait_topics):
                return
            self.t_start = now
        elapsed = (now - self.t_start) * self.params["rate"]
        while self.next < len(self.items) and self.items[self.next][0] <= elapsed:
            offset, msg = self.items[self.next]
            self.next += 1
            if self.params["restamp"]:
                # The recorded timeline, shifted to start now; not scaled by the playback
                # rate, so that stamps stay consistent with the sample rate.
                msg.header.stamp = sec_to_stamp(self.t_start + offset, type(msg.header.stamp))
            if isinstance(msg, EmgRaw):
                msg.source = self.get_fully_qualified_name()     # the replay publishes it
                msg.sequence += self.seq_offset
                self.pub.publish(msg)
                msg.sequence -= self.seq_offset
            else:
                self.intent_pub.publish(msg)
        if self.next >= len(self.items):
            if self.params["loop"]:
                self.next = 0
                self.seq_offset += sum(isinstance(m, EmgRaw) for _, m in self.items)
                self.t_start = now + 1e-3
            elif self.params["exit_when_done"]:
                self.get_logger().info("replay finished")
                self.timer.cancel()
                self.pub.wait_for_all_acked(Duration(seconds=5.0))
                raise SystemExit(0)


def main() -> None:
    main_for(EmgReplay)


if __name__ == "__main__":
    main()
