"""Rate-limited warnings for bad run-time input (pure Python, no rclpy).

A node that receives a stream of bad messages must say so without flooding its log: the
first warning of each kind is emitted at once, later ones at most once per ``period``
seconds (wall clock), with the count of those suppressed in between.
"""
from __future__ import annotations

import time
from typing import Callable


class RateLimitedWarner:
    """Emit ``emit(text)`` at most once per ``period`` seconds for each key."""

    def __init__(self, emit: Callable[[str], None], period: float = 2.0,
                 clock: Callable[[], float] = time.monotonic):
        self._emit = emit
        self._period = period
        self._clock = clock
        self._last: dict[str, float] = {}
        self._suppressed: dict[str, int] = {}
        self.counts: dict[str, int] = {}

    def warn(self, key: str, text: str) -> bool:
        """Count one occurrence of ``key``; return True when a warning was emitted."""
        self.counts[key] = self.counts.get(key, 0) + 1
        now = self._clock()
        last = self._last.get(key)
        if last is not None and now - last < self._period:
            self._suppressed[key] = self._suppressed.get(key, 0) + 1
            return False
        n = self._suppressed.pop(key, 0)
        self._last[key] = now
        self._emit(text + (f" ({n} more like this suppressed)" if n else ""))
        return True


def warner(node, period: float = 2.0) -> RateLimitedWarner:
    """A rate-limited warning channel on a ROS node's logger (``node.get_logger()``)."""
    logger = node.get_logger()
    return RateLimitedWarner(lambda text: logger.warning(text), period=period)
