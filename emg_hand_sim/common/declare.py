"""A node's parameters declared from their specifications (rclpy): read-only, with their
ranges, checked (:mod:`emg_hand_sim.common.params`); a value given for a parameter the
node does not have refused.
"""
from __future__ import annotations

from typing import Iterable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from emg_hand_sim.common.params import Param, ParameterError, check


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
