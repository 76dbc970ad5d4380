"""What the controller takes of its inputs, and what it says of their coming and going
(pure Python, the core of the ``grasp_controller`` node's input handling).

* :func:`sensing_fault`: what is wrong with a sensing vector (a signal that is not finite
  or outside [-1, 1], a grasp the library lacks), or None.
* :class:`InputWatch`: when the sensing vectors or the hand's joint states stop coming
  (once they have come) and when they come back after that was said: the edges the node
  says, each once per change.
"""
from __future__ import annotations

import math

#: The inputs :class:`InputWatch` follows, and what it says of each going and coming back.
WATCHED = {
    "input": ("no sensing vector for {input_timeout:g} s: starting no new motion, keeping "
              "the grip", "sensing vectors are back: resuming"),
    "state": ("no joint state from the hand for {state_timeout:g} s: closing torques held, "
              "no contact decided, wrist stopped", "joint states from the hand are back: "
                                                   "resuming"),
}


def sensing_fault(signals, grasp: str, grasps) -> tuple[str, str] | None:
    """(kind, what is wrong) with a sensing vector of ``signals`` (H and the wrist's two)
    and ``grasp``, or None when the controller takes it."""
    if not all(math.isfinite(v) for v in signals):
        return "nan", "rejected sensing vector: NaN or infinite signal"
    if any(abs(v) > 1.0 for v in signals):
        return "range", f"rejected sensing vector: signal {tuple(signals)} outside [-1, 1]"
    if grasp and grasp not in grasps:
        return "grasp", (f"rejected sensing vector: unknown grasp '{grasp}'; grasps: "
                         f"{', '.join(grasps)}")
    return None


class InputWatch:
    """The edges of the controller's inputs: an input lost (its timeout passed, once it
    had come) and back again after its loss was said."""

    def __init__(self, params):
        self.lines = {key: (lost.format(input_timeout=params.input_timeout,
                                        state_timeout=params.state_timeout), back)
                      for key, (lost, back) in WATCHED.items()}
        self._missing: dict[str, bool] = {}
        self._said_lost: set[str] = set()

    def changes(self, missing: dict, heard: dict) -> list[tuple[str, str, str]]:
        """(key, "lost" or "back", the line) for each input whose state changed: ``missing``
        whether each is missing now, ``heard`` whether it ever came."""
        out = []
        for key, now in missing.items():
            if now == self._missing.get(key):
                continue
            self._missing[key] = now
            lost, back = self.lines[key]
            if now and heard[key]:
                out.append((key, "lost", lost))
            elif not now and key in self._said_lost:
                out.append((key, "back", back))
                self._said_lost.discard(key)
        return out

    def said_lost(self, key: str) -> None:
        """The loss of ``key`` was said (a rate-limited channel may not have said it)."""
        self._said_lost.add(key)
