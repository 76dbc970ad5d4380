"""Streaming EMG conditioning: band-pass and notch filters that keep state across chunks,
and windowing (pure Python: numpy and scipy).

The filters are second-order sections (:func:`scipy.signal.sosfilt`) whose state carries
from one chunk to the next, so that filtering a stream chunk by chunk gives the same
output as filtering the whole recording at once (from rest, zero initial state).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

#: Fraction of the Nyquist frequency above which a filter edge is considered not to fit.
NYQUIST_MARGIN = 0.95


@dataclass(frozen=True)
class FilterPlan:
    """The filters chosen for one sample rate, and why."""

    sample_rate: float
    highpass: float | None      # [Hz] lower band edge, None when omitted
    lowpass: float | None       # [Hz] upper band edge, None when omitted
    notch: float | None         # [Hz] power-line notch, None when omitted
    notch_q: float
    order: int
    notes: tuple[str, ...] = ()

    def describe(self) -> str:
        parts = []
        if self.highpass and self.lowpass:
            parts.append(f"band-pass {self.highpass:g}-{self.lowpass:g} Hz (Butterworth, "
                         f"order {self.order} per edge)")
        elif self.highpass:
            parts.append(f"high-pass {self.highpass:g} Hz (Butterworth, order {self.order})")
        elif self.lowpass:
            parts.append(f"low-pass {self.lowpass:g} Hz (Butterworth, order {self.order})")
        else:
            parts.append("no band filter")
        parts.append(f"notch {self.notch:g} Hz (Q {self.notch_q:g})" if self.notch else "no notch")
        text = f"at {self.sample_rate:g} Hz: " + ", ".join(parts)
        if self.notes:
            text += " — " + "; ".join(self.notes)
        return text

    def sos(self) -> np.ndarray:
        """The cascade as second-order sections (band filter, then notch)."""
        fs = self.sample_rate
        sections = []
        if self.highpass and self.lowpass:
            sections.append(signal.butter(self.order, [self.highpass, self.lowpass],
                                          btype="bandpass", fs=fs, output="sos"))
        elif self.highpass:
            sections.append(signal.butter(self.order, self.highpass, btype="highpass", fs=fs,
                                          output="sos"))
        elif self.lowpass:
            sections.append(signal.butter(self.order, self.lowpass, btype="lowpass", fs=fs,
                                          output="sos"))
        if self.notch:
            b, a = signal.iirnotch(self.notch, self.notch_q, fs=fs)
            sections.append(signal.tf2sos(b, a))
        if not sections:
            return np.array([[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]])
        return np.vstack(sections)


def plan_filters(sample_rate: float, highpass: float = 20.0, lowpass: float = 450.0,
                 notch: float = 50.0, notch_q: float = 30.0, order: int = 4) -> FilterPlan:
    """Choose the filters for ``sample_rate``, adapting edges that do not fit below Nyquist.

    ``highpass``/``lowpass``/``notch`` of 0 mean "none". An edge at or above
    ``NYQUIST_MARGIN`` times the Nyquist frequency is dropped (so at 200 Hz, the 450 Hz
    low-pass goes and the band-pass becomes a high-pass), and the plan says so.
    """
    if not (math.isfinite(sample_rate) and sample_rate > 0):
        raise ValueError(f"sample rate {sample_rate!r} Hz must be positive")
    nyq = sample_rate / 2.0
    limit = NYQUIST_MARGIN * nyq
    notes = []
    hp = highpass if highpass and highpass > 0 else None
    lp = lowpass if lowpass and lowpass > 0 else None
    nf = notch if notch and notch > 0 else None
    if lp is not None and lp >= limit:
        notes.append(f"low-pass {lp:g} Hz does not fit below {limit:g} Hz "
                     f"({NYQUIST_MARGIN:g} x Nyquist): omitted")
        lp = None
    if hp is not None and hp >= limit:
        raise ValueError(f"high-pass {hp:g} Hz does not fit below {limit:g} Hz at "
                         f"{sample_rate:g} Hz sampling")
    if hp is not None and lp is not None and hp >= lp:
        raise ValueError(f"high-pass {hp:g} Hz must be below low-pass {lp:g} Hz")
    if nf is not None and nf >= limit:
        notes.append(f"notch {nf:g} Hz does not fit below {limit:g} Hz: omitted")
        nf = None
    return FilterPlan(float(sample_rate), hp, lp, nf, float(notch_q), int(order), tuple(notes))


class StreamingFilter:
    """A multi-channel SOS filter whose state carries across chunks."""

    def __init__(self, sos: np.ndarray, channels: int):
        self.sos = np.asarray(sos, dtype=float)
        self.channels = int(channels)
        self.reset()

    def reset(self) -> None:
        """Back to rest (zero state), as after a restart of the stream."""
        self._zi = np.zeros((self.sos.shape[0], 2, self.channels))

    def process(self, chunk: np.ndarray) -> np.ndarray:
        """Filter ``chunk`` of shape (samples, channels); returns the same shape."""
        x = np.asarray(chunk, dtype=float)
        if x.ndim != 2 or x.shape[1] != self.channels:
            raise ValueError(f"chunk shape {x.shape} does not match {self.channels} channels")
        if x.shape[0] == 0:
            return x.copy()
        y, self._zi = signal.sosfilt(self.sos, x, axis=0, zi=self._zi)
        return y


class Windower:
    """Cut a stream into windows of ``window`` samples every ``increment`` samples.

    The first window ends at sample ``window`` (index window-1); each later one
    ``increment`` samples after the previous one, as in :func:`sliding_windows`.
    """

    def __init__(self, window: int, increment: int, channels: int):
        if window < 2 or increment < 1:
            raise ValueError(f"window {window} and increment {increment} samples: need "
                             f"window >= 2 and increment >= 1")
        self.window, self.increment, self.channels = int(window), int(increment), int(channels)
        self.reset()

    def reset(self) -> None:
        cap = self.window + max(self.increment, 1) + 4096
        self._buf = np.zeros((cap, self.channels))
        self._len = 0              # valid samples in the buffer
        self._total = 0            # samples pushed since reset
        self._next_end = self.window  # stream index (exclusive) where the next window ends

    def set_phase(self, skip: int) -> None:
        """Before the first push: let the first window end ``skip`` samples later (0 <=
        skip < increment), so that windows sit on a grid that started before this stream."""
        if self._total:
            raise RuntimeError("set_phase() after samples were pushed")
        if not 0 <= skip < self.increment:
            raise ValueError(f"skip {skip} not in [0, increment {self.increment})")
        self._next_end = self.window + int(skip)

    @property
    def samples_seen(self) -> int:
        return self._total

    def push(self, chunk: np.ndarray) -> list[tuple[int, np.ndarray]]:
        """Add samples; return every window completed: (end index exclusive, (window, C))."""
        x = np.asarray(chunk, dtype=float)
        out = []
        pos = 0
        while pos < x.shape[0]:
            room = self._buf.shape[0] - self._len
            if room == 0:
                # Keep the last window's worth of samples.
                keep = self.window
                self._buf[:keep] = self._buf[self._len - keep:self._len]
                self._len = keep
                room = self._buf.shape[0] - self._len
            # Never run past the end of the next window, so it can be emitted in order.
            need = self._next_end - self._total
            take = min(room, x.shape[0] - pos, max(need, 1))
            self._buf[self._len:self._len + take] = x[pos:pos + take]
            self._len += take
            self._total += take
            pos += take
            while self._total >= self._next_end:
                back = self._total - self._next_end
                end = self._len - back
                out.append((self._next_end, self._buf[end - self.window:end].copy()))
                self._next_end += self.increment
        return out


def sliding_windows(x: np.ndarray, window: int, increment: int) -> np.ndarray:
    """All windows of a whole recording, shape (n_windows, channels, window).

    Same windows as :class:`Windower` and as ``libemg.utils.get_windows``: window ``k``
    covers samples ``[k*increment, k*increment + window)``.
    """
    x = np.asarray(x, dtype=float)
    n = (x.shape[0] - window) // increment + 1
    if n <= 0:
        return np.zeros((0, x.shape[1], window))
    v = np.lib.stride_tricks.sliding_window_view(x, window, axis=0)[::increment]
    return np.ascontiguousarray(v[:n])
