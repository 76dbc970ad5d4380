"""Every custom message, fully populated, published by one process and received by another."""
import importlib
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy

from harness import Collector, ROOT, spin_until, wait_for_publishers, wait_for_subscribers
from msgfill import differences, filled_fields, leaf_fields, random_message

MSG_TYPES = sorted(p.stem for p in (ROOT / "msg").glob("*.msg"))


def test_every_msg_file_is_generated():
    msgs = importlib.import_module("myo_hand.msg")
    missing = [t for t in MSG_TYPES if not hasattr(msgs, t)]
    assert not missing, f"msg files without generated Python code: {missing}"
    assert len(MSG_TYPES) >= 8


def test_random_fill_sets_every_field():
    # The round trip below proves nothing if the filler left fields at their defaults:
    # every leaf field, each by its full path, is set to a value that is not its default.
    msgs = importlib.import_module("myo_hand.msg")
    rng = np.random.default_rng(1)
    for t in MSG_TYPES:
        cls = getattr(msgs, t)
        filled = set().union(*(filled_fields(random_message(cls, rng)) for _ in range(5)))
        never = sorted(set(leaf_fields(cls)) - filled)
        assert not never, f"{t}: {never} never filled"


def test_every_message_crosses_processes(graph, ros_node):
    msgs = importlib.import_module("myo_hand.msg")
    peer = graph.start("echo_peer",
                       python_script=Path(__file__).parent / "helpers" / "echo_peer.py",
                       args=["/roundtrip"] + MSG_TYPES)
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    rng = np.random.default_rng(20261213)
    pubs, collectors, sent = {}, {}, {}
    for t in MSG_TYPES:
        cls = getattr(msgs, t)
        pubs[t] = ros_node.create_publisher(cls, f"/roundtrip/in/{t}", qos)
        collectors[t] = Collector(ros_node, cls, f"/roundtrip/out/{t}", qos)
        sent[t] = [random_message(cls, rng) for _ in range(3)]
    for t in MSG_TYPES:
        wait_for_subscribers(ros_node, pubs[t], procs=[peer])
        wait_for_publishers(ros_node, f"/roundtrip/out/{t}", procs=[peer])
    # The peer's publisher exists, but our subscription may not be matched to it yet.
    spin_until(ros_node, lambda: all(
        ros_node.get_publishers_info_by_topic(f"/roundtrip/out/{t}") for t in MSG_TYPES), 10,
        "echo publishers", [peer])

    # Discovery matches each pair of endpoints on its own time, and a message sent before
    # the peer's subscription (or our echo subscription) is matched is not delivered: the
    # messages go out again every second until each has come back exactly as sent.
    def missing():
        return {t: [m for m in sent[t] if not any(m == b for b in collectors[t].msgs)]
                for t in MSG_TYPES}

    def report():
        """What came back instead, field by field, for each type still missing one."""
        return {t: [differences(m, b) for b in collectors[t].msgs[:3]]
                for t, ms in missing().items() for m in ms[:1]}

    deadline = time.monotonic() + 20.0
    while any(missing().values()):
        assert time.monotonic() < deadline, report()
        assert peer.alive(), peer.output()[-4000:]
        for t in MSG_TYPES:
            for m in sent[t]:
                pubs[t].publish(m)
        resend = time.monotonic() + 1.0
        while time.monotonic() < resend and any(missing().values()):
            rclpy.spin_once(ros_node, timeout_sec=0.05)
