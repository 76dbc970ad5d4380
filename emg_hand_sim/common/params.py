"""Parameter specifications shared by every node: name, default, unit, accepted range.

The node shells declare their ROS parameters from these specifications and validate the
values they were started with through :func:`validate`, so that a bad value fails at
start-up with a message naming the parameter and its accepted range. Pure Python: no
rclpy here, so the validation is tested directly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence


class ParameterError(ValueError):
    """A parameter value outside its accepted range or of the wrong type."""


@dataclass(frozen=True)
class Param:
    """One node parameter.

    ``low``/``high`` bound numbers (inclusive), ``choices`` lists accepted strings,
    ``min_len``/``max_len`` bound the length of list parameters, and ``low``/``high``
    then apply to every element.
    """

    name: str
    default: Any
    unit: str
    description: str
    low: float | None = None
    high: float | None = None
    choices: Sequence[str] | None = None
    min_len: int | None = None
    max_len: int | None = None

    def accepted(self) -> str:
        """Human-readable accepted range, as the start-up error states it."""
        parts = []
        if self.choices is not None:
            parts.append("one of " + ", ".join(repr(c) for c in self.choices))
        if self.low is not None or self.high is not None:
            lo = "-inf" if self.low is None else _fmt(self.low)
            hi = "inf" if self.high is None else _fmt(self.high)
            parts.append(f"[{lo}, {hi}]" + (f" {self.unit}" if self.unit not in ("", "1") else ""))
        if self.min_len is not None or self.max_len is not None:
            parts.append(
                f"length {self.min_len or 0}..{'any' if self.max_len is None else self.max_len}")
        if not parts:
            parts.append(type(self.default).__name__)
        return "; ".join(parts)


def _fmt(x: float) -> str:
    return repr(x) if isinstance(x, int) else f"{x:g}"


def _check_number(p: Param, value: Any, what: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(
            f"parameter '{p.name}' {what}= {value!r} is not a number; accepted: {p.accepted()}")
    integer = isinstance(p.default, int) and not isinstance(p.default, bool)
    if integer and not isinstance(value, int):
        raise ParameterError(
            f"parameter '{p.name}' {what}= {value!r} is not an integer; accepted: {p.accepted()}")
    if not math.isfinite(value):
        raise ParameterError(f"parameter '{p.name}' {what}= {value!r} is not finite; "
                             f"accepted: {p.accepted()}")
    if (p.low is not None and value < p.low) or (p.high is not None and value > p.high):
        raise ParameterError(f"parameter '{p.name}' {what}= {value!r} is outside its accepted "
                             f"range: {p.accepted()}")


def check(p: Param, value: Any) -> Any:
    """Return ``value`` if ``p`` accepts it, else raise :class:`ParameterError`."""
    d = p.default
    if isinstance(d, bool):
        if not isinstance(value, bool):
            raise ParameterError(f"parameter '{p.name}' = {value!r} is not a boolean (true/false)")
        return value
    if isinstance(d, str):
        if not isinstance(value, str):
            raise ParameterError(f"parameter '{p.name}' = {value!r} is not a string")
        if p.choices is not None and value not in p.choices:
            raise ParameterError(f"parameter '{p.name}' = {value!r} is not accepted; "
                                 f"accepted: {p.accepted()}")
        return value
    if isinstance(d, (list, tuple)):
        if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
            raise ParameterError(f"parameter '{p.name}' = {value!r} is not a list")
        n = len(value)
        if (p.min_len is not None and n < p.min_len) or (p.max_len is not None and n > p.max_len):
            raise ParameterError(
                f"parameter '{p.name}' has {n} elements; accepted: {p.accepted()}")
        for i, v in enumerate(value):
            if p.choices is not None:
                if v not in p.choices:
                    raise ParameterError(f"parameter '{p.name}'[{i}] = {v!r} is not accepted; "
                                         f"accepted: {p.accepted()}")
            elif isinstance(v, str):
                pass
            else:
                _check_number(p, v, f"[{i}] ")
        return list(value)
    _check_number(p, value, "")
    return float(value) if isinstance(d, float) else value


def validate(specs: Iterable[Param], values: Mapping[str, Any]) -> dict[str, Any]:
    """Check every value against its spec; missing values take the default.

    Raises :class:`ParameterError` for the first bad value, and for names no spec knows.
    """
    specs = list(specs)
    known = {p.name for p in specs}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ParameterError(f"unknown parameter(s) {', '.join(unknown)}; known: "
                             f"{', '.join(sorted(known))}")
    out = {}
    for p in specs:
        out[p.name] = check(p, values.get(p.name, p.default))
    return out


def markdown_table(specs: Iterable[Param]) -> str:
    """The parameter table of one node (docs/parameters.md)."""
    rows = ["| parameter | default | unit | accepted | meaning |", "|---|---|---|---|---|"]
    for p in specs:
        rows.append(f"| `{p.name}` | `{p.default!r}` | {p.unit or '-'} | {p.accepted()} | "
                    f"{p.description} |")
    return "\n".join(rows)
