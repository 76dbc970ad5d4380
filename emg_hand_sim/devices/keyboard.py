"""Key presses as a person's intent (pure Python, no rclpy): the core of the node
``intent_keyboard``, as teleop_twist_keyboard is for velocities.

A terminal gives no key releases: a held key repeats (after about 0.5 s, then some 30
times a second), so a class holds while its key keeps coming and ends ``release_time``
after its last repeat, back to rest. Digits set the contraction level (1-9: 0.1-0.9, 0:
1.0) for what follows; space is rest at once.
"""
from __future__ import annotations

from dataclasses import dataclass

#: Keys and the classes they hold: the motions on the left hand's letters, the grasp
#: selections on the right hand's.
KEY_MAP = {
    "c": "hand_close", "o": "hand_open",
    "q": "wrist_pronation", "e": "wrist_supination",
    "f": "wrist_flexion", "x": "wrist_extension",
    "l": "select_lateral", "t": "select_tripod", "p": "select_power",
    "s": "select_spherical", "i": "select_pinch", "h": "select_hook", "n": "select_point",
}
REST = "rest"


@dataclass
class KeyboardIntent:
    """The intent the keys say now: (class, level)."""

    release_time: float = 0.6      # [s] a held key's repeats come closer than this
    level: float = 0.5             # the level of the next class
    intent: str = REST
    last_key_time: float = -1e9

    def key(self, char: str, now: float) -> bool:
        """A key pressed (or repeated) at ``now`` [s]; whether the intent changed."""
        before = self.current()
        if char.isdigit():
            self.level = 1.0 if char == "0" else int(char) / 10.0
        elif char == " ":
            self.intent = REST
        elif char.lower() in KEY_MAP:
            self.intent = KEY_MAP[char.lower()]
            self.last_key_time = now
        return self.current() != before

    def tick(self, now: float) -> bool:
        """Time passes: a class whose key stopped repeating ends; whether it did."""
        if self.intent != REST and now - self.last_key_time > self.release_time:
            self.intent = REST
            return True
        return False

    def current(self) -> tuple[str, float]:
        """(class, level): rest at level 0."""
        return (REST, 0.0) if self.intent == REST else (self.intent, self.level)


def key_map_text() -> str:
    """The key map as the terminal shows it."""
    rows = [f"  {k}  {c}" for k, c in KEY_MAP.items()]
    return "\n".join(["hold a key for a class (released: rest):", *rows,
                      "  1-9, 0  level 0.1-0.9, 1.0 (for what follows)",
                      "  space   rest", "  Ctrl-C  quit"])
