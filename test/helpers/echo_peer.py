"""A separate process for the cross-process message tests.

Subscribes to ``<prefix>/in/<Type>`` for every given message type of ``myo_hand.msg`` and
republishes each received message unchanged on ``<prefix>/out/<Type>``.

    python echo_peer.py PREFIX Type [Type ...]
"""
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy, HistoryPolicy

import myo_hand.msg
from emg_hand_sim.common.loopback import bind_to_loopback


def main() -> None:
    prefix, types = sys.argv[1], sys.argv[2:]
    bind_to_loopback()
    rclpy.init()
    node = Node("echo_peer")
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
    keep = []
    for name in types:
        cls = getattr(myo_hand.msg, name)
        pub = node.create_publisher(cls, f"{prefix}/out/{name}", qos)
        keep.append(node.create_subscription(cls, f"{prefix}/in/{name}",
                                             lambda m, pub=pub: pub.publish(m), qos))
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
