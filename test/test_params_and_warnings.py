"""Start-up parameter validation and rate-limited warnings (pure Python)."""
import math

import pytest

from emg_hand_sim.common.params import Param, ParameterError, check, markdown_table, validate
from emg_hand_sim.common.ratelimit import RateLimitedWarner

SPECS = [
    Param("window_length", 0.2, "s", "analysis window", low=0.01, high=2.0),
    Param("channels", 8, "1", "channel count", low=1, high=64),
    Param("mode", "scenario", "", "intent source", choices=("scenario", "topic")),
    Param("enabled", True, "", "switch"),
    Param("gains", [1.0, 2.0], "1", "per-channel gain", low=0.0, high=10.0, min_len=1, max_len=4),
]


@pytest.mark.parametrize("name,value,expect", [
    ("window_length", -1.0, "window_length' = -1.0 is outside its accepted range: [0.01, 2] s"),
    ("window_length", math.nan, "not finite"),
    ("window_length", "0.2", "not a number"),
    ("channels", 0, "outside its accepted range: [1, 64]"),
    ("channels", 2.5, "not an integer"),
    ("mode", "live", "accepted: one of 'scenario', 'topic'"),
    ("enabled", 1, "not a boolean"),
    ("gains", [], "has 0 elements"),
    ("gains", [1.0, 11.0], "'gains' [1] = 11.0 is outside"),
])
def test_bad_value_names_parameter_and_range(name, value, expect):
    with pytest.raises(ParameterError) as err:
        validate(SPECS, {name: value})
    assert expect in str(err.value)
    assert f"'{name}'" in str(err.value)


def test_good_values_and_defaults():
    got = validate(SPECS, {"window_length": 1, "channels": 4})
    assert got["window_length"] == 1.0 and isinstance(got["window_length"], float)
    assert got["channels"] == 4 and got["mode"] == "scenario" and got["gains"] == [1.0, 2.0]
    assert check(SPECS[0], 2.0) == 2.0  # inclusive bounds


def test_unknown_parameter_rejected():
    with pytest.raises(ParameterError, match="unknown parameter"):
        validate(SPECS, {"window_lenght": 0.2})


def test_markdown_table_lists_every_parameter():
    table = markdown_table(SPECS)
    for p in SPECS:
        assert f"`{p.name}`" in table


def test_rate_limited_warner_suppresses_and_counts():
    now = [0.0]
    out = []
    w = RateLimitedWarner(out.append, period=1.0, clock=lambda: now[0])
    assert w.warn("nan", "NaN in chunk")
    for _ in range(5):
        now[0] += 0.1
        assert not w.warn("nan", "NaN in chunk")
    assert w.warn("size", "wrong size")      # another kind is not held back
    now[0] += 1.0
    assert w.warn("nan", "NaN in chunk")
    assert out == ["NaN in chunk", "wrong size", "NaN in chunk (5 more like this suppressed)"]
    assert w.counts == {"nan": 7, "size": 1}
