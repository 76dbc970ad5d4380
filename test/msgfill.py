"""Fill any ROS message with random values in every field, and compare field by field."""
from __future__ import annotations

import array
import importlib
import string

import numpy as np

_INT_RANGES = {
    "int8": (-2**7, 2**7 - 1), "uint8": (0, 2**8 - 1), "int16": (-2**15, 2**15 - 1),
    "uint16": (0, 2**16 - 1), "int32": (-2**31, 2**31 - 1), "uint32": (0, 2**32 - 1),
    "int64": (-2**63, 2**63 - 1), "uint64": (0, 2**64 - 1), "octet": (0, 255),
    "byte": (0, 255), "char": (0, 255),
}


def message_class(type_name: str):
    pkg, name = type_name.split("/")[0], type_name.split("/")[-1]
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def random_value(t: str, rng: np.random.Generator):
    if t.startswith("sequence<"):
        inner = t[len("sequence<"):-1].split(",")[0].strip()
        return [random_value(inner, rng) for _ in range(int(rng.integers(1, 5)))]
    if t in ("float", "double", "float64"):
        return float(rng.normal() * 10.0 ** int(rng.integers(-6, 6)))
    if t == "float32":
        return float(np.float32(rng.normal() * 10.0 ** int(rng.integers(-4, 4))))
    if t in ("boolean", "bool"):
        return bool(rng.integers(0, 2))
    if t in ("string", "wstring") or t.startswith("string<"):
        n = int(rng.integers(1, 12))
        return "".join(rng.choice(list(string.ascii_letters + string.digits + "_ -"), n))
    if t in _INT_RANGES:
        lo, hi = _INT_RANGES[t]
        # Stress the extremes too.
        v = [lo, hi, int(rng.integers(0, min(hi, 2**62)))][int(rng.integers(0, 3))]
        return bytes([v]) if t in ("octet", "byte") else v
    if "/" in t:
        return random_message(message_class(t), rng)
    raise NotImplementedError(t)


def random_message(cls, rng: np.random.Generator):
    msg = cls()
    for name, t in cls.get_fields_and_field_types().items():
        value = random_value(t, rng)
        if t == "sequence<float32>":
            value = array.array("f", value)
        elif t == "sequence<double>" or t == "sequence<float64>":
            value = array.array("d", value)
        elif t.startswith("sequence<uint8"):
            value = array.array("B", value)
        setattr(msg, name, value)
    return msg


def differences(a, b, path: str = "") -> list[str]:
    """Every field path where ``a`` and ``b`` differ (empty when equal)."""
    if hasattr(type(a), "get_fields_and_field_types"):
        out = []
        for name in type(a).get_fields_and_field_types():
            out += differences(getattr(a, name), getattr(b, name), f"{path}.{name}")
        return out
    if isinstance(a, (list, tuple, array.array, np.ndarray)):
        a, b = list(a), list(b)
        if len(a) != len(b):
            return [f"{path}: length {len(a)} != {len(b)}"]
        out = []
        for i, (x, y) in enumerate(zip(a, b)):
            out += differences(x, y, f"{path}[{i}]")
        return out
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


def leaf_fields(cls, path: str = "") -> list[str]:
    """Every leaf field path of a message type (to check that a test covers them all)."""
    out = []
    for name, t in cls.get_fields_and_field_types().items():
        inner = t[len("sequence<"):-1] if t.startswith("sequence<") else t
        if "/" in inner:
            out += leaf_fields(message_class(inner), f"{path}.{name}")
        else:
            out.append(f"{path}.{name}")
    return out


def filled_fields(msg, path: str = "") -> set[str]:
    """The leaf field paths (as :func:`leaf_fields` names them) whose value in ``msg``
    differs from its type's default: a message's own leaves, each element's leaves of an
    array of messages, an array of values that is not empty."""
    out = set()
    default = type(msg)()
    for name, t in type(msg).get_fields_and_field_types().items():
        value, where = getattr(msg, name), f"{path}.{name}"
        inner = t[len("sequence<"):-1] if t.startswith("sequence<") else t
        if "/" in inner:
            for element in (value if t.startswith("sequence<") else [value]):
                out |= filled_fields(element, where)
        elif t.startswith("sequence<") or "[" in t:
            if len(value) and differences(list(value), [type(v)() for v in value]) != []:
                out.add(where)
        elif value != getattr(default, name):
            out.add(where)
    return out
