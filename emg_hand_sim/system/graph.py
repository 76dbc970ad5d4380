"""The one runner of node graphs: installed executables as processes, for the main job,
the benchmarks and the tests.

Each process runs an executable from ``install/myo_hand/lib/myo_hand`` (what ``ros2 run
myo_hand <name>`` runs) in a session of its own, with its output in a log file, and
localhost-only DDS discovery; :meth:`Graph.stop_all` ends every process the graph
started, also when its caller fails. Processes may run at a nice value or at SCHED_FIFO
(:mod:`emg_hand_sim.system.scheduling`). Imports no rclpy.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml

from emg_hand_sim.common.discovery import missing_links
from emg_hand_sim.common.paths import PACKAGE
from emg_hand_sim.system.scheduling import child_setup


#: Fast DDS's transports, and the graph's choice: UDP on loopback only. With its shared
#: memory transport, a node restarted after a kill -9 at times matched its publishers and
#: never received a message from them (a grasp controller restarted in Hold stayed
#: without input), as Fast DDS's own issue tracker reports of shared memory after a crash.
TRANSPORTS, UDP_ONLY = "FASTDDS_BUILTIN_TRANSPORTS", "UDPv4"


def isolate_discovery() -> None:
    """Localhost-only DDS discovery (Fast DDS over UDP) on a domain of this run's own,
    unless the environment already says otherwise (tools/bootstrap.sh does). Call before
    rclpy loads or a node starts."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 90 + 5))
    os.environ.setdefault(TRANSPORTS, UDP_ONLY)


def install_prefix() -> Path:
    """The package's install prefix (``install/myo_hand`` after colcon build)."""
    from ament_index_python import get_package_prefix
    return Path(get_package_prefix(PACKAGE))


def executable(name: str) -> Path:
    """The path of an installed executable, where ``ros2 run myo_hand <name>`` finds it."""
    path = install_prefix() / "lib" / PACKAGE / name
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f"{path} is not an installed executable (colcon build?)")
    return path


def share(*parts: str) -> Path:
    """A path in the package's installed share folder."""
    return install_prefix() / "share" / PACKAGE / Path(*parts)


def process_env(ros_home: Path) -> dict:
    """The environment of every process of a graph: localhost-only discovery over UDP, log
    lines that reach their file at once (a graph's start waits for some of them), and the
    graph's own ``ROS_HOME`` (what its nodes keep between restarts, such as the grasp
    controller's resume file, belongs to this graph alone)."""
    env = dict(os.environ)
    env["ROS_HOME"] = str(ros_home)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault(TRANSPORTS, UDP_ONLY)
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "0")
    return env


class NodeProcess:
    """One process of a graph, its output in ``log``."""

    def __init__(self, name: str, cmd: list, log: Path, nice: int = 0, priority: int = 0):
        self.name, self.log = name, Path(log)
        with open(self.log, "wb") as fh:
            self.popen = subprocess.Popen(cmd, env=process_env(self.log.parent / "ros_home"),
                                          stdout=fh,
                                          stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                          start_new_session=True,
                                          preexec_fn=child_setup(nice, priority))

    def output(self) -> str:
        """What the process has written so far."""
        try:
            return self.log.read_text(errors="replace")
        except FileNotFoundError:
            return ""

    def alive(self) -> bool:
        """Whether the process still runs."""
        return self.popen.poll() is None

    def wait_exit(self, timeout: float) -> int:
        """Wait for the process to end; its exit code."""
        return self.popen.wait(timeout=timeout)

    def stop(self, timeout: float = 15.0) -> int | None:
        """SIGINT to its process group, SIGKILL after ``timeout`` s; its exit code."""
        if self.alive():
            try:
                os.killpg(self.popen.pid, signal.SIGINT)
                self.popen.wait(timeout=timeout)
            except (subprocess.TimeoutExpired, ProcessLookupError):
                try:
                    os.killpg(self.popen.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                self.popen.wait(timeout=timeout)
        return self.popen.returncode


class Graph:
    """The processes of one run, their logs in ``workdir``."""

    def __init__(self, workdir: Path):
        self.workdir = Path(workdir)
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.procs: list[NodeProcess] = []

    def ros_args(self, exe: str, params: dict | None, params_files, remap: dict | None,
                 node_name: str | None) -> list:
        """``--ros-args`` for parameter files, parameters (written to a file) and remaps."""
        args = []
        for f in params_files:
            args += ["--params-file", str(f)]
        if params:
            f = self.workdir / f"params_{len(self.procs)}_{exe}.yaml"
            f.write_text(yaml.safe_dump({node_name or "/**": {"ros__parameters": params}}))
            args += ["--params-file", str(f)]
        for k, v in (remap or {}).items():
            args += ["-r", f"{k}:={v}"]
        return ["--ros-args"] + args if args else []

    def start(self, exe: str, params: dict | None = None, params_files=(),
              remap: dict | None = None, node_name: str | None = None,
              args: list | None = None, python_script: Path | None = None,
              nice: int = 0, priority: int = 0, log_name: str | None = None) -> NodeProcess:
        """Start an installed executable (or a Python script, for test helpers) with its
        parameters; ``args`` go before ``--ros-args`` (they may hold ``--ros-args``)."""
        head = ([sys.executable, str(python_script)] if python_script is not None
                else [str(executable(exe))])
        cmd = head + list(args or []) + self.ros_args(exe, params, params_files, remap,
                                                      node_name)
        log = self.workdir / (log_name or f"{len(self.procs):02d}_{exe}.log")
        proc = NodeProcess(exe, cmd, log, nice, priority)
        self.procs.append(proc)
        return proc

    def stop_all(self, last: tuple = ()) -> None:
        """Stop every process, newest first; those named in ``last`` after the others,
        in that order."""
        ordered = [p for p in reversed(self.procs) if p.name not in last]
        ordered += [p for name in last for p in self.procs if p.name == name]
        for proc in ordered:
            proc.stop()

    def report(self) -> str:
        """The tail of every process's output, for a failing test's message."""
        out = []
        for p in self.procs:
            out.append(f"----- {p.name} (exit {p.popen.returncode}) -----\n"
                       f"{p.output()[-4000:]}")
        return "\n".join(out)


def wait_for_links(procs, wanted: dict, timeout: float = 60.0) -> None:
    """Wait until each process's log shows its inputs linked (name -> {topic: publishers},
    :mod:`emg_hand_sim.common.discovery`); fail naming what is missing, or the process
    that exited."""
    by_name = {p.name: p for p in procs}
    deadline = time.monotonic() + timeout
    while True:
        missing = {}
        for name, links in wanted.items():
            p = by_name[name]
            if not p.alive():
                raise RuntimeError(f"{name} exited early; see {p.log}")
            gap = missing_links(p.output(), links)
            if gap:
                missing[name] = gap
        if not missing:
            return
        if time.monotonic() > deadline:
            raise RuntimeError(f"the graph's links did not come up within {timeout:g} s: "
                               f"missing (publishers seen) {missing}")
        time.sleep(0.1)
