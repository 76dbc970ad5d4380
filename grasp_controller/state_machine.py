"""The hand opening/closing state machine of Peerdeman et al., Fig. 3 (pure Python).

The user moves between states with one signal, H (negative opens, positive closes);
``Closing`` goes on by itself until an open signal or a contact; states drawn with a
dashed border (``Extend``, ``Squeeze``, and the ``Opening`` the figure implies) are left
automatically when no signal comes. Inputs, one per update:

* ``OPEN``: H < -threshold;  ``CLOSE``: H > threshold;  ``NONE``: |H| <= threshold;
* ``CONTACT``: the closing digits reached the object;  ``LOST``: contact was lost;
* ``GRASP``: another grasp type was selected.

Every row of :data:`TRANSITIONS` is traced to the paper in :data:`REASONS` (and in
docs/controller.md's table). Guards: no ``Closing`` without a selected grasp; a grasp change only
while the hand is open (``Neutral``, ``Extend``, ``Opening``).
"""
from __future__ import annotations

from enum import IntEnum


class State(IntEnum):
    # Values are the ControllerState message constants.
    NEUTRAL = 0
    CLOSING = 1
    HOLD = 2
    EXTEND = 3
    SQUEEZE = 4
    OPENING = 5

    @property
    def title(self) -> str:
        return self.name.capitalize()


class Input(IntEnum):
    OPEN = 0
    CLOSE = 1
    NONE = 2
    CONTACT = 3
    LOST = 4
    GRASP = 5


TRANSITIONS: dict[tuple[State, Input], State] = {
    # Neutral
    (State.NEUTRAL, Input.OPEN): State.EXTEND,
    (State.NEUTRAL, Input.CLOSE): State.CLOSING,
    (State.NEUTRAL, Input.NONE): State.NEUTRAL,
    (State.NEUTRAL, Input.CONTACT): State.NEUTRAL,
    (State.NEUTRAL, Input.LOST): State.NEUTRAL,
    (State.NEUTRAL, Input.GRASP): State.NEUTRAL,
    # Closing
    (State.CLOSING, Input.OPEN): State.NEUTRAL,
    (State.CLOSING, Input.CLOSE): State.CLOSING,
    (State.CLOSING, Input.NONE): State.CLOSING,
    (State.CLOSING, Input.CONTACT): State.HOLD,
    (State.CLOSING, Input.LOST): State.CLOSING,
    (State.CLOSING, Input.GRASP): State.CLOSING,
    # Hold
    (State.HOLD, Input.OPEN): State.OPENING,
    (State.HOLD, Input.CLOSE): State.SQUEEZE,
    (State.HOLD, Input.NONE): State.HOLD,
    (State.HOLD, Input.CONTACT): State.HOLD,
    (State.HOLD, Input.LOST): State.CLOSING,
    (State.HOLD, Input.GRASP): State.HOLD,
    # Squeeze
    (State.SQUEEZE, Input.OPEN): State.OPENING,
    (State.SQUEEZE, Input.CLOSE): State.SQUEEZE,
    (State.SQUEEZE, Input.NONE): State.HOLD,
    (State.SQUEEZE, Input.CONTACT): State.SQUEEZE,
    (State.SQUEEZE, Input.LOST): State.CLOSING,
    (State.SQUEEZE, Input.GRASP): State.SQUEEZE,
    # Extend
    (State.EXTEND, Input.OPEN): State.EXTEND,
    (State.EXTEND, Input.CLOSE): State.CLOSING,
    (State.EXTEND, Input.NONE): State.NEUTRAL,
    (State.EXTEND, Input.CONTACT): State.EXTEND,
    (State.EXTEND, Input.LOST): State.EXTEND,
    (State.EXTEND, Input.GRASP): State.EXTEND,
    # Opening
    (State.OPENING, Input.OPEN): State.OPENING,
    (State.OPENING, Input.CLOSE): State.CLOSING,
    (State.OPENING, Input.NONE): State.NEUTRAL,
    (State.OPENING, Input.CONTACT): State.OPENING,
    (State.OPENING, Input.LOST): State.OPENING,
    (State.OPENING, Input.GRASP): State.OPENING,
}

