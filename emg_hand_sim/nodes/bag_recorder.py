"""Node ``bag_recorder``: record topics to a rosbag2 bag (mcap), for installs without rosbag2.

Records every topic it discovers (or the ones given), custom messages included, with
their definitions, so that ``ros2 bag``, Foxglove or ``rosbags`` read the bag without
this package. Messages are written as received (serialised CDR, no conversion), each
with its receive time on the node's one clock as log time (simulated time with
``use_sim_time``: what comes before the first /clock is logged at 0). What was written is
handed to the operating system every ``flush_period``: a recorder killed leaves a bag
without its metadata whose data up to the last flush ``bag-recover`` rescues. On a ROS install,
``ros2 bag record -a`` records the same topics.
"""
from __future__ import annotations

import importlib
import os

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from emg_hand_sim.common.declare import declare_validated
from emg_hand_sim.common.startup import main_for
from emg_hand_sim.common.params import Param, ParameterError
from emg_hand_sim.common.paths import output_path
from emg_hand_sim.forearm.recording import BagWriter, RecordingError

PARAMS = [
    Param("output", "", "", "bag directory to create (required; must not exist; relative: "
          "inside the working folder)"),
    Param("topics", [""], "", "topics to record; [''] or []: every topic discovered"),
    Param("exclude", ["/parameter_events"], "", "topics never recorded"),
    Param("storage", "mcap", "", "rosbag2 storage plugin", choices=("mcap", "sqlite3")),
    Param("discovery_period", 0.2, "s", "how often new topics are looked for", low=0.01,
          high=10.0),
    Param("flush_period", 0.2, "s", "how often what was written is handed to the operating "
          "system: a recorder killed loses at most this much (steady time)", low=0.01,
          high=10.0),
    Param("queue_depth", 2000, "1", "subscription queue depth per topic", low=10,
          high=1000000),
]


def message_class(type_name: str):
    """``pkg/msg/Name`` to the generated Python class."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


class BagRecorder(Node):
    def __init__(self):
        super().__init__("bag_recorder")
        params = declare_validated(self, PARAMS)
        self.params = params
        if not params["output"]:
            raise ParameterError("parameter 'output' is required: the bag directory to create")
        out = output_path(params["output"], "output")
        if os.path.lexists(out):
            raise ParameterError(f"parameter 'output' = '{out}' exists already")
        self.wanted = {t for t in params["topics"] if t}
        self.exclude = set(params["exclude"])
        try:
            self.writer = BagWriter(out, storage=params["storage"])
        except (OSError, RecordingError) as exc:
            raise ParameterError(f"parameter 'output' = '{out}': cannot create the bag: "
                                 f"{exc}") from None
        self.subs = {}
        self.skipped = set()
        self.closed = False
        self.received = 0
        # On the steady clock: both go on while simulated time stands still or has not
        # started yet.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = self.create_timer(params["discovery_period"], self.discover, clock=steady)
        self.flush_timer = self.create_timer(params["flush_period"], self.flush, clock=steady)
        self.discover()
        what = 'every topic' if not self.wanted else sorted(self.wanted)
        self.get_logger().info(f"recording {what} to {out} ({params['storage']})")

    def discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subs or topic in self.exclude or topic in self.skipped:
                continue
            if self.wanted and topic not in self.wanted:
                continue
            try:
                cls = message_class(types[0])
            except (ImportError, AttributeError, ValueError):
                self.get_logger().warning(f"not recording {topic}: unknown type {types[0]}")
                self.skipped.add(topic)
                continue
            # Match the publishers' durability: latched topics (transient local) are
            # subscribed likewise so their kept messages are recorded too. A topic seen
            # through its subscribers only waits for a publisher to match.
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            latched = any(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                          for i in infos)
            # KEEP_ALL: a reliable publisher waits for us rather than overwrite what we have
            # not written yet.
            qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=self.params["queue_depth"],
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                             else DurabilityPolicy.VOLATILE)
            if any(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos):
                qos.reliability = ReliabilityPolicy.BEST_EFFORT
            try:
                self.writer.add_topic(topic, types[0])
            except Exception as exc:   # a type the typestore does not know
                self.get_logger().warning(f"not recording {topic} ({types[0]}): {exc}")
                self.skipped.add(topic)
                continue
            self.subs[topic] = self.create_subscription(
                cls, topic, lambda raw, topic=topic: self.on_message(topic, raw), qos, raw=True)
            self.get_logger().info(f"recording {topic} ({types[0]})")

    def on_message(self, topic: str, raw: bytes) -> None:
        if self.closed:
            return
        self.received += 1
        # One clock per bag: the node's (simulated time with use_sim_time, where what comes
        # before the first /clock is logged at its time 0).
        self.writer.write(topic, self.get_clock().now().nanoseconds, raw)

    def flush(self) -> None:
        if not self.closed:
            self.writer.flush()

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self.writer.close()
        counts = ", ".join(f"{t}: {n}" for t, n in sorted(self.writer.counts.items()))
        print(f"[bag_recorder] wrote {self.writer.path}: {counts}", flush=True)


def main() -> None:
    main_for(BagRecorder, draining=True)


if __name__ == "__main__":
    main()
