"""The tests' side of a multi-process graph: the processes come from the system's one
runner (:class:`emg_hand_sim.system.graph.Graph`: localhost-only discovery, the test
session's own ROS_DOMAIN_ID set by conftest.py, a log file per process, every process
stopped when a test ends); here, waiting on the test's own node for what the graph does.
"""
from __future__ import annotations

import time
from pathlib import Path
from typing import Callable

from emg_hand_sim.system.graph import Graph, NodeProcess, executable, share  # noqa: F401

ROOT = Path(__file__).resolve().parents[1]


def spin_until(node, predicate: Callable[[], bool], timeout: float, what: str = "",
               procs: list[NodeProcess] | None = None, detail: Callable[[], str] | None = None
               ) -> None:
    """Spin ``node`` until ``predicate()`` holds; fail with ``what`` after ``timeout`` s.

    If one of ``procs`` exits meanwhile, fail at once with its output.
    """
    import rclpy
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            extra = f" ({detail()})" if detail else ""
            raise AssertionError(f"timed out after {timeout} s waiting for {what}{extra}")
        for p in procs or ():
            if not p.alive():
                raise AssertionError(f"{p.name} exited with {p.popen.returncode} while waiting "
                                     f"for {what}:\n{p.output()[-4000:]}")
        rclpy.spin_once(node, timeout_sec=0.02)


def wait_for_subscribers(node, publisher, count: int = 1, timeout: float = 20.0, procs=None):
    spin_until(node, lambda: publisher.get_subscription_count() >= count, timeout,
               f"{count} subscriber(s) on {publisher.topic_name}", procs)


def wait_for_publishers(node, topic: str, count: int = 1, timeout: float = 20.0, procs=None):
    spin_until(node, lambda: node.count_publishers(topic) >= count, timeout,
               f"{count} publisher(s) on {topic}", procs)


def wait_linked(node, proc: NodeProcess, wanted: dict, timeout: float = 20.0, procs=None):
    """Wait until ``proc``'s log shows its subscriptions taking messages from at least
    ``wanted[topic]`` publishers each (emg_hand_sim.common.discovery): the subscriber's own side of
    each link, which the test's view of the graph does not show."""
    from emg_hand_sim.common.discovery import missing_links
    spin_until(node, lambda: not missing_links(proc.output(), wanted), timeout,
               f"{proc.name}'s inputs {wanted}", procs or [proc],
               detail=lambda: f"missing {missing_links(proc.output(), wanted)}")


def wait_matched(node, subscription, count: int = 1, timeout: float = 20.0, procs=None):
    """Wait until ``subscription`` is matched with ``count`` publishers (not just discovered)."""
    spin_until(node, lambda: subscription.get_publisher_count() >= count, timeout,
               f"{count} matched publisher(s) on {subscription.topic_name}", procs)


class Collector:
    """Subscribe to a topic and keep every message received, with its arrival time."""

    def __init__(self, node, msg_type, topic: str, qos=None):
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        self.msgs = []
        self.times = []
        qos = qos or QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.sub = node.create_subscription(msg_type, topic, self._cb, qos)

    def _cb(self, msg):
        self.msgs.append(msg)
        self.times.append(time.monotonic())


def model_of_other_channels(folder: Path) -> Path:
    """The default classifier model saved in ``folder`` with channels no stream here has
    (emg0..emg7): a model every trial and node must refuse as of another stream."""
    import dataclasses
    from emg_classifier.model import ClassifierModel
    model = ClassifierModel.load(share("config", "default_model.json"))
    path = folder / "other.json"
    dataclasses.replace(model, channel_names=[f"emg{i}" for i in range(8)]).save(path)
    return path
