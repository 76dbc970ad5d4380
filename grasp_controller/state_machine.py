"""The hand opening/closing state machine of Peerdeman et al., Fig. 3 (pure Python).

The user moves between states with one signal, H (negative opens, positive closes);
``Closing`` goes on by itself until an open signal or a contact; states drawn with a
dashed border (``Extend``, ``Squeeze``, and the ``Opening`` the figure implies) are left
automatically when no signal comes. Inputs, one per update:

* ``OPEN``: H < -threshold;  ``CLOSE``: H > threshold;  ``NONE``: |H| <= threshold;
* ``CONTACT``: the closing digits reached the object;  ``LOST``: contact was lost;
* ``GRASP``: another grasp type was selected.

Every row of :data:`TRANSITIONS` is traced to the paper in :data:`REASONS` (and in the
README's table). Guards: no ``Closing`` without a selected grasp; a grasp change only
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


N, C, H, E, S, O = State
TRANSITIONS: dict[tuple[State, Input], State] = {
    (N, Input.OPEN): E, (N, Input.CLOSE): C, (N, Input.NONE): N,
    (N, Input.CONTACT): N, (N, Input.LOST): N, (N, Input.GRASP): N,
    (C, Input.OPEN): N, (C, Input.CLOSE): C, (C, Input.NONE): C,
    (C, Input.CONTACT): H, (C, Input.LOST): C, (C, Input.GRASP): C,
    (H, Input.OPEN): O, (H, Input.CLOSE): S, (H, Input.NONE): H,
    (H, Input.CONTACT): H, (H, Input.LOST): C, (H, Input.GRASP): H,
    (S, Input.OPEN): O, (S, Input.CLOSE): S, (S, Input.NONE): H,
    (S, Input.CONTACT): S, (S, Input.LOST): C, (S, Input.GRASP): S,
    (E, Input.OPEN): E, (E, Input.CLOSE): C, (E, Input.NONE): N,
    (E, Input.CONTACT): E, (E, Input.LOST): E, (E, Input.GRASP): E,
    (O, Input.OPEN): O, (O, Input.CLOSE): C, (O, Input.NONE): N,
    (O, Input.CONTACT): O, (O, Input.LOST): O, (O, Input.GRASP): O,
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
    (N, Input.CLOSE): PAPER["close"] + " (only with a grasp selected: guard)",
    (N, Input.OPEN): PAPER["extend"] + "; an open signal in the open hand opens it wider",
    (N, Input.GRASP): PAPER["neutral"] + ": a new grasp is preshaped",
    (C, Input.NONE): PAPER["auto"],
    (C, Input.OPEN): PAPER["interrupt"],
    (C, Input.CONTACT): PAPER["contact"],
    (C, Input.GRASP): "our choice: no grasp change while closing (the hand is not open)",
    (H, Input.NONE): PAPER["hold"],
    (H, Input.CLOSE): PAPER["squeeze"],
    (H, Input.OPEN): "our choice (the figure implies an opening): an open signal releases",
    (H, Input.LOST): "our choice: the object left the hand; close again until contact",
    (H, Input.GRASP): "our choice: no grasp change while holding",
    (S, Input.NONE): PAPER["dashed"] + " (Squeeze is dashed: back to Hold)",
    (S, Input.OPEN): "our choice: release, as from Hold",
    (S, Input.LOST): "our choice: as from Hold",
    (S, Input.GRASP): "our choice: no grasp change while squeezing",
    (O, Input.CONTACT): "our choice: contact while releasing does not re-grasp by itself",
    (E, Input.NONE): PAPER["dashed"] + " (Extend is dashed: back to Neutral, the preshape)",
    (E, Input.CLOSE): "our choice: close from the wider opening on a large object",
    (E, Input.GRASP): "our choice: the hand is open, so the new grasp's preshape applies",
    (O, Input.NONE): PAPER["dashed"] + " (Opening: back to Neutral once the signal ends)",
    (O, Input.CLOSE): "our choice: re-grasp during the release",
    (O, Input.GRASP): "our choice: the hand is open(ing), so the new grasp's preshape applies",
}

OPEN_STATES = (N, E, O)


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
