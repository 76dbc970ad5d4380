"""Our features agree with LibEMG 2.0.3 on identical windows, to 1e-9 relative.

LibEMG runs in its own environment (it pins numpy<2); see tools/ref_env.sh.
"""
import numpy as np
import pytest

from emg_classifier.dsp import StreamingFilter, plan_filters, sliding_windows
from emg_classifier.features import FeatureConfig, FeatureExtractor, mdf, mnf, ssc, weng, zc
from emg_hand_sim.forearm.synthesis import ForearmConfig, SyntheticForearm
from refenv import libemg_features

RTOL = 1e-9


def synthetic_windows(fs, seconds=3.0, window_s=0.2, inc_s=0.05):
    """Filtered synthetic EMG through several intents, cut into windows."""
    arm = SyntheticForearm(ForearmConfig(sample_rate=fs))
    filt = StreamingFilter(plan_filters(fs).sos(), 8)
    parts = []
    for cls, level in [("rest", 0.0), ("hand_close", 0.8), ("wrist_flexion", 0.4),
                       ("select_tripod", 0.6)]:
        arm.set_intent(cls, level)
        parts.append(filt.process(arm.generate(int(fs * seconds / 4))))
    x = np.vstack(parts)
    return x, sliding_windows(x, int(window_s * fs), int(inc_s * fs))


def assert_close(ours, theirs, name):
    ours, theirs = np.asarray(ours, float), np.asarray(theirs, float)
    assert ours.shape == theirs.shape, (name, ours.shape, theirs.shape)
    scale = np.maximum(np.abs(theirs), 1e-300)
    rel = np.max(np.abs(ours - theirs) / scale)
    assert rel <= RTOL, f"{name}: max relative difference {rel:.3g}"


@pytest.mark.parametrize("fs", [1000.0, 2000.0])
def test_time_and_frequency_features_match_libemg(tmp_path, fs):
    x, w = synthetic_windows(fs)
    names = ["MAV", "ZC", "SSC", "WL", "RMS", "MNF", "MDF"]
    ref = libemg_features(tmp_path, w, names, fs)
    ours = FeatureExtractor(FeatureConfig(features=tuple(names), sample_rate=fs,
                                          window=w.shape[2], increment=int(0.05 * fs)))
    got = ours.extract(w)
    for i, n in enumerate(names):
        assert_close(got[:, i, :], ref[n], n)
    # The fast sliding path, from the continuous signal, gives the same values.
    slid = ours.extract_sliding(x)
    for i, n in enumerate(names):
        assert_close(slid[:, i, :], ref[n], f"{n} (sliding)")
    # Not a vacuous comparison: the features vary across windows.
    assert np.std(ref["MAV"]) > 0 and np.std(ref["ZC"]) > 0 and np.std(ref["MDF"]) > 0


def test_ssc_threshold_matches_libemg(tmp_path):
    x, w = synthetic_windows(1000.0)
    thr = float(np.median(np.abs(np.diff(w, axis=-1))) ** 2)
    ref = libemg_features(tmp_path, w, ["SSC"], 1000.0, ssc_threshold=thr)
    assert_close(ssc(w, thr), ref["SSC"], "SSC threshold")
    assert np.any(ssc(w, thr) != ssc(w, 0.0))   # the threshold changes the counts


def test_wavelet_energy_matches_libemg_with_its_wavelet_and_depth(tmp_path):
    # LibEMG's WENG: sym8 at floor(log2(fs/2) - 1) levels. Ours takes both as parameters
    # (our default is db4 at the deepest level the window supports; see features.weng).
    fs = 1000.0
    x, w = synthetic_windows(fs)
    ref = libemg_features(tmp_path, w, ["WENG"], fs)
    level = int(np.floor(np.log(fs / 2) / np.log(2) - 1))
    ours = weng(w, wavelet="sym8", level=level)          # (n, C, L+1)
    # LibEMG stacks per level: [cA_L for all channels, cD_L for all channels, ...].
    ours_flat = np.concatenate([ours[:, :, j] for j in range(ours.shape[2])], axis=1)
    assert_close(ours_flat, ref["WENG"], "WENG")


def test_zc_threshold_definition():
    # LibEMG's ZC has no threshold; ours at 0 equals it (checked above), and a threshold
    # only removes crossings whose step is smaller than it.
    w = np.array([[[1.0, -1.0, 0.1, -0.1, 0.0, 2.0, -2.0]]])
    assert zc(w)[0, 0] == 4          # 0 is no crossing: (-0.1, 0) and (0, 2) do not count
    assert zc(w, threshold=0.5)[0, 0] == 3   # drops the 0.2 step of (0.1, -0.1)
    assert zc(w, threshold=4.0)[0, 0] == 1


def test_spectral_features_of_a_pure_tone():
    # Independent check: a 128 Hz tone, windows of 256 samples at 1024 Hz (no zero padding,
    # bin-centred): mean and median frequency are the tone's.
    fs, f0 = 1024.0, 128.0
    t = np.arange(256) / fs
    w = np.sin(2 * np.pi * f0 * t)[None, None, :]
    assert mnf(w, fs)[0, 0] == pytest.approx(f0, rel=1e-9)
    assert mdf(w, fs)[0, 0] == pytest.approx(f0)


@pytest.mark.parametrize("window,increment", [(200, 50), (150, 50), (200, 30), (64, 64)])
def test_sliding_path_equals_direct_path(window, increment):
    # Long enough to cross the sliding path's processing segments (64 blocks), with
    # thresholds, including windows that are not a multiple of the increment (fallback).
    rng = np.random.default_rng(9)
    x = rng.standard_normal((23456, 3)) * 1e-4
    x[100:140] = 0.0                       # exact zeros: neither crossings nor slope changes
    cfg = FeatureConfig(features=("MAV", "ZC", "SSC", "WL", "RMS", "MNF"), sample_rate=1000.0,
                        window=window, increment=increment, zc_threshold=5e-5,
                        ssc_threshold=1e-9)
    fe = FeatureExtractor(cfg)
    direct = fe.extract(sliding_windows(x, window, increment))
    slid = fe.extract_sliding(x)
    assert slid.shape == direct.shape == ((x.shape[0] - window) // increment + 1, 6, 3)
    assert np.allclose(slid, direct, rtol=1e-12, atol=0)
