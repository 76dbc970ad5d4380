"""Whether a message derived from EMG is fresh enough to act on, judged by the EMG's own
time (pure Python, no rclpy).

A stage that decides (the classifier on features, the controller on sensing vectors)
compares each message's stamp (the end of the EMG window it comes from) with its own
clock when it takes the message. A node that was stopped (SIGSTOP, a swap storm, a
debugger) and runs again delivers its whole backlog at once, each message on time by
its arrival and seconds old by its EMG: acting on it would carry out what the user meant
seconds ago and may no longer mean. So a message whose EMG is older than the bound is
not acted on:

* ``fresh``: ``-bound <= age <= bound`` (a stamp slightly ahead is the clocks' jitter
  between processes: simulated time reaches each node on its own ``/clock``);
* ``stale``: ``age > bound``: a backlog, or a pipeline that lags its EMG;
* ``ahead``: ``age < -bound``: a stamp of a clock that has since gone back (the
  simulator restarted) or of another clock;
* ``other_clock``: ``|age| > OTHER_CLOCK``: the stamp is on another clock altogether
  (simulated time against wall time, which differ by decades): a node started without
  ``use_sim_time`` in a graph on simulated time, or the other way round;
* ``no_clock``: the receiver's clock has not started (simulated time before its first
  ``/clock``): nothing is acted on yet, and nothing is said.
"""
from __future__ import annotations

#: [s] The default stale bound: the delay budget of a myoelectric hand (125 ms from the
#: EMG to the actuators, Farrell and Weir 2007) twice over, so that a loaded machine's
#: lag is not taken for a backlog (docs/controller.md).
STALE_AFTER = 0.25
#: [s] A stamp this far from the receiver's clock is on another clock: simulated time
#: starts at 0, wall time is over 50 years since 1970.
OTHER_CLOCK = 86400.0

FRESH, STALE, AHEAD, OTHER, NO_CLOCK = "fresh", "stale", "ahead", "other_clock", "no_clock"


def on_another_clock(stamp: float, now: float) -> bool:
    """Whether a stamp [s] is on another clock than ``now`` [s] (a day or more apart)."""
    return abs(now - stamp) > OTHER_CLOCK


class Freshness:
    """Judges messages by the age of their EMG; remembers whether the last one was not
    fresh (``stale``) and its age."""

    def __init__(self, bound: float):
        if not bound > 0.0:
            raise ValueError(f"the stale bound must be positive, not {bound!r}")
        self.bound = bound          # [s]
        self.stale = False          # the last message judged was not fresh
        self.age = 0.0              # [s] the last message's age
        self.rejected = 0           # messages not fresh, in all
        self.changed = False        # the last message judged changed ``stale``
        self._other_said = False

    def judge(self, stamp: float, now: float) -> str:
        """The verdict on a message stamped ``stamp`` [s] taken at ``now`` [s] (both on
        the receiver's clock, if the graph is set up right)."""
        age = self.age = now - stamp
        if now <= 0.0:
            verdict = NO_CLOCK
        elif on_another_clock(stamp, now):
            verdict = OTHER
        elif age > self.bound:
            verdict = STALE
        elif age < -self.bound:
            verdict = AHEAD
        else:
            verdict = FRESH
        self.stale = verdict != FRESH
        self.rejected += self.stale
        return verdict

    def take(self, stamp: float, now: float, what: str, say) -> bool:
        """Judge a message ``what`` (:meth:`judge`), say why it is not acted on through
        ``say(verdict, line)`` when :meth:`report` has a line, and return whether it is
        fresh; ``changed`` says whether ``stale`` changed with it."""
        was_stale = self.stale
        verdict = self.judge(stamp, now)
        said = self.report(verdict, what)
        if said:
            say(verdict, said)
        self.changed = self.stale != was_stale
        return not self.stale

    def report(self, verdict: str, what: str) -> str | None:
        """What to say of a message ``what`` judged ``verdict``: nothing when it is fresh
        or the clock has not started, the other clock once only, the rest each time (the
        caller rate-limits it)."""
        if verdict in (FRESH, NO_CLOCK) or (verdict == OTHER and self._other_said):
            return None
        self._other_said |= verdict == OTHER
        return self.explain(verdict, what)

    def explain(self, verdict: str, what: str) -> str:
        """One line saying why a message ``what`` (e.g. 'sensing vector') is not acted
        on."""
        if verdict == OTHER:
            return (f"{what} stamped {-self.age:+.0f} s from this node's clock: it is on "
                    f"another clock; start every node with the same use_sim_time "
                    f"(true in a graph on simulated time); not acted on")
        if verdict == STALE:
            return (f"{what} {self.age:.3f} s old by its EMG (more than stale_after "
                    f"{self.bound:g} s; a stalled node's backlog): not acted on")
        return (f"{what} stamped {-self.age:.3f} s ahead of this node's clock (more than "
                f"stale_after {self.bound:g} s; its clock went back): not acted on")
