"""Which raw-EMG chunks belong to the stream (pure Python): its identity (sample rate and
channel names), its continuity (stamps and sequence numbers), and when a new stream takes
over.

Rules, for a chunk that keeps the contract on its own (:func:`pipeline.check_chunk`):

* The first chunk starts the stream.
* A chunk of the stream follows it when its stamp is the previous chunk's end (within
  ``gap_tolerance`` samples) and its sequence the next; a later stamp or a sequence jump
  is a gap (accepted, flagged), unless the gap is longer than ``max_gap`` seconds: an
  absurd jump is rejected, as are a stamp that goes back, a sequence that does not
  increase, and other channels or another sample rate.
* A new stream takes over after ``restart_chunks`` rejected chunks in a row that are
  consistent among themselves (one sample rate and channel set, each following the
  previous): a driver that restarted its sequence at 0, a clock reset, a device
  reconfigured, or a wrong first chunk. A chunk that follows the current stream ends
  such a run, so one stray chunk, or a second publisher interleaved with the stream,
  never takes over. The run's chunks before the last are not processed.
"""
from __future__ import annotations

from dataclasses import dataclass


class ChunkRejected(ValueError):
    """A chunk that breaks the raw-EMG contract. ``kind`` names the rule it broke."""

    def __init__(self, kind: str, text: str):
        super().__init__(text)
        self.kind = kind


@dataclass
class StreamPosition:
    """A stream's identity and where its next chunk must start."""

    sample_rate: float
    names: tuple
    next_stamp: float          # [s] the end of the last chunk
    last_sequence: int
    chunks: int = 1            # chunks seen in a row

    def advance(self, num_samples: int, stamp: float, sequence: int) -> None:
        """Move past an accepted chunk."""
        self.next_stamp = stamp + num_samples / self.sample_rate
        self.last_sequence = sequence

    def follows(self, sample_rate, names, stamp, sequence, tol_samples) -> bool:
        """Whether a chunk continues this stream without a gap."""
        return (sample_rate == self.sample_rate and names == self.names
                and abs(stamp - self.next_stamp) <= tol_samples / self.sample_rate
                and sequence == self.last_sequence + 1)


class StreamGuard:
    """Admits chunks to the stream by the rules above."""

    def __init__(self, gap_tolerance: float = 0.5, max_gap: float = 2.0,
                 restart_chunks: int = 4):
        self.gap_tolerance = gap_tolerance       # [samples]
        self.max_gap = max_gap                   # [s]
        self.restart_chunks = restart_chunks
        self.stream: StreamPosition | None = None
        self._candidate: StreamPosition | None = None
        self.restarts = 0                        # new streams after the first
        self.last_restart = ""                   # why the last one was taken

    def admit(self, sample_rate: float, names: tuple, num_samples: int, stamp: float,
              sequence: int) -> tuple[bool, bool]:
        """(gap before the chunk, a new stream starts with it); raises
        :class:`ChunkRejected` for a chunk the stream does not take."""
        if self.stream is None:
            self._adopt(sample_rate, names, num_samples, stamp, sequence)
            return False, True
        try:
            gap = self._continuity(sample_rate, names, num_samples, stamp, sequence)
        except ChunkRejected as exc:
            if not self._takes_over(sample_rate, names, num_samples, stamp, sequence):
                raise
            self.restarts += 1
            self.last_restart = f"{self.restart_chunks} chunks in a row after: {exc}"
            self._adopt(sample_rate, names, num_samples, stamp, sequence)
            return False, True
        self._candidate = None
        self.stream.advance(num_samples, stamp, sequence)
        return gap, False

    def hand_over(self, reason: str) -> None:
        """The stream ends here (its owner changed, :mod:`emg_classifier.owner`): the
        next chunk starts a new one, counted as a restart."""
        self.stream, self._candidate = None, None
        self.restarts += 1
        self.last_restart = reason

    def _adopt(self, sample_rate, names, num_samples, stamp, sequence) -> None:
        self.stream = StreamPosition(float(sample_rate), names, 0.0, sequence)
        self.stream.advance(num_samples, stamp, sequence)
        self._candidate = None

    def _continuity(self, sample_rate, names, num_samples, stamp, sequence) -> bool:
        """Whether a gap precedes the chunk; rejects what does not belong to the stream."""
        s = self.stream
        if len(names) != len(s.names):
            raise ChunkRejected("channels", f"chunk has {len(names)} channels, the stream "
                                f"has {len(s.names)} ({', '.join(s.names)})")
        if names != s.names:
            raise ChunkRejected("channels", f"channel names {list(names)} differ from the "
                                f"stream's {list(s.names)}")
        if abs(sample_rate - s.sample_rate) > 1e-9 * s.sample_rate:
            raise ChunkRejected("sample_rate", f"sample_rate changed from {s.sample_rate:g} "
                                f"Hz to {sample_rate:g} Hz")
        tol = self.gap_tolerance / s.sample_rate
        if stamp < s.next_stamp - tol:
            raise ChunkRejected("stamp_backwards", f"stamp {stamp:.6f} s goes back "
                                f"{s.next_stamp - stamp:.6f} s before the end of the "
                                f"previous chunk ({s.next_stamp:.6f} s)")
        if stamp > s.next_stamp + self.max_gap:
            raise ChunkRejected("jump", f"stamp {stamp:.6f} s jumps {stamp - s.next_stamp:.3f}"
                                f" s ahead of the stream (more than max_gap {self.max_gap:g} s)")
        if sequence <= s.last_sequence:
            raise ChunkRejected("sequence", f"sequence {sequence} does not follow "
                                f"{s.last_sequence}")
        missing = (sequence - s.last_sequence - 1) * num_samples / s.sample_rate
        if missing > self.max_gap:
            raise ChunkRejected("jump", f"sequence {sequence} jumps {missing:.3f} s of chunks "
                                f"ahead of {s.last_sequence} (more than max_gap "
                                f"{self.max_gap:g} s)")
        return stamp > s.next_stamp + tol or sequence != s.last_sequence + 1

    def _takes_over(self, sample_rate, names, num_samples, stamp, sequence) -> bool:
        """Count a rejected chunk towards a new stream; whether the new stream is due."""
        c = self._candidate
        if c is not None and c.follows(sample_rate, names, stamp, sequence,
                                       self.gap_tolerance):
            c.chunks += 1
            c.advance(num_samples, stamp, sequence)
        else:
            c = self._candidate = StreamPosition(float(sample_rate), names, 0.0, sequence)
            c.advance(num_samples, stamp, sequence)
        return c.chunks >= self.restart_chunks
