"""Node ``emg_brainflow``: a BrainFlow board's EMG channels on ``emg/raw`` (myo_hand/EmgRaw)
under the driver contract (docs/device.md), in place of ``emg_source``.

The board and its connection are parameters; the stream's core is
:mod:`emg_hand_sim.devices.brainflow_board`. A board that does not open, stops
streaming or fails a read is said once (rate-limited) and reopened every
``reconnect_period``: downstream sees a gap, never a crash. Bad parameters stop the node
at start-up (exit 2).
"""
from __future__ import annotations

import time

from rclpy.node import Node

from emg_hand_sim.common import qos
from emg_hand_sim.common.messages import emg_raw
from emg_hand_sim.common.declare import declare_validated
from emg_hand_sim.common.ratelimit import warner
from emg_hand_sim.common.startup import main_for
from emg_hand_sim.common.params import Param, ParameterError
from emg_hand_sim.devices.brainflow_board import (MICROVOLT, SYNTHETIC_BOARD, BoardConnection,
                                                  BoardFault, BoardReader, BoardSpec, Chunker)
from emg_hand_sim.forearm.recording import CHUNK_DURATION
from myo_hand.msg import EmgRaw

PARAMS = [
    Param("board_id", SYNTHETIC_BOARD, "1", "BrainFlow's board id (BoardIds: -1 synthetic, "
          "-3 playback of a file, 0 OpenBCI Cyton, ...)", low=-100, high=1000),
    Param("serial_port", "", "", "the board's serial port (e.g. /dev/ttyUSB0); '' unset"),
    Param("mac_address", "", "", "the board's MAC address (Bluetooth boards); '' unset"),
    Param("serial_number", "", "", "the board's serial number; '' unset"),
    Param("file", "", "", "the file a playback board (-3) plays, written by BrainFlow"),
    Param("master_board", SYNTHETIC_BOARD, "1", "the board a playback board's file came "
          "from (its channels and rate)", low=-100, high=1000),
    Param("timeout", 0, "s", "BrainFlow's connection timeout (0: the board's default)",
          low=0, high=600),
    Param("other_info", "", "", "BrainFlow's other_info for the board; '' unset"),
    Param("channels", [-1], "1", "rows of BrainFlow's data to publish, in order; [-1]: "
          "the board's EMG channels", low=-1, high=1000, min_len=1),
    Param("scale", MICROVOLT, "V", "volts per unit of the board's data (BrainFlow gives "
          "EXG channels in microvolts)", low=1e-12, high=1.0),
    Param("chunk_duration", CHUNK_DURATION, "s", "duration of one published chunk",
          low=0.001, high=1.0),
    Param("counter_modulus", 256, "1", "where the board's package counter wraps", low=2,
          high=1 << 30),
    Param("stall_timeout", 1.0, "s", "a board silent this long has stopped streaming",
          low=0.05, high=60.0),
    Param("reconnect_period", 2.0, "s", "how often to reopen a board that failed",
          low=0.05, high=600.0),
    Param("frame_id", "emg_brainflow", "", "frame_id of the chunks"),
]


def board_spec(p: dict) -> BoardSpec:
    """The board and its connection from the node's parameters."""
    connection = {name: p[name] for name in ("serial_port", "mac_address", "serial_number",
                                             "file", "other_info") if p[name]}
    if p["timeout"]:
        connection["timeout"] = int(p["timeout"])
    if p["board_id"] == -3:
        connection["master_board"] = int(p["master_board"])
    channels = () if list(p["channels"]) == [-1] else tuple(int(c) for c in p["channels"])
    if any(c < 0 for c in channels):
        raise ParameterError("parameter 'channels': rows of BrainFlow's data (>= 0), or [-1]")
    return BoardSpec(int(p["board_id"]), connection, channels)


class EmgBrainflow(Node):
    def __init__(self):
        super().__init__("emg_brainflow")
        p = declare_validated(self, PARAMS)
        self.p = p
        try:
            self.connection = BoardConnection(board_spec(p))
        except Exception as exc:          # BrainFlow refuses an unknown board id
            raise ParameterError(f"parameter 'board_id' = {p['board_id']}: not a board "
                                 f"BrainFlow knows ({exc})") from exc
        if p["board_id"] == -3 and not p["file"]:
            raise ParameterError("parameter 'file' is required for a playback board (-3)")
        c = self.connection
        self.names = [f"ch{i}" for i in range(len(c.channels))]
        self.reader = BoardReader(c, p["counter_modulus"], p["scale"])
        self.chunker = Chunker(c.sample_rate, max(1, round(p["chunk_duration"] * c.sample_rate)))
        self.warn = warner(self)
        self.pub = self.create_publisher(EmgRaw, "emg/raw", qos.STREAM)
        self.open_since = None            # [s, monotonic] the session's start, or None
        self.last_data = 0.0              # [s, monotonic] the last samples
        self.next_attempt = 0.0
        self.get_logger().info(
            f"board {p['board_id']}: {len(c.channels)} channels (rows {c.channels}) at "
            f"{c.sample_rate:g} Hz, chunks of {self.chunker.chunk_samples} samples")
        self.create_timer(min(p["chunk_duration"] / 2, 0.05), self._poll)

    def _poll(self) -> None:
        now = time.monotonic()
        if self.open_since is None:
            if now >= self.next_attempt:
                self._open(now)
            return
        try:
            samples = self.reader.read()
        except BoardFault as exc:
            return self._fault(now, str(exc))
        if len(samples.data):
            self.last_data = now
        elif now - self.last_data > self.p["stall_timeout"]:
            return self._fault(now, f"no samples for {now - self.last_data:.1f} s: the board "
                               "stopped streaming")
        if samples.rejected:
            self.warn.warn("garbage", f"{samples.rejected} samples with non-finite values "
                           "rejected (a gap downstream)")
        offset = self.get_clock().now().nanoseconds * 1e-9 - time.time()
        shifts = len(self.chunker.shifts)
        for stamp, sequence, rows in self.chunker.add(samples, offset):
            self._publish(stamp, sequence, rows)
        if len(self.chunker.shifts) != shifts:
            self.warn.warn("drift", f"the board's sample clock drifted "
                           f"{self.chunker.shifts[-1] * 1e3:+.0f} ms from the host's: "
                           f"re-anchored (a gap downstream)")

    def _open(self, now: float) -> None:
        try:
            self.connection.open()
        except BoardFault as exc:
            self.next_attempt = now + self.p["reconnect_period"]
            self.warn.warn("open", f"{exc}; trying again every {self.p['reconnect_period']:g} s")
            return
        self.reader.restart()
        self.chunker.restart()
        self.open_since = self.last_data = now
        self.get_logger().info(f"board {self.p['board_id']} streaming")

    def _fault(self, now: float, text: str) -> None:
        self.warn.warn("fault", f"{text}; reopening it every {self.p['reconnect_period']:g} s")
        self.connection.close()
        self.open_since = None
        self.next_attempt = now + self.p["reconnect_period"]

    def _publish(self, stamp: float, sequence: int, rows) -> None:
        self.pub.publish(emg_raw(stamp, self.p["frame_id"], self.connection.sample_rate,
                                 self.names, rows, sequence, self.get_fully_qualified_name()))

    def close(self) -> None:
        """Release the board (the node runner calls it on shut-down)."""
        self.connection.close()


def main() -> None:
    main_for(EmgBrainflow)


if __name__ == "__main__":
    main()
