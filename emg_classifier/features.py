"""EMG features of analysis windows (pure Python: numpy, PyWavelets).

Every function takes windows of shape (n_windows, channels, samples) — the layout of
LibEMG — and returns (n_windows, channels), or (n_windows, channels, levels) for the
wavelet energies. Definitions follow LibEMG's wherever both define a feature, so that
the values agree to rounding (see test/test_features_vs_libemg.py); where ours takes a
parameter LibEMG lacks (the ZC amplitude threshold), the LibEMG value is ours at 0.

:class:`FeatureExtractor` gathers a named feature set into the message layout
(features x channels), and :meth:`FeatureExtractor.extract_sliding` computes the
time-domain features of overlapping windows from per-increment block sums, which is how
the offline tools process whole recordings fast.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# ---------------------------------------------------------------------------- features


def mav(w: np.ndarray) -> np.ndarray:
    """Mean absolute value [V]: ``MAV = (1/N) sum_i |x_i|``."""
    return np.mean(np.abs(w), axis=-1)


def rms(w: np.ndarray) -> np.ndarray:
    """Root mean square [V]: ``RMS = sqrt((1/N) sum_i x_i^2)``."""
    return np.sqrt(np.mean(np.square(w), axis=-1))


def wl(w: np.ndarray) -> np.ndarray:
    """Waveform length [V]: ``WL = sum_{i=1}^{N-1} |x_{i+1} - x_i|`` (Hudgins et al. 1993)."""
    return np.sum(np.abs(np.diff(w, axis=-1)), axis=-1)


def zc(w: np.ndarray, threshold: float = 0.0) -> np.ndarray:
    """Zero crossings [count]: pairs of consecutive samples of strictly opposite sign
    whose difference is at least ``threshold`` [V] in magnitude.

    ``ZC = #{i : x_i x_{i+1} < 0 and |x_i - x_{i+1}| >= threshold}``. A sample exactly 0
    is no crossing (as in LibEMG, which counts sign changes of ``sign(x)`` of size 2); at
    ``threshold = 0`` this is LibEMG's ZC, which has no threshold.
    """
    a, b = w[..., :-1], w[..., 1:]
    cross = (a * b) < 0
    if threshold > 0:
        cross &= np.abs(a - b) >= threshold
    return np.count_nonzero(cross, axis=-1).astype(float)


def ssc(w: np.ndarray, threshold: float = 0.0) -> np.ndarray:
    """Slope sign changes [count]: ``SSC = #{i : (x_i - x_{i-1})(x_i - x_{i+1}) >= threshold}``
    for the inner samples ``1 <= i <= N-2``, ``threshold`` in V^2 (Hudgins et al. 1993;
    LibEMG's SSC with ``SSC_threshold``)."""
    mid = w[..., 1:-1]
    return np.count_nonzero((mid - w[..., :-2]) * (mid - w[..., 2:]) >= threshold,
                            axis=-1).astype(float)


def _nfft(n: int) -> int:
    return 1 if n == 0 else 1 << math.ceil(math.log2(n))


def _power_spectrum(w: np.ndarray, fs: float):
    """One-sided power spectrum of the windows zero-padded to the next power of two,
    bins 0 .. nfft/2 - 1 (the Nyquist bin excluded, as in LibEMG), and its frequencies."""
    n = w.shape[-1]
    nfft = _nfft(n)
    spec = np.fft.rfft(w, n=nfft, axis=-1)[..., : nfft // 2] / n
    power = spec.real ** 2 + spec.imag ** 2
    freqs = np.arange(nfft // 2) * (fs / nfft)
    return power, freqs


def mnf(w: np.ndarray, fs: float) -> np.ndarray:
    """Mean frequency [Hz]: ``MNF = sum_k f_k P_k / sum_k P_k`` over the one-sided power
    spectrum ``P`` of the window zero-padded to the next power of two (LibEMG's MNF)."""
    power, freqs = _power_spectrum(w, fs)
    return (power @ freqs) / np.sum(power, axis=-1)


def mdf(w: np.ndarray, fs: float) -> np.ndarray:
    """Median frequency [Hz]: the frequency ``f_k`` of the first bin at which the cumulative
    power exceeds half the total, on the same spectrum as :func:`mnf` (LibEMG's MDF)."""
    power, freqs = _power_spectrum(w, fs)
    cum = np.cumsum(power, axis=-1)
    k = np.argmax(cum > 0.5 * cum[..., -1:], axis=-1)
    return freqs[k]


def weng_levels(n_samples: int, wavelet: str = "db4", level: int = 0) -> int:
    """Decomposition depth: ``level`` if > 0, else the deepest PyWavelets allows for the
    window (``pywt.dwt_max_level``), at least 1."""
    import pywt
    if level > 0:
        return level
    return max(1, pywt.dwt_max_level(n_samples, pywt.Wavelet(wavelet).dec_len))


def weng(w: np.ndarray, wavelet: str = "db4", level: int = 0) -> np.ndarray:
    """Wavelet energy per decomposition level [log V^2]: the discrete wavelet transform of
    each window (``pywt.wavedec``, symmetric extension) to ``L`` levels gives coefficient
    sets ``[cA_L, cD_L, ..., cD_1]``, and ``WENG_j = ln(sum c_j^2 + 1e-10)`` for each
    (Khushaba et al.; LibEMG's WENG). Returns (n_windows, channels, L + 1).

    LibEMG fixes ``wavelet='sym8'`` and ``L = floor(log2(fs/2) - 1)`` (7 at 1000 Hz),
    deeper than a 200-sample window supports (PyWavelets warns, the deep levels are mostly
    boundary effects); our default is ``db4`` at the deepest level the window supports.
    With LibEMG's wavelet and level the values are LibEMG's.
    """
    import pywt
    import warnings
    lv = weng_levels(w.shape[-1], wavelet, level)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "level is too high" when deeper than max level
        coeffs = pywt.wavedec(w, wavelet=wavelet, level=lv, axis=-1)
    return np.stack([np.log(np.sum(c ** 2, axis=-1) + 1e-10) for c in coeffs], axis=-1)


# ------------------------------------------------------------------------ feature sets

#: Named feature sets. "hudgins" is the classic time-domain set (Hudgins et al. 1993),
#: in LibEMG's order (its group "HTD").
FEATURE_SETS: dict[str, tuple[str, ...]] = {
    "hudgins": ("MAV", "ZC", "SSC", "WL"),
    "hudgins_rms": ("MAV", "ZC", "SSC", "WL", "RMS"),
    "td_spectral": ("MAV", "ZC", "SSC", "WL", "RMS", "MNF", "MDF"),
    "all": ("MAV", "ZC", "SSC", "WL", "RMS", "MNF", "MDF", "WENG"),
}

FEATURES = ("MAV", "RMS", "WL", "ZC", "SSC", "MNF", "MDF", "WENG")

#: The features that are sums over the window of per-sample terms.
BLOCK_SUMMED = {"MAV", "RMS", "WL", "ZC", "SSC"}
#: The features that cannot be negative (amplitudes, counts, frequencies; WENG is a log).
NONNEGATIVE = {"MAV", "RMS", "WL", "ZC", "SSC", "MNF", "MDF"}


def resolve_features(spec) -> tuple[str, ...]:
    """A feature-set name, or a list of feature names, to a tuple of feature names."""
    if isinstance(spec, str):
        if spec in FEATURE_SETS:
            return FEATURE_SETS[spec]
        spec = [s.strip() for s in spec.split(",") if s.strip()]
    names = tuple(spec)
    bad = [n for n in names if n not in FEATURES]
    if bad or not names:
        raise ValueError(f"unknown feature(s) {bad or names}; features: {', '.join(FEATURES)}; "
                         f"sets: {', '.join(FEATURE_SETS)}")
    if len(set(names)) != len(names):
        raise ValueError(f"duplicate features in {names}")
    return names


def _block_sums(x: np.ndarray, inc: int, zc_thr: float, ssc_thr: float, wanted: set,
                segment_blocks: int = 64) -> dict[str, np.ndarray]:
    """Per-block sums of the per-sample terms of MAV, RMS, WL, ZC and SSC.

    Blocks are ``inc`` samples; the pair (i, i+1) and the triple centred at i belong to
    the block of sample i. Also returns each block's first triple term and last pair and
    triple terms, which windows subtract at their edges. Works segment by segment so that
    the temporaries stay in cache.
    """
    L, C = x.shape
    nb = L // inc
    out = {name: np.zeros((nb, C)) for name in ("abs", "sq", "wl", "zc", "ssc", "wl_last",
                                                "zc_last", "ssc_first", "ssc_last")}
    need_pairs = bool({"WL", "ZC", "SSC"} & wanted)
    for b0 in range(0, nb, segment_blocks):
        b1 = min(nb, b0 + segment_blocks)
        a, b = b0 * inc, b1 * inc
        seg = x[a:b]
        shape = (b1 - b0, inc, C)
        if "MAV" in wanted:
            np.abs(seg).reshape(shape).sum(axis=1, out=out["abs"][b0:b1])
        if "RMS" in wanted:
            np.square(seg).reshape(shape).sum(axis=1, out=out["sq"][b0:b1])
        if not need_pairs:
            continue
        # Samples a-1 .. b (edge-padded): dd[j] = x[a-1+j+1] - x[a-1+j].
        lo = x[a - 1:a] if a > 0 else x[0:1]
        hi = x[b:b + 1] if b < L else x[L - 1:L]
        ext = np.concatenate([lo, seg, hi])
        dd = np.diff(ext, axis=0)              # length (b-a)+1
        d = dd[1:]                             # pairs (i, i+1), i = a .. b-1
        if "WL" in wanted:
            ad = np.abs(d).reshape(shape)
            ad.sum(axis=1, out=out["wl"][b0:b1])
            out["wl_last"][b0:b1] = ad[:, -1]
        if "ZC" in wanted:
            z = (ext[1:-1] * ext[2:]) < 0
            if zc_thr > 0:
                z &= np.abs(d) >= zc_thr
            z = z.reshape(shape)
            out["zc"][b0:b1] = np.count_nonzero(z, axis=1)
            out["zc_last"][b0:b1] = z[:, -1]
        if "SSC" in wanted:
            # (x_i - x_{i-1})(x_i - x_{i+1}) = -dd[i-1] dd[i]
            t = (dd[:-1] * d) <= -ssc_thr
            t = t.reshape(shape)
            out["ssc"][b0:b1] = np.count_nonzero(t, axis=1)
            out["ssc_first"][b0:b1] = t[:, 0]
            out["ssc_last"][b0:b1] = t[:, -1]
    return out


@dataclass(frozen=True)
class FeatureConfig:
    features: tuple[str, ...] = FEATURE_SETS["hudgins_rms"]
    sample_rate: float = 1000.0       # [Hz]
    window: int = 200                 # [samples]
    increment: int = 50               # [samples]
    zc_threshold: float = 0.0         # [V]
    ssc_threshold: float = 0.0        # [V^2]
    wavelet: str = "db4"
    wavelet_level: int = 0            # 0: deepest the window supports


class FeatureExtractor:
    """A feature set over windows, in the message layout values[f * C + c]."""

    def __init__(self, config: FeatureConfig):
        self.cfg = config
        self.features = resolve_features(config.features)
        self._weng_levels = weng_levels(config.window, config.wavelet, config.wavelet_level) \
            if "WENG" in self.features else 0

    @property
    def names(self) -> list[str]:
        """Feature names as published: WENG expands to WENG_A<L>, WENG_D<L> .. WENG_D1."""
        out = []
        for f in self.features:
            if f == "WENG":
                L = self._weng_levels
                out += [f"WENG_A{L}"] + [f"WENG_D{j}" for j in range(L, 0, -1)]
            else:
                out.append(f)
        return out

    def extract(self, windows: np.ndarray) -> np.ndarray:
        """Features of windows (n, C, N): returns (n, F, C), F = len(self.names)."""
        w = np.asarray(windows, dtype=float)
        c = self.cfg
        cols = []
        for f in self.features:
            if f == "MAV":
                cols.append(mav(w)[:, None])
            elif f == "RMS":
                cols.append(rms(w)[:, None])
            elif f == "WL":
                cols.append(wl(w)[:, None])
            elif f == "ZC":
                cols.append(zc(w, c.zc_threshold)[:, None])
            elif f == "SSC":
                cols.append(ssc(w, c.ssc_threshold)[:, None])
            elif f == "MNF":
                cols.append(mnf(w, c.sample_rate)[:, None])
            elif f == "MDF":
                cols.append(mdf(w, c.sample_rate)[:, None])
            elif f == "WENG":
                cols.append(np.moveaxis(weng(w, c.wavelet, self._weng_levels), -1, 1))
        return np.concatenate(cols, axis=1)

    def extract_one(self, window: np.ndarray) -> np.ndarray:
        """Features of one window given as (samples, channels): returns (F, C)."""
        return self.extract(np.asarray(window, dtype=float).T[None])[0]

    def extract_sliding(self, x: np.ndarray) -> np.ndarray:
        """Features of every window of a whole recording x (samples, channels), the
        windows of :func:`emg_classifier.dsp.sliding_windows`: returns (n, F, C).

        MAV, RMS, WL, ZC and SSC are sums over the window of per-sample terms; when the
        window is a multiple of the increment, each window's sum is the sum of its blocks'
        sums (computed once per increment), minus the pair or triple terms that reach
        outside the window. The other features are computed per window. Equal to
        :meth:`extract` on the same windows up to floating-point rounding.
        """
        from emg_classifier.dsp import sliding_windows
        x = np.asarray(x, dtype=float)
        N, inc = self.cfg.window, self.cfg.increment
        n = (x.shape[0] - N) // inc + 1
        if n <= 0:
            return np.zeros((0, len(self.names), x.shape[1]))
        if N % inc != 0 or not (set(self.features) & BLOCK_SUMMED):
            return self.extract(sliding_windows(x, N, inc))
        out = self._block_summed(x, n)
        rest = [f for f in self.features if f not in BLOCK_SUMMED]
        if rest:
            sub = FeatureExtractor(FeatureConfig(**{**self.cfg.__dict__, "features": tuple(rest)}))
            other = sub.extract(sliding_windows(x, N, inc))
        cols, j = [], 0
        for f in self.features:
            if f in BLOCK_SUMMED:
                cols.append(out[f][:, None])
            else:
                width = self._weng_levels + 1 if f == "WENG" else 1
                cols.append(other[:, j:j + width])
                j += width
        return np.concatenate(cols, axis=1)

    def _block_summed(self, x: np.ndarray, n: int) -> dict:
        """The features of :data:`BLOCK_SUMMED` over the n sliding windows of x, each
        (n, C), from the sums of the blocks of one increment."""
        N, inc = self.cfg.window, self.cfg.increment
        k = N // inc
        used = (n - 1) * inc + N
        sums = _block_sums(x[:used], inc, self.cfg.zc_threshold, self.cfg.ssc_threshold,
                           set(self.features))

        def window(name: str) -> np.ndarray:
            blocks = sums[name]
            total = blocks[0:n].copy()
            for j in range(1, k):
                total += blocks[j:j + n]
            return total

        out = {}
        if "MAV" in self.features:
            out["MAV"] = window("abs") / N
        if "RMS" in self.features:
            out["RMS"] = np.sqrt(window("sq") / N)
        # A window [a, a+N) spans blocks a/inc .. a/inc + k - 1. Its pairs (i, i+1) are
        # i = a .. a+N-2: all the blocks' pairs but the last pair of its last block. Its
        # triples centred at i are a+1 .. a+N-2: all but the first centre of its first
        # block and the last centre of its last block.
        last_blk = np.arange(n) + k - 1
        if "WL" in self.features:
            out["WL"] = window("wl") - sums["wl_last"][last_blk]
        if "ZC" in self.features:
            out["ZC"] = window("zc") - sums["zc_last"][last_blk]
        if "SSC" in self.features:
            out["SSC"] = (window("ssc") - sums["ssc_first"][np.arange(n)]
                          - sums["ssc_last"][last_blk])
        return out
