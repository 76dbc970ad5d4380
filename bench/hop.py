"""The floor under the pipeline's figure: one rclpy hop between two processes on this
machine, measured by ping-pong with the pipeline's own message type.

``python bench/hop.py`` starts an echo process (``bench/hop.py echo``: a node that
publishes every ``/hop/ping`` message back on ``/hop/pong``), sends an EmgFeatures message
of the pipeline's size at 50 Hz for ``--seconds`` and takes each round trip from send to
the pong's callback (both on this process's clock, so no clock offset enters). Half a
round trip is one hop: serialisation, the middleware, the executor's wake-up and the
callback, once each way. Prints the figures; last line ``rclpy_hop_median_ms: X``.
bench/latency.py runs it before the graph (on the idle machine) for reference.
"""
import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from emg_hand_sim.system.graph import NodeProcess, isolate_discovery  # noqa: E402

isolate_discovery()       # inherited by the echo and ping processes
QOS_DEPTH = 10


def _node(name):
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from emg_hand_sim.common.loopback import bind_to_loopback
    bind_to_loopback()
    rclpy.init()
    return rclpy, rclpy.create_node(name), QoSProfile(depth=QOS_DEPTH,
                                                      reliability=ReliabilityPolicy.RELIABLE)


def echo() -> None:
    from myo_hand.msg import EmgFeatures
    rclpy, node, qos = _node("hop_echo")
    pub = node.create_publisher(EmgFeatures, "/hop/pong", qos)
    node.create_subscription(EmgFeatures, "/hop/ping", pub.publish, qos)
    from rclpy.executors import ExternalShutdownException
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass            # stopped by measure()


def ping(seconds: float, rate: float = 50.0, values: int = 48) -> dict:
    """Round trips [s] to an echo process, after both sides are linked."""
    from myo_hand.msg import EmgFeatures
    rclpy, node, qos = _node("hop_ping")
    rtt, sent_at = [], {}

    def on_pong(msg):
        t = sent_at.pop(msg.header.stamp.nanosec, None)
        if t is not None:
            rtt.append(time.perf_counter() - t)

    pub = node.create_publisher(EmgFeatures, "/hop/ping", qos)
    sub = node.create_subscription(EmgFeatures, "/hop/pong", on_pong, qos)
    deadline = time.monotonic() + 30.0
    while pub.get_subscription_count() < 1 or sub.get_publisher_count() < 1:
        if time.monotonic() > deadline:
            raise RuntimeError("the echo process did not link within 30 s")
        rclpy.spin_once(node, timeout_sec=0.05)
    msg = EmgFeatures(values=[0.0] * values)
    k = 0

    def send():
        nonlocal k
        k += 1
        msg.header.stamp.nanosec = k
        sent_at[k] = time.perf_counter()
        pub.publish(msg)

    # Until the echo side has linked too (its first pongs), then measure.
    end_warm = time.monotonic() + 10.0
    while not rtt and time.monotonic() < end_warm:
        send()
        rclpy.spin_once(node, timeout_sec=1.0 / rate)
    rtt.clear()
    sent_at.clear()
    timer = node.create_timer(1.0 / rate, send)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_timer(timer)
    node.destroy_node()
    rclpy.shutdown()
    return {"round_trips": len(rtt), "lost_or_late": len(sent_at),
            "hop_ms": sorted(x * 1e3 / 2 for x in rtt)}


def measure(seconds: float = 10.0) -> dict:
    """Run the echo in its own process and ping it from another; the hop statistics."""
    with tempfile.TemporaryDirectory(prefix="hop_") as tmp:
        # The graph's own process runner: SIGINT, and SIGKILL if the echo does not end
        # within 10 s (a process spinning in rclpy does not always end on SIGTERM).
        echo_p = NodeProcess("hop_echo", [sys.executable, __file__, "echo"],
                             Path(tmp) / "echo.log")
        try:
            out = subprocess.run([sys.executable, __file__, "ping", "--seconds", str(seconds)],
                                 capture_output=True, text=True, timeout=seconds + 90)
        finally:
            echo_p.stop(timeout=10.0)
    if out.returncode != 0:
        raise RuntimeError(f"hop ping failed: {out.stderr[-2000:]}")
    res = json.loads(out.stdout.strip().splitlines()[-1])
    hop = res["hop_ms"]
    if not hop:
        raise RuntimeError("no round trip came back")
    res["median_ms"] = statistics.median(hop)
    res["p99_ms"] = float(hop[min(len(hop) - 1, int(0.99 * len(hop)))])
    res["max_ms"] = hop[-1]
    return res


def describe(res: dict) -> str:
    """The hop's figures in one line."""
    return (f"one rclpy hop between two processes (ping-pong of an EmgFeatures message at "
            f"50 Hz, half the round trip; {res['round_trips']} round trips, "
            f"{res['lost_or_late']} not back at the end): median {res['median_ms']:.2f} ms, "
            f"p99 {res['p99_ms']:.2f} ms, max {res['max_ms']:.2f} ms")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("role", nargs="?", default="both", choices=("both", "echo", "ping"))
    ap.add_argument("--seconds", type=float, default=10.0)
    a = ap.parse_args()
    if a.role == "echo":
        echo()
    elif a.role == "ping":
        print(json.dumps(ping(a.seconds)))
    else:
        res = measure(a.seconds)
        print(describe(res))
        print(f"rclpy_hop_median_ms: {res['median_ms']:.2f}")


if __name__ == "__main__":
    main()
