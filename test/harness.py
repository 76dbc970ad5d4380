"""Multi-process test harness: start installed node executables, wait for discovery, stop.

Every process gets localhost-only discovery and the test session's own ROS_DOMAIN_ID
(set by conftest.py before rclpy starts), its output goes to a log file, and
:meth:`Graph.stop_all` ends every process it started, also when a test fails.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable

import yaml

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "myo_hand"


def install_prefix() -> Path:
    """Install prefix of the package (``install/myo_hand`` after colcon build)."""
    from ament_index_python import get_package_prefix
    return Path(get_package_prefix(PACKAGE))


def executable(name: str) -> Path:
    """Path of an installed executable, where ``ros2 run myo_hand <name>`` finds it."""
    path = install_prefix() / "lib" / PACKAGE / name
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f"{path} is not an installed executable (colcon build?)")
    return path


def share(*parts: str) -> Path:
    return install_prefix() / "share" / PACKAGE / Path(*parts)


class Process:
    def __init__(self, name: str, popen: subprocess.Popen, log: Path):
        self.name, self.popen, self.log = name, popen, log

    def output(self) -> str:
        try:
            return self.log.read_text(errors="replace")
        except FileNotFoundError:
            return ""

    def alive(self) -> bool:
        return self.popen.poll() is None

    def wait_exit(self, timeout: float) -> int:
        return self.popen.wait(timeout=timeout)


class Graph:
    """The processes of one test."""

    def __init__(self, workdir: Path):
        self.workdir = Path(workdir)
        self.procs: list[Process] = []

    def env(self) -> dict:
        env = dict(os.environ)
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        env["PYTHONUNBUFFERED"] = "1"
        env.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "0")
        return env

    def start(self, exe: str, params: dict | None = None, params_files=(),
              remap: dict | None = None, node_name: str | None = None,
              args: list | None = None, python_script: Path | None = None) -> Process:
        """Start an installed executable (or, for test helpers, a Python script)."""
        if python_script is not None:
            cmd = [sys.executable, str(python_script)] + list(args or [])
        else:
            cmd = [str(executable(exe))] + list(args or [])
        ros_args = []
        for f in params_files:
            ros_args += ["--params-file", str(f)]
        if params:
            name = node_name or "/**"
            f = self.workdir / f"params_{len(self.procs)}_{exe}.yaml"
            f.write_text(yaml.safe_dump({name: {"ros__parameters": params}}))
            ros_args += ["--params-file", str(f)]
        for k, v in (remap or {}).items():
            ros_args += ["-r", f"{k}:={v}"]
        if ros_args:
            cmd += ["--ros-args"] + ros_args
        log = self.workdir / f"{len(self.procs):02d}_{exe}.log"
        with open(log, "wb") as fh:
            popen = subprocess.Popen(cmd, env=self.env(), stdout=fh, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True)
        proc = Process(exe, popen, log)
        self.procs.append(proc)
        return proc

    def stop(self, proc: Process, timeout: float = 10.0) -> int | None:
        if proc.popen.poll() is None:
            try:
                os.killpg(proc.popen.pid, signal.SIGINT)
                proc.popen.wait(timeout=timeout)
            except (subprocess.TimeoutExpired, ProcessLookupError):
                try:
                    os.killpg(proc.popen.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                proc.popen.wait(timeout=timeout)
        return proc.popen.returncode

    def stop_all(self) -> None:
        for proc in reversed(self.procs):
            self.stop(proc)

    def report(self) -> str:
        out = []
        for p in self.procs:
            text = p.output()
            out.append(f"----- {p.name} (exit {p.popen.returncode}) -----\n{text[-4000:]}")
        return "\n".join(out)


def spin_until(node, predicate: Callable[[], bool], timeout: float, what: str = "",
               procs: list[Process] | None = None, detail: Callable[[], str] | None = None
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


def wait_linked(node, proc: Process, wanted: dict, timeout: float = 20.0, procs=None):
    """Wait until ``proc``'s log shows its subscriptions taking messages from at least
    ``wanted[topic]`` publishers each (emg_hand_sim.links): the subscriber's own side of
    each link, which the test's view of the graph does not show."""
    from emg_hand_sim.links import missing_links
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
