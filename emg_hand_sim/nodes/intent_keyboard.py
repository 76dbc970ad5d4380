"""Node ``intent_keyboard``: a person's key presses as ``emg/intent_command``
(myo_hand/UserIntent), for ``emg_source`` with ``intent_source: topic``: the synthetic
forearm, and so the whole graph, driven live. The terminal shows the key map and the
current intent; the core is :mod:`emg_hand_sim.devices.keyboard`. It needs a terminal
(exit 2 without one).
"""
from __future__ import annotations

import os
import select
import sys
import termios
import time
import tty

from rclpy.node import Node

from emg_hand_sim.common import qos
from emg_hand_sim.common.declare import declare_validated
from emg_hand_sim.common.startup import main_for
from emg_hand_sim.common.params import Param, ParameterError
from emg_hand_sim.common.stamps import sec_to_stamp
from emg_hand_sim.devices.keyboard import KeyboardIntent, key_map_text
from myo_hand.msg import UserIntent

PARAMS = [
    Param("release_time", 0.6, "s", "a held key's class ends this long after its last "
          "repeat (a terminal's first repeat comes after about 0.5 s)", low=0.05, high=5.0),
    Param("level", 0.5, "1", "the contraction level until a digit sets another",
          low=0.0, high=1.0),
    Param("repeat_period", 0.5, "s", "the intent is sent again this often while it holds "
          "(0: only on changes)", low=0.0, high=60.0),
]


class IntentKeyboard(Node):
    def __init__(self):
        super().__init__("intent_keyboard")
        p = declare_validated(self, PARAMS)
        if not os.isatty(sys.stdin.fileno()):
            raise ParameterError("intent_keyboard needs a terminal on its standard input")
        self.keys = KeyboardIntent(release_time=p["release_time"], level=p["level"])
        self.repeat = p["repeat_period"]
        self.fd = sys.stdin.fileno()
        self.saved = termios.tcgetattr(self.fd)
        # Keys one by one, no echo; what was typed already is kept (not flushed), and the
        # terminal is ready before anyone can see the publisher.
        tty.setcbreak(self.fd, termios.TCSANOW)
        self.pub = self.create_publisher(UserIntent, "emg/intent_command", qos.INTENT_COMMAND)
        self.last_sent = 0.0
        self._print(key_map_text() + "\n")
        self._show()
        self.create_timer(0.02, self._poll)

    def _poll(self) -> None:
        now = time.monotonic()
        changed = False
        while select.select([self.fd], [], [], 0)[0]:
            char = os.read(self.fd, 1).decode(errors="replace")
            if not char:
                break
            changed |= self.keys.key(char, now)
        changed |= self.keys.tick(now)
        if changed or (self.repeat and now - self.last_sent >= self.repeat):
            self._send(now)
        if changed:
            self._show()

    def _send(self, now: float) -> None:
        msg = UserIntent()
        msg.header.stamp = sec_to_stamp(self.get_clock().now().nanoseconds * 1e-9,
                                        type(msg.header.stamp))
        msg.intent, msg.level = self.keys.current()
        self.pub.publish(msg)
        self.last_sent = now

    def _show(self) -> None:
        intent, level = self.keys.current()
        self._print(f"\r\x1b[Kintent: {intent} {level:.1f}   (level for the next: "
                    f"{self.keys.level:.1f})")

    @staticmethod
    def _print(text: str) -> None:
        sys.stdout.write(text)
        sys.stdout.flush()

    def close(self) -> None:
        """Give the terminal back as it was."""
        termios.tcsetattr(self.fd, termios.TCSADRAIN, self.saved)
        self._print("\n")


def main() -> None:
    main_for(IntentKeyboard)


if __name__ == "__main__":
    main()
