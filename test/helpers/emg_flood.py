"""A second publisher on ``/emg/raw``, for the stream-owner fault test: chunks of a stream
consistent in itself (8 channels at 1000 Hz, the main job's names and frame, sequence +1,
stamps one chunk apart from the current time), as fast as ``rate`` chunks a second for
``seconds``, under ``source`` (empty: none, as a driver unaware of the field).

    python emg_flood.py SOURCE RATE SECONDS
"""
import sys
import time

import numpy as np
import rclpy
from rclpy.node import Node

from emg_hand_sim.common import qos
from emg_hand_sim.common.loopback import bind_to_loopback
from emg_hand_sim.common.messages import emg_raw
from myo_hand.msg import EmgRaw


def main() -> None:
    source, rate, seconds = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    bind_to_loopback()
    rclpy.init()
    node = Node("emg_flood")
    pub = node.create_publisher(EmgRaw, "/emg/raw", qos.STREAM)
    end = time.monotonic() + 20.0
    while pub.get_subscription_count() < 1 and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    names = [f"ch{i}" for i in range(8)]
    rows = np.full((25, 8), 1e-3, dtype=np.float32)     # a strong contraction on every channel
    t0, start, k = node.get_clock().now().nanoseconds * 1e-9, time.monotonic(), 0
    print("flooding", flush=True)
    while time.monotonic() - start < seconds:
        pub.publish(emg_raw(t0 + k * 0.025, "emg_armband", 1000.0, names, rows, k, source))
        k += 1
        pause = start + k / rate - time.monotonic()
        if pause > 0:
            time.sleep(pause)
    print(f"sent {k} chunks", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
