"""A node executable's start-up and exit (rclpy), modelled on the rclpy examples: its
command line and parameter files checked, rclpy initialised (on loopback where discovery
is localhost-only), the node built and spun, shut down cleanly on Ctrl-C or SIGTERM; a
bad parameter, argument or parameter file is one line and exit code 2.
"""
from __future__ import annotations

import os
import signal
import sys
import time
from typing import Callable

import rclpy
import rclpy.executors
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from emg_hand_sim.common.files import FileFault, load_yaml
from emg_hand_sim.common.loopback import bind_to_loopback
from emg_hand_sim.common.params import ParameterError


def _finish(node) -> None:
    """Let the node close what it holds (files, simulators), destroy it, shut down."""
    if node is not None:
        closer = getattr(node, "close", None)
        if closer is not None:
            closer()
        node.destroy_node()
    rclpy.try_shutdown()


def describe_scheduling() -> str:
    """This process's CPU scheduling, as its start-up log line says it: a real-time policy
    (e.g. from ``chrt -f 10`` or ``ros2 run --prefix 'chrt -f 10'``) with its priority, or
    the default with its nice value."""
    try:
        policy = os.sched_getscheduler(0)
    except (AttributeError, OSError):
        return "scheduling: unknown"
    names = {getattr(os, n): n for n in ("SCHED_OTHER", "SCHED_FIFO", "SCHED_RR",
                                         "SCHED_BATCH", "SCHED_IDLE") if hasattr(os, n)}
    if policy in (getattr(os, "SCHED_FIFO", -1), getattr(os, "SCHED_RR", -1)):
        return f"scheduling: {names[policy]} priority {os.sched_getparam(0).sched_priority}"
    return f"scheduling: {names.get(policy, policy)}, nice {os.nice(0)}"


class BadArguments(Exception):
    """The node's command line or parameter files cannot be read (rclpy.init refused them)."""


def check_params_files(args) -> None:
    """Each ``--params-file`` of ``args`` read as YAML, before rcl reads it (rcl says its
    refusal in a line of its own, and a second one from rclpy); :class:`BadArguments`
    naming the file and what is wrong in it."""
    args = list(args or [])
    for flag, path in zip(args, args[1:]):
        if flag != "--params-file":
            continue
        try:
            load_yaml(path, "parameter file")
        except FileFault as exc:
            raise BadArguments(str(exc)) from None


def init(args, **kwargs) -> None:
    """``rclpy.init``, its refusal of the arguments (e.g. a parameter file that is not
    YAML, checked first by :func:`check_params_files`) as :class:`BadArguments` with
    rcl's first line."""
    check_params_files(args)
    bind_to_loopback()
    try:
        rclpy.init(args=args, **kwargs)
    except RuntimeError as exc:           # rclpy's RCLError
        raise BadArguments(str(exc).splitlines()[0]) from None


def _serve(factory: Callable[[], Node], spin: Callable[[Node], None]) -> int:
    """Build the node and ``spin`` it; exit code 2 on a bad parameter. A shutdown (Ctrl-C,
    SIGTERM) while the executor was taking a message makes rclpy raise from the taking,
    not ExternalShutdownException: only then is a RuntimeError one."""
    node = None
    code = 0
    try:
        node = factory()
        node.get_logger().info(describe_scheduling())
        spin(node)
    except ParameterError as exc:
        rclpy.logging.get_logger("myo_hand").fatal(f"bad parameter: {exc}")
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        if rclpy.ok():
            raise
    finally:
        _finish(node)
    return code


def run(factory: Callable[[], Node], args=None) -> int:
    """Initialise rclpy, build the node, spin until shutdown; exit code 2 on bad parameters."""
    init(args)
    # SIGTERM (as sent by process supervisors and the test harness) shuts down like Ctrl-C.
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    return _serve(factory, rclpy.spin)


def run_draining(factory: Callable[[], Node], args=None, quiet_period: float = 0.3,
                 max_drain: float = 3.0) -> int:
    """Like :func:`run`, but on SIGINT/SIGTERM first handles every message still queued
    (until none arrived for ``quiet_period`` s, at most ``max_drain`` s when publishers
    keep going), then closes the node: for the recorder, which must not lose what was
    already delivered to it."""
    from rclpy.signals import SignalHandlerOptions
    init(args, signal_handler_options=SignalHandlerOptions.NO)
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    return _serve(factory, lambda node: _drain(node, stop, quiet_period, max_drain))


def _drain(node: Node, stop: list, quiet_period: float, max_drain: float) -> None:
    """Spin ``node`` until ``stop`` fills, then until nothing more comes."""
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(node)
    while not stop:
        executor.spin_once(timeout_sec=0.1)
    last = time.monotonic()
    drain_end = last + max_drain
    while time.monotonic() - last < quiet_period and time.monotonic() < drain_end:
        before = getattr(node, "received", None)
        executor.spin_once(timeout_sec=0.02)
        if getattr(node, "received", None) != before:
            last = time.monotonic()


def main_for(factory: Callable[[], Node], draining: bool = False) -> None:
    """The node executable's ``main``: run the node, exit with its code (2: a bad
    parameter, argument or parameter file, said in one line)."""
    try:
        code = (run_draining if draining else run)(factory, args=sys.argv)
    except BadArguments as exc:
        print(f"[FATAL] [myo_hand]: bad arguments: {exc}", file=sys.stderr)
        code = 2
    sys.exit(code)
