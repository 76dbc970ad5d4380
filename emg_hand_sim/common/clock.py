"""A node's clock watched (pure Python): whether it went back (its source restarted: a
simulated hand's /clock starting again) and whether it has stopped, judged on the steady
clock. Every node on simulated time checks its clock this way."""
from __future__ import annotations

#: [s] A clock that goes back by more than this has restarted.
CLOCK_BACK_TOLERANCE = 1e-6


class ClockSteps:
    """How far a clock went back between two readings."""

    def __init__(self):
        self.last: float | None = None       # [s] the last reading

    def back(self, now: float) -> float:
        """Take a reading [s]; how far [s] the clock went back since the last one (0 when
        it did not, or by no more than :data:`CLOCK_BACK_TOLERANCE`)."""
        last, self.last = self.last, now
        return last - now if last is not None and now < last - CLOCK_BACK_TOLERANCE else 0.0


class ClockWatch:
    """Whether a node's clock (simulated time) has stopped, judged on the steady clock."""

    def __init__(self, timeout: float):
        self.timeout = timeout           # [s] of steady time without the clock moving
        self.stopped = False
        self._last = None                # (clock time, steady time when it last moved)

    def update(self, clock_now: float, steady_now: float) -> str | None:
        """Take both clocks' readings [s]; "stopped" or "running" when that changes. A
        clock at 0 has not started (simulated time before the first /clock)."""
        if clock_now <= 0.0:
            return None
        if self._last is None or clock_now != self._last[0]:
            self._last = (clock_now, steady_now)
            if self.stopped:
                self.stopped = False
                return "running"
            return None
        if not self.stopped and steady_now - self._last[1] > self.timeout:
            self.stopped = True
            return "stopped"
        return None
