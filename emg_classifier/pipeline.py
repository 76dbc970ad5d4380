"""From raw EMG chunks to feature windows: the core of the ``emg_features`` node.

:class:`FeaturePipeline` checks every chunk against the raw-EMG contract, filters it
(state kept across chunks), cuts windows and extracts features. A bad chunk raises
:class:`ChunkRejected` with the reason and changes nothing, so the next good chunk is
processed as if the bad one had never come; which chunks belong to the stream, and when a
new stream takes over, is :mod:`emg_classifier.stream`'s. Pure Python: no rclpy.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from emg_classifier.dsp import FilterPlan, StreamingFilter, Windower, plan_filters
from emg_classifier.features import FeatureConfig, FeatureExtractor
from emg_classifier.stream import ChunkRejected, StreamGuard

FLAG_GAP = 1
FLAG_RESTARTED = 2


#: The raw-EMG contract's range of sample rates [Hz] and its longest chunk [s].
SAMPLE_RATE_RANGE = (200.0, 4000.0)
MAX_CHUNK_DURATION = 1.0


@dataclass
class FeatureWindow:
    index: int            # window counter since start
    start_time: float     # [s] time of the first sample in the window
    end_time: float       # [s] time of the last sample in the window
    values: np.ndarray    # (features, channels)
    flags: int


@dataclass(frozen=True)
class PipelineConfig:
    window_length: float = 0.2       # [s]
    window_increment: float = 0.025  # [s]
    highpass: float = 20.0           # [Hz], 0 = none
    lowpass: float = 450.0           # [Hz], 0 = none
    notch: float = 50.0              # [Hz], 0 = none
    notch_q: float = 30.0
    filter_order: int = 4
    features: str = "hudgins_rms"
    zc_threshold: float = 0.0        # [V]
    ssc_threshold: float = 0.0       # [V^2]
    wavelet: str = "db4"
    wavelet_level: int = 0
    gap_tolerance: float = 0.5       # [samples] stamp mismatch accepted as jitter
    max_gap: float = 2.0             # [s] longer gaps are rejected as jumps
    restart_chunks: int = 4          # consistent rejected chunks in a row: a new stream


class FeaturePipeline:
    def __init__(self, config: PipelineConfig = PipelineConfig()):
        self.cfg = config
        self.guard = StreamGuard(config.gap_tolerance, config.max_gap, config.restart_chunks)
        self.stream = None          # (sample_rate, channel_names) once the first chunk came
        self.plan: FilterPlan | None = None
        self.extractor: FeatureExtractor | None = None
        self._next_index = 0
        self.windows_out = 0

    # ------------------------------------------------------------------ set-up
    def _start(self, sample_rate: float, channel_names: tuple[str, ...]) -> None:
        c = self.cfg
        self.plan = plan_filters(sample_rate, c.highpass, c.lowpass, c.notch, c.notch_q,
                                 c.filter_order)
        self.window, self.increment = window_samples(c, sample_rate)
        self.extractor = FeatureExtractor(FeatureConfig(
            features=c.features, sample_rate=sample_rate, window=self.window,
            increment=self.increment, zc_threshold=c.zc_threshold,
            ssc_threshold=c.ssc_threshold, wavelet=c.wavelet, wavelet_level=c.wavelet_level))
        self.filter = StreamingFilter(self.plan.sos(), len(channel_names))
        self.windower = Windower(self.window, self.increment, len(channel_names))
        self.stream = (float(sample_rate), tuple(channel_names))
        self._chunks: deque[tuple[int, float]] = deque()   # (first stream index, stamp)
        self._gaps: deque[int] = deque()    # stream indices where a gap precedes the sample
        self._restarted = True

    def describe(self) -> str:
        if self.plan is None:
            return "waiting for the first raw EMG chunk"
        fs, names = self.stream
        return (f"{len(names)} channels, filters {self.plan.describe()}; windows of "
                f"{self.window} samples every {self.increment} ({self.window / fs * 1e3:g} ms / "
                f"{self.increment / fs * 1e3:g} ms); features {', '.join(self.extractor.names)}")

    @property
    def feature_names(self) -> list[str]:
        return self.extractor.names if self.extractor else []

    # ------------------------------------------------------------------ chunks
    def process(self, sample_rate: float, channel_names, num_samples: int, data,
                stamp: float, sequence: int) -> list[FeatureWindow]:
        """Check and consume one chunk; return the windows it completed.

        Raises :class:`ChunkRejected` (and keeps all state) for a chunk that breaks the
        contract. A gap (a sequence jump, or a stamp later than the previous chunk's end)
        is accepted: the windows that span it carry ``FLAG_GAP``.
        """
        names = tuple(channel_names)
        arr = check_chunk(sample_rate, names, num_samples, data, stamp)
        gap, new_stream = self.guard.admit(sample_rate, names, num_samples, stamp, sequence)
        if new_stream:
            self._start(sample_rate, names)
        x = arr.reshape(num_samples, len(names))
        start_index = self.windower.samples_seen
        if start_index == 0:
            # Windows on the source's grid, not on when we started listening: the stream
            # began sequence x num_samples samples before this chunk, so a replay, or a
            # node started late, cuts the same windows as one that saw the first chunk.
            self.windower.set_phase(int((-sequence * num_samples) % self.increment))
        if gap:
            self._gaps.append(start_index)
        self._chunks.append((start_index, stamp))
        out = self._windows(self.filter.process(x))
        # Forget chunks no window can reach any more.
        oldest_needed = self.windower.samples_seen - self.window
        while len(self._chunks) > 1 and self._chunks[1][0] <= oldest_needed:
            self._chunks.popleft()
        self.windows_out += len(out)
        return out

    def _windows(self, y: np.ndarray) -> list[FeatureWindow]:
        """The windows the filtered samples ``y`` complete, flagged."""
        out = []
        for end, window in self.windower.push(y):
            first = end - self.window
            flags = 0
            while self._gaps and self._gaps[0] <= first:
                self._gaps.popleft()   # gaps before this window no longer matter
            if any(first < g < end for g in self._gaps):
                flags |= FLAG_GAP
            if self._restarted:
                flags |= FLAG_RESTARTED
                self._restarted = False
            values = self.extractor.extract_one(window)
            out.append(FeatureWindow(self._next_index, self._time_of(first),
                                     self._time_of(end - 1), values, flags))
            self._next_index += 1
        return out

    def _time_of(self, index: int) -> float:
        """Acquisition time of stream sample ``index``, from the stamp of its chunk."""
        fs = self.stream[0]
        base_index, base_stamp = self._chunks[0]
        for idx, st in self._chunks:
            if idx <= index:
                base_index, base_stamp = idx, st
            else:
                break
        return base_stamp + (index - base_index) / fs


def window_samples(cfg: PipelineConfig, sample_rate: float) -> tuple[int, int]:
    """The window and its increment in whole samples at ``sample_rate`` (at 250 Hz a 25 ms
    increment is 6 samples, 24 ms): what the windows and the published features use."""
    return (max(2, int(round(cfg.window_length * sample_rate))),
            max(1, int(round(cfg.window_increment * sample_rate))))


def check_chunk(sample_rate, names: tuple, num_samples: int, data, stamp) -> np.ndarray:
    """A chunk's samples as an array, if the chunk keeps the raw-EMG contract on its own:
    channel names, a sample rate in :data:`SAMPLE_RATE_RANGE`, at most
    :data:`MAX_CHUNK_DURATION` of samples, as many values as samples x channels, finite
    samples and stamp; else :class:`ChunkRejected`."""
    if not names:
        raise ChunkRejected("channels", "chunk has no channel names")
    if not (isinstance(sample_rate, (int, float)) and math.isfinite(sample_rate)
            and sample_rate > 0):
        raise ChunkRejected("sample_rate", f"sample_rate {sample_rate!r} Hz is not positive")
    lo, hi = SAMPLE_RATE_RANGE
    if not lo <= sample_rate <= hi:
        raise ChunkRejected("sample_rate", f"sample_rate {sample_rate:g} Hz is outside the "
                            f"contract's {lo:g}-{hi:g} Hz")
    if num_samples > MAX_CHUNK_DURATION * sample_rate:
        raise ChunkRejected("size", f"chunk of {num_samples} samples lasts "
                            f"{num_samples / sample_rate:g} s, more than "
                            f"{MAX_CHUNK_DURATION:g} s")
    arr = np.asarray(data, dtype=float)
    if arr.size != num_samples * len(names):
        raise ChunkRejected("size", f"data has {arr.size} values, expected num_samples "
                            f"{num_samples} x {len(names)} channels = "
                            f"{num_samples * len(names)}")
    if num_samples == 0:
        raise ChunkRejected("size", "chunk has no samples")
    if not np.all(np.isfinite(arr)):
        bad = int(np.count_nonzero(~np.isfinite(arr)))
        raise ChunkRejected("non_finite", f"chunk has {bad} NaN or infinite sample(s)")
    if not math.isfinite(stamp):
        raise ChunkRejected("stamp", f"stamp {stamp!r} is not finite")
    return arr