PAPER = {
    "neutral": "'Starting from the Neutral state where preshaping takes place'",
    "close": "'the grasp can be closed using a single close signal (H > 0)'",
    "auto": "'The Closing of the grasp continues automatically at fixed speed'",
    "interrupt": "'until interrupted by an open signal (H < 0)'",
    "contact": "'or contact is detected by the model' / 'After contact, a continuous force "
               "is applied to keep the object in place (Hold)'",
    "hold": "'In the Hold state, the prosthesis will automatically apply sufficient force'",
    "squeeze": "'the Squeeze state gives the user direct control over the force' (|H|)",
    "extend": "'The Extend state enables grasping of larger objects'",
    "dashed": "'States with a dashed border are exited automatically when no signal is "
              "received'",
}

#: Why each non-trivial row is what it is: the paper's words, or our choice where it is
#: silent. Rows not listed keep the state (the input means nothing there).
REASONS: dict[tuple[State, Input], str] = {
    (State.NEUTRAL, Input.CLOSE): PAPER["close"] + " (only with a grasp selected: guard)",
    (State.NEUTRAL, Input.OPEN):
        PAPER["extend"] + "; an open signal in the open hand opens it wider",
    (State.NEUTRAL, Input.GRASP): PAPER["neutral"] + ": a new grasp is preshaped",
    (State.CLOSING, Input.NONE): PAPER["auto"],
    (State.CLOSING, Input.OPEN): PAPER["interrupt"],
    (State.CLOSING, Input.CONTACT): PAPER["contact"],
    (State.CLOSING, Input.GRASP):
        "our choice: no grasp change while closing (the hand is not open)",
    (State.HOLD, Input.NONE): PAPER["hold"],
    (State.HOLD, Input.CLOSE): PAPER["squeeze"],
    (State.HOLD, Input.OPEN):
        "our choice (the figure implies an opening): an open signal releases",
    (State.HOLD, Input.LOST): "our choice: the object left the hand; close again until contact",
    (State.HOLD, Input.GRASP): "our choice: no grasp change while holding",
    (State.SQUEEZE, Input.NONE): PAPER["dashed"] + " (Squeeze is dashed: back to Hold)",
    (State.SQUEEZE, Input.OPEN): "our choice: release, as from Hold",
    (State.SQUEEZE, Input.LOST): "our choice: as from Hold",
    (State.SQUEEZE, Input.GRASP): "our choice: no grasp change while squeezing",
    (State.OPENING, Input.CONTACT):
        "our choice: contact while releasing does not re-grasp by itself",
    (State.EXTEND, Input.NONE):
        PAPER["dashed"] + " (Extend is dashed: back to Neutral, the preshape)",
    (State.EXTEND, Input.CLOSE): "our choice: close from the wider opening on a large object",
    (State.EXTEND, Input.GRASP):
        "our choice: the hand is open, so the new grasp's preshape applies",
    (State.OPENING, Input.NONE):
        PAPER["dashed"] + " (Opening: back to Neutral once the signal ends)",
    (State.OPENING, Input.CLOSE): "our choice: re-grasp during the release",
    (State.OPENING, Input.GRASP):
        "our choice: the hand is open(ing), so the new grasp's preshape applies",
}

OPEN_STATES = (State.NEUTRAL, State.EXTEND, State.OPENING)


def classify(hand: float | None, threshold: float) -> Input:
    """The H input class of one sensing vector (None: no sensing vector)."""
    if hand is None or abs(hand) <= threshold:
        return Input.NONE
    return Input.CLOSE if hand > 0 else Input.OPEN


class GraspStateMachine:
    """Fig. 3 with its guards; ``grasp`` is the grasp the hand is preshaped for."""

    def __init__(self, grasp: str = ""):
        self.state = State.NEUTRAL
        self.previous = State.NEUTRAL
        self.grasp = grasp
        self.entered_at = 0.0

    def feed(self, inp: Input, t: float = 0.0, new_grasp: str = "") -> bool:
        """Apply one input; return True if the state changed."""
        s = self.state
        if inp == Input.GRASP:
            # A grasp change only while the hand is open; the preshape follows at once.
            if new_grasp and s in OPEN_STATES:
                self.grasp = new_grasp
            return False
        nxt = TRANSITIONS[(s, inp)]
        if nxt == State.CLOSING and not self.grasp:
            nxt = s                        # guard: no Closing without a selected grasp
        if nxt == s:
            return False
        self.previous, self.state, self.entered_at = s, nxt, t
        return True
