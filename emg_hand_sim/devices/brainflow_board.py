"""A BrainFlow board as a raw-EMG stream under the driver contract (docs/device.md). Pure
Python (BrainFlow, numpy), no rclpy: the node ``emg_brainflow`` only declares its
parameters, converts chunks to messages and keeps the board open.

- :class:`BoardConnection` opens a board (its id and BrainFlow's connection parameters),
  reads what it has streamed and closes it; BrainFlow's errors become :class:`BoardFault`.
- :class:`BoardReader` turns a read into samples [V] of the EMG channels, with the
  samples lost before them (BrainFlow's package counter, where the board has one) and
  garbage rejected (non-finite samples; the counter is checked over what stays).
- :class:`Chunker` cuts the samples into chunks of ``chunk_duration``, each stamped with
  its first sample's acquisition time from a sample counter: the board's timestamp of the
  first sample mapped to the caller's clock, plus samples so far (lost ones included) over
  the sample rate. Lost samples make the next chunk's stamp jump: downstream sees a gap.
  A board's crystal is not the host's: at 50 ppm its counter drifts 0.18 s an hour from
  the host clock, and the classifier and the controller act on no EMG older than their
  ``stale_after`` (0.25 s) by that clock. So the chunker follows the drift: over the last
  ``DRIFT_SPAN`` of reads, the least-delayed sample (BrainFlow's host timestamp of it
  against its counter time) measures it, and once that is more than ``RESYNC`` either
  way, the sample clock is re-anchored by it (a later stamp: a gap downstream; an earlier
  one: a new stream downstream).

BrainFlow scales the EXG channels (EEG, EMG, ECG) of every board it supports to
microvolts (OpenBCI's Cyton and Ganglion, the Neuromd and g.tec boards, its synthetic and
playback boards alike): :data:`MICROVOLT` converts them to volts.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

MICROVOLT = 1e-6            # [V] BrainFlow's unit of EXG channels
#: Boards this project tests with: they need no network (the synthetic board, and the
#: playback of a file BrainFlow wrote). Any other board id works the same way.
SYNTHETIC_BOARD, PLAYBACK_FILE_BOARD = -1, -3
#: [s] How far the sample counter may drift from the host clock before it is re-anchored.
RESYNC = 0.05
#: [s] The span of reads whose least-delayed sample measures the drift (a board's
#: transport delays its samples by varying amounts; the least delayed is the truest).
DRIFT_SPAN = 10.0


class BoardFault(Exception):
    """The board cannot be opened, stopped streaming or failed a read."""


@dataclass
class BoardSpec:
    """Which board and how to reach it: ``board_id`` (BrainFlow's ``BoardIds``) and its
    ``BrainFlowInputParams`` (only those set are passed), the EMG channels (rows of
    BrainFlow's data; empty: ``get_emg_channels``), the ring buffer [samples]."""

    board_id: int = SYNTHETIC_BOARD
    connection: dict = field(default_factory=dict)
    channels: tuple = ()
    buffer_size: int = 45000


class BoardConnection:
    """One session with a board through BrainFlow's ``BoardShim``."""

    def __init__(self, spec: BoardSpec):
        from brainflow.board_shim import BoardShim, LogLevels
        # BrainFlow's own log says warnings and errors only (at its default, every
        # session opened prints its connection parameters); its errors reach the node as
        # BoardFault, which the node says.
        BoardShim.set_log_level(LogLevels.LEVEL_WARN.value)
        self.spec = spec
        self.shim = None
        board = self.description_board()
        self.sample_rate = float(BoardShim.get_sampling_rate(board))
        self.channels = list(spec.channels) or list(BoardShim.get_emg_channels(board))
        self.timestamp_row = BoardShim.get_timestamp_channel(board)
        try:
            self.counter_row = BoardShim.get_package_num_channel(board)
        except Exception:          # a board without a package counter
            self.counter_row = None

    def description_board(self) -> int:
        """The board whose description applies: a playback board plays its master's."""
        master = self.spec.connection.get("master_board")
        return int(master) if self.spec.board_id == PLAYBACK_FILE_BOARD and master is not None \
            else self.spec.board_id

    def open(self) -> None:
        """Prepare the session and start streaming; BoardFault if the board does not."""
        from brainflow.board_shim import BoardShim, BrainFlowError, BrainFlowInputParams
        params = BrainFlowInputParams()
        for name, value in self.spec.connection.items():
            setattr(params, name, value)
        try:
            self.shim = BoardShim(self.spec.board_id, params)
            self.shim.prepare_session()
            if self.spec.board_id == PLAYBACK_FILE_BOARD:
                self.shim.config_board("loopback_false")
            self.shim.start_stream(self.spec.buffer_size)
        except BrainFlowError as exc:
            self.close()
            raise BoardFault(f"board {self.spec.board_id} did not open: {exc}") from exc

    def read(self) -> np.ndarray:
        """Everything streamed since the last read, a row per BrainFlow channel."""
        from brainflow.board_shim import BrainFlowError
        if self.shim is None:
            raise BoardFault("the board is not open")
        try:
            return np.asarray(self.shim.get_board_data(), float)
        except BrainFlowError as exc:
            raise BoardFault(f"board {self.spec.board_id} failed a read: {exc}") from exc

    def close(self) -> None:
        """Stop streaming and release the session (quietly: it may be half open)."""
        shim, self.shim = self.shim, None
        if shim is None:
            return
        for step in (shim.stop_stream, shim.release_session):
            try:
                step()
            except Exception:      # not streaming, or already released
                pass


@dataclass
class Samples:
    """What one read gave: samples [V] (n, channels), BrainFlow's timestamp of the first
    [s, Unix time] (nan without samples), the samples lost before them, and the samples
    rejected as garbage."""

    data: np.ndarray
    first_time: float
    lost: int
    rejected: int


class BoardReader:
    """A connection's reads as EMG samples in volts, lost and garbage samples counted."""

    def __init__(self, connection: BoardConnection, counter_modulus: int = 256,
                 scale: float = MICROVOLT):
        self.connection = connection
        self.counter_modulus = counter_modulus
        self.scale = scale
        self.last_counter = None

    def read(self) -> Samples:
        """The samples streamed since the last read."""
        c = self.connection
        raw = c.read()
        if raw.ndim != 2 or raw.shape[0] <= max(c.channels + [c.timestamp_row]):
            raise BoardFault(f"a read of shape {raw.shape} has not the board's rows")
        data = raw[c.channels].T * self.scale
        good = np.isfinite(data).all(axis=1)
        rejected = int((~good).sum())
        lost = self._lost(raw[c.counter_row][good]) if c.counter_row is not None else 0
        data, times = data[good], raw[c.timestamp_row][good]
        return Samples(data, float(times[0]) if len(times) else math.nan, lost, rejected)

    def _lost(self, counters: np.ndarray) -> int:
        """Samples missing by the package counter, before and within these samples."""
        if not len(counters):
            return 0
        m = self.counter_modulus
        seq = np.concatenate(([self.last_counter], counters)) if self.last_counter is not None \
            else counters
        steps = np.mod(np.diff(seq), m)          # 1 for the next package, 0 a repeat
        self.last_counter = counters[-1]
        return int(np.sum(np.maximum(steps - 1, 0)))

    def restart(self) -> None:
        """A new session: the counter starts afresh."""
        self.last_counter = None


class Chunker:
    """Samples into chunks of ``chunk_samples``, stamped by a sample counter."""

    def __init__(self, sample_rate: float, chunk_samples: int):
        self.sample_rate = sample_rate
        self.chunk_samples = chunk_samples
        self.origin = None           # [s] on the caller's clock: sample 0's time
        self.next_index = 0          # the index of the next sample to chunk
        self.pending = np.zeros((0, 0))
        self.sequence = 0
        self.lags: deque = deque()   # (host time, host time - counter time) [s] of reads
        self.shifts: list[float] = []  # [s] each re-anchoring of the sample clock

    def add(self, samples: Samples, clock_offset: float) -> list[tuple[float, int, np.ndarray]]:
        """The chunks now complete: (stamp [s], sequence, samples); ``clock_offset`` maps
        BrainFlow's timestamps to the caller's clock (its time minus Unix time)."""
        if self.origin is None:
            if not len(samples.data):
                return []
            self.origin = samples.first_time + clock_offset
        elif samples.lost:
            out = self._flush_partial()
            self.next_index += samples.lost
            return out + self._follow_drift(samples, clock_offset) + self._take(samples.data)
        return self._follow_drift(samples, clock_offset) + self._take(samples.data)

    def _follow_drift(self, samples: Samples, clock_offset: float) -> list:
        """Re-anchor the sample clock once the least-delayed sample of the last
        ``DRIFT_SPAN`` is more than ``RESYNC`` from it (what is pending goes out first,
        on the old anchor); the chunks that flushed."""
        if not len(samples.data) or not math.isfinite(samples.first_time):
            return []
        host = samples.first_time + clock_offset
        counter = self.origin + (self.next_index + len(self.pending)) / self.sample_rate
        self.lags.append((host, host - counter))
        while host - self.lags[0][0] > DRIFT_SPAN:
            self.lags.popleft()
        if host - self.lags[0][0] < 0.5 * DRIFT_SPAN:
            return []                # too short a span to tell drift from delay
        drift = min(lag for _, lag in self.lags)
        if abs(drift) <= RESYNC:
            return []
        out = self._flush_partial()
        self.origin += drift
        self.shifts.append(drift)
        self.lags.clear()
        return out

    def restart(self) -> None:
        """A new session: the next samples set a new origin; what was pending is dropped
        (their chunk would be partial)."""
        self.origin = None
        self.next_index = 0
        self.pending = np.zeros((0, 0))
        self.lags.clear()

    def _take(self, data: np.ndarray) -> list:
        rows = data if not self.pending.size else np.vstack([self.pending, data])
        out = []
        n = self.chunk_samples
        while len(rows) >= n:
            out.append(self._chunk(rows[:n]))
            rows = rows[n:]
        self.pending = rows
        return out

    def _flush_partial(self) -> list:
        """Before a gap: what is pending goes out as a shorter chunk."""
        if not len(self.pending):
            return []
        chunk = self._chunk(self.pending)
        self.pending = np.zeros((0, 0))
        return [chunk]

    def _chunk(self, rows: np.ndarray) -> tuple[float, int, np.ndarray]:
        stamp = self.origin + self.next_index / self.sample_rate
        self.next_index += len(rows)
        self.sequence += 1
        return stamp, self.sequence - 1, rows
