"""Who owns the raw-EMG stream (pure Python): one source at a time, by a rule a user can
state.

Every chunk names its source (``EmgRaw.source``: the publishing node's fully qualified
name, the same when a driver restarts). The features node takes chunks of one source,
the stream's owner:

* With ``owner`` set (a parameter), only that source's chunks are taken, ever.
* Without it, the first source heard owns the stream. Another source's chunks are
  ignored, said at WARN (rate-limited), for as long as the owner
  keeps publishing. Once the owner has been silent for ``owner_timeout`` seconds (steady
  time: a driver that died, a device unplugged), the next source heard takes the stream
  over, said at WARN; its stream starts afresh.

A driver that restarts publishes under the same name and stays the owner: the stream's
continuity rules (:mod:`emg_classifier.stream`) then take its new sequence as a new
stream. Ignored chunks are dropped at once: a flood of another source costs its
messages' handling and no memory.
"""
from __future__ import annotations

TAKEN, IGNORED, TAKEN_OVER = "taken", "ignored", "taken_over"


class StreamOwner:
    """Admits chunks of the owner's source; says when the owner changes."""

    def __init__(self, owner: str = "", owner_timeout: float = 1.0):
        if not owner_timeout > 0.0:
            raise ValueError(f"owner_timeout must be positive, not {owner_timeout!r}")
        self.fixed = bool(owner)            # the owner is named: never another
        self.owner: str | None = owner or None
        self.owner_timeout = owner_timeout  # [s]
        self.last_heard: float | None = None  # [s] steady time of the owner's last chunk
        self.previous: str | None = None    # the owner before the last take-over
        self.ignored = 0                    # chunks ignored, in all

    def admit(self, source: str, now: float) -> str:
        """``taken`` (the owner's chunk), ``taken_over`` (a new owner, this chunk its
        first) or ``ignored``, for a chunk of ``source`` received at ``now`` [s, steady
        time]."""
        if self.owner is None:
            self.owner, self.last_heard = source, now
            return TAKEN
        if source == self.owner:
            self.last_heard = now
            return TAKEN
        if not self.fixed and (self.last_heard is None
                               or now - self.last_heard > self.owner_timeout):
            self.previous, self.owner, self.last_heard = self.owner, source, now
            return TAKEN_OVER
        self.ignored += 1
        return IGNORED

    def explain(self, verdict: str, source: str) -> str:
        """The line that says an ignored chunk's or a take-over's reason."""
        if verdict == TAKEN_OVER:
            return (f"raw EMG source {source!r} takes the stream over: its owner "
                    f"{self.previous!r} has been silent for more than owner_timeout "
                    f"{self.owner_timeout:g} s; its windows start afresh")
        rule = ("the parameter owner names it" if self.fixed else
                f"it publishes; another source takes over once it is silent for "
                f"owner_timeout {self.owner_timeout:g} s")
        return (f"ignored raw EMG from {source!r}: the stream's owner is {self.owner!r} "
                f"({rule}); {self.ignored} chunks of other sources ignored in all")
