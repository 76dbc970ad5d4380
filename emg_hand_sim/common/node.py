"""What every node shell shares (rclpy): parameters, logged input links, warnings, start-up.

Modelled on the rclpy examples: a node class that declares its parameters and wires
publishers and subscriptions, and a ``main`` that initialises rclpy, spins and shuts
down cleanly on Ctrl-C or SIGTERM.
"""
from __future__ import annotations

import os
import signal
import sys
import time
from typing import Callable, Iterable

import rclpy
import rclpy.executors
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from emg_hand_sim.common.discovery import link_line
from emg_hand_sim.common.files import FileFault, load_yaml
from emg_hand_sim.common.loopback import bind_to_loopback
from emg_hand_sim.common.params import Param, ParameterError, check
from emg_hand_sim.common.ratelimit import RateLimitedWarner


class _InputLinks:
    """Polls the subscriptions' matched publisher counts on a steady-clock timer (it runs
    before a node on simulated time has a clock) and logs each change
    (:mod:`emg_hand_sim.common.discovery`). Polled, not a matched-event handler per
    subscription: each handler is one more waitable that the executor sets up in every
    wait, before every callback of the node.

    A stream subscription (``silent_after``) that has a matched publisher and has taken no
    message at all in ``silent_after`` seconds is created anew, at WARN: a subscriber of a
    node restarted after a kill -9 was seen to match its publisher and take nothing from
    it (the publisher's other readers being served). A new subscription is matched
    afresh; while it takes nothing, it is created anew after twice as long each time, up
    to :attr:`MAX_SILENCE`. One that has taken a message is never replaced: a stream that
    stalls later (its publisher's, or a reliable repair of lost datagrams) would lose what
    the old subscription had yet to deliver."""

    PERIOD = 0.25        # [s]
    MAX_SILENCE = 60.0   # [s] the longest wait between two subscriptions anew

    def __init__(self, node: Node):
        self._node = node
        self._links = []
        self._timer = node.create_timer(self.PERIOD, self.poll,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    def add(self, link: "_Link") -> None:
        self._links.append(link)

    def poll(self) -> None:
        now = time.monotonic()
        for link in self._links:
            n = link.sub.get_publisher_count()
            if n != link.count:
                link.count = n
                self._node.get_logger().info(link_line(link.name, n))
            if link.silent(now):
                self._node.get_logger().warning(
                    f"no message on {link.name} for {now - link.since:.1f} s from {n} "
                    f"matched publisher(s): subscribing to it anew")
                link.subscribe_anew(now, self.MAX_SILENCE)


class _Link:
    """One logged subscription: its topic, its matched publisher count as last logged,
    and for a stream, since when it waits for its first message."""

    def __init__(self, node: Node, msg_type, topic: str, callback, qos, silent_after, kwargs):
        self.node, self.name, self.count = node, node.resolve_topic_name(topic), 0
        self.since, self.taken = time.monotonic(), False    # waiting since
        self.wait = silent_after
        take = callback if silent_after is None else self._take
        self._create = lambda: node.create_subscription(msg_type, topic, take, qos, **kwargs)
        self._callback = callback
        self.sub = self._create()

    def _take(self, msg) -> None:
        self.taken = True
        self._callback(msg)

    def silent(self, now: float) -> bool:
        """A stream's subscription with a matched publisher that has taken nothing in
        its wait."""
        return (self.wait is not None and not self.taken and self.count > 0
                and now - self.since > self.wait)

    def subscribe_anew(self, now: float, longest: float) -> None:
        """The subscription replaced by a new one; the next wait twice as long."""
        old, self.sub = self.sub, self._create()
        self.node.destroy_subscription(old)
        self.since, self.count = now, 0
        self.wait = min(2.0 * self.wait, longest)


def linked_subscription(node: Node, msg_type, topic: str, callback, qos,
                        silent_after: float | None = None, **kwargs):
    """``node.create_subscription`` whose link is logged: each change in the number of
    publishers the subscription takes messages from, at INFO
    (:mod:`emg_hand_sim.common.discovery`), the subscriber's own view of its link, which
    whoever starts the graph waits for. For a stream (``silent_after`` [s]), the
    subscription is created anew while it has taken nothing that long from a matched
    publisher (:class:`_InputLinks`); the node then holds no handle to it."""
    links = getattr(node, "_input_links", None)
    if links is None:
        links = node._input_links = _InputLinks(node)
    link = _Link(node, msg_type, topic, callback, qos, silent_after, kwargs)
    links.add(link)
    return link.sub if silent_after is None else None


def declare_validated(node: Node, specs: Iterable[Param]) -> dict:
    """Declare every parameter of ``specs`` on ``node`` and return validated values.

    Raises :class:`ParameterError` naming the parameter and its accepted range.
    """
    values = {}
    for p in specs:
        desc = ParameterDescriptor(description=f"{p.description} [{p.unit or '-'}]",
                                   read_only=True)
        is_num = isinstance(p.default, (int, float)) and not isinstance(p.default, bool)
        if is_num and p.low is not None and p.high is not None:
            if isinstance(p.default, int):
                desc.integer_range = [IntegerRange(from_value=int(p.low), to_value=int(p.high))]
            else:
                desc.floating_point_range = [FloatingPointRange(
                    from_value=float(p.low), to_value=float(p.high))]
        try:
            value = node.declare_parameter(p.name, p.default, desc).value
        except ParameterError:
            raise
        except Exception as exc:  # rclpy's own range / type check
            raise ParameterError(f"parameter '{p.name}': {exc}; accepted: {p.accepted()}") from exc
        values[p.name] = check(p, value)
    refuse_undeclared(node)
    return values


def refuse_undeclared(node: Node) -> None:
    """Raise :class:`ParameterError` for a value given to ``node`` (``-p``, a params file)
    that names no parameter it declared: a misspelt name would otherwise be ignored in
    silence, and the node would run on the default. rclpy keeps the given values in the
    node's ``_parameter_overrides`` (it has no public accessor for them)."""
    given = getattr(node, "_parameter_overrides", {})
    unknown = sorted(n for n in given if not node.has_parameter(n)
                     and not n.startswith("qos_overrides."))
    if unknown:
        known = sorted(node._parameters)
        raise ParameterError(f"no parameter {', '.join(repr(n) for n in unknown)} in "
                             f"{node.get_name()}; its parameters: {', '.join(known)}")


def parse_wait_topics(items) -> list[tuple[str, int]]:
    """The 'topic:count' items of a wait_for_topics parameter."""
    out = []
    for item in items:
        if not item:
            continue
        topic, _, count = item.rpartition(":")
        if not topic or not count.isdigit():
            raise ParameterError(f"parameter 'wait_for_topics': '{item}' is not 'topic:count'")
        out.append((topic, int(count)))
    return out


def warner(node: Node, period: float = 2.0) -> RateLimitedWarner:
    """A rate-limited warning channel on the node's logger."""
    logger = node.get_logger()
    return RateLimitedWarner(lambda text: logger.warning(text), period=period)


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


def run(factory: Callable[[], Node], args=None) -> int:
    """Initialise rclpy, build the node, spin until shutdown; exit code 2 on bad parameters."""
    init(args)
    # SIGTERM (as sent by process supervisors and the test harness) shuts down like Ctrl-C.
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    node = None
    code = 0
    try:
        node = factory()
        node.get_logger().info(describe_scheduling())
        rclpy.spin(node)
    except ParameterError as exc:
        rclpy.logging.get_logger("myo_hand").fatal(f"bad parameter: {exc}")
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # A shutdown (Ctrl-C, SIGTERM) while the executor was taking a message: rclpy
        # raises from the taking, not ExternalShutdownException. Only then it is one.
        if rclpy.ok():
            raise
    finally:
        _finish(node)
    return code


def run_draining(factory: Callable[[], Node], args=None, quiet_period: float = 0.3,
                 max_drain: float = 3.0) -> int:
    """Like :func:`run`, but on SIGINT/SIGTERM first handles every message still queued
    (until none arrived for ``quiet_period`` s, at most ``max_drain`` s when publishers
    keep going), then closes the node: for the recorder, which must not lose what was
    already delivered to it."""
    import time
    from rclpy.signals import SignalHandlerOptions
    init(args, signal_handler_options=SignalHandlerOptions.NO)
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    node = None
    code = 0
    try:
        node = factory()
        node.get_logger().info(describe_scheduling())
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
    except ParameterError as exc:
        rclpy.logging.get_logger("myo_hand").fatal(f"bad parameter: {exc}")
        code = 2
    finally:
        _finish(node)
    return code


def main_for(factory: Callable[[], Node], draining: bool = False) -> None:
    """The node executable's ``main``: run the node, exit with its code (2: a bad
    parameter, argument or parameter file, said in one line)."""
    try:
        code = (run_draining if draining else run)(factory, args=sys.argv)
    except BadArguments as exc:
        print(f"[FATAL] [myo_hand]: bad arguments: {exc}", file=sys.stderr)
        code = 2
    sys.exit(code)
