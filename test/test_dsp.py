"""Streaming filters, filter adaptation to the sample rate, and windowing."""
import numpy as np
import pytest
from scipy import signal

from emg_classifier.dsp import StreamingFilter, Windower, plan_filters, sliding_windows


@pytest.mark.parametrize("fs", [200.0, 1000.0, 2000.0, 4000.0])
def test_chunked_filtering_equals_whole_signal(fs):
    rng = np.random.default_rng(3)
    x = rng.standard_normal((int(fs * 2), 4))
    sos = plan_filters(fs).sos()
    whole = signal.sosfilt(sos, x, axis=0)          # scipy on the whole signal, zero state
    f = StreamingFilter(sos, 4)
    cuts = np.sort(rng.choice(np.arange(1, x.shape[0]), 40, replace=False))
    parts = np.split(x, cuts)
    parts.insert(3, x[:0])                           # an empty chunk changes nothing
    got = np.vstack([f.process(p) for p in parts])
    assert np.max(np.abs(got - whole)) < 1e-12
    f.reset()
    assert np.max(np.abs(f.process(x) - whole)) < 1e-12


def test_filter_response_matches_plan():
    fs = 1000.0
    plan = plan_filters(fs)
    assert (plan.highpass, plan.lowpass, plan.notch) == (20.0, 450.0, 50.0)
    w, h = signal.sosfreqz(plan.sos(), worN=[5.0, 50.0, 100.0, 200.0, 490.0], fs=fs)
    gain = np.abs(h)
    assert gain[0] < 1e-2            # 5 Hz (motion, baseline wander): below -40 dB
    assert gain[1] < 1e-3            # 50 Hz power line notched
    assert 0.95 < gain[2] < 1.05 and 0.95 < gain[3] < 1.05   # EMG band passes
    assert gain[4] < 0.5             # above the 450 Hz edge


def test_low_sample_rate_adapts_to_high_pass_only():
    plan = plan_filters(200.0)       # Myo armband: Nyquist 100 Hz
    assert plan.highpass == 20.0 and plan.lowpass is None and plan.notch == 50.0
    assert "omitted" in plan.describe() and "450" in plan.describe()
    plan60 = plan_filters(200.0, notch=60.0)
    assert plan60.notch == 60.0
    plan_low = plan_filters(100.0, notch=50.0)   # notch at Nyquist does not fit
    assert plan_low.notch is None and "notch 50 Hz does not fit" in plan_low.describe()
    with pytest.raises(ValueError, match="high-pass 20 Hz does not fit"):
        plan_filters(40.0)


def test_windower_matches_sliding_windows_for_any_chunking():
    rng = np.random.default_rng(4)
    x = rng.standard_normal((5000, 3))
    ref = sliding_windows(x, 200, 50)
    for chunk in (1, 7, 20, 50, 333, 5000):
        w = Windower(200, 50, 3)
        got = []
        for i in range(0, len(x), chunk):
            got += w.push(x[i:i + chunk])
        assert len(got) == len(ref) == (5000 - 200) // 50 + 1
        for k, (end, win) in enumerate(got):
            assert end == 200 + 50 * k
            assert np.array_equal(win.T, ref[k])
