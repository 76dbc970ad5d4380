"""The features pipeline (core of emg_features): contract checks, gaps, timing."""
import numpy as np
import pytest

from emg_classifier.features import FeatureConfig, FeatureExtractor
from emg_classifier.dsp import StreamingFilter, plan_filters, sliding_windows
from emg_classifier.pipeline import (FLAG_GAP, FLAG_RESTARTED, ChunkRejected, FeaturePipeline,
                                     PipelineConfig)

FS = 1000.0
NAMES = [f"ch{i}" for i in range(8)]


def chunks(n_chunks, size=20, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.standard_normal((size, 8)) * 1e-4 for _ in range(n_chunks)]


# The default window increment in samples (the node's; 25 at 1000 Hz).
INC = round(PipelineConfig().window_increment * FS)


def feed(p, data, t0=10.0, size=20, seq0=0):
    out = []
    for k, x in enumerate(data):
        out += p.process(FS, NAMES, size, x.ravel(), t0 + k * size / FS, seq0 + k)
    return out


def test_windows_equal_offline_filter_and_features():
    data = chunks(60)
    got = feed(FeaturePipeline(), data)
    x = np.vstack(data)
    y = StreamingFilter(plan_filters(FS).sos(), 8).process(x)
    ref = FeatureExtractor(FeatureConfig(sample_rate=FS, increment=INC)).extract(
        sliding_windows(y, 200, INC))
    assert len(got) == len(ref) == (1200 - 200) // INC + 1
    for w, r in zip(got, ref):
        assert np.allclose(w.values, r, rtol=1e-12, atol=0)
    # Timing: first window covers samples 0..199 of the stream starting at t0 = 10 s.
    assert got[0].start_time == pytest.approx(10.0) and got[0].end_time == pytest.approx(10.199)
    assert got[1].end_time == pytest.approx(10.199 + INC / FS)
    assert got[0].flags == FLAG_RESTARTED and got[1].flags == 0


BAD = {
    "channels": dict(names=NAMES[:7], size=20, data=lambda: np.zeros(140)),
    "size": dict(names=NAMES, size=20, data=lambda: np.zeros(150)),
    "non_finite": dict(names=NAMES, size=20, data=lambda: np.r_[np.zeros(159), np.nan]),
    "non_finite_inf": dict(names=NAMES, size=20, data=lambda: np.r_[np.inf, np.zeros(159)]),
    "sample_rate": dict(names=NAMES, size=20, data=lambda: np.zeros(160), fs=2000.0),
    "stamp_backwards": dict(names=NAMES, size=20, data=lambda: np.zeros(160), dt=-0.5),
    "renamed": dict(names=[f"e{i}" for i in range(8)], size=20, data=lambda: np.zeros(160)),
}


@pytest.mark.faults
@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_chunk_rejected_and_state_kept(case):
    good = chunks(30, seed=1)
    ref = feed(FeaturePipeline(), good)
    p = FeaturePipeline()
    out = feed(p, good[:15])
    b = BAD[case]
    t_next = 10.0 + 15 * 0.02
    with pytest.raises(ChunkRejected) as err:
        p.process(b.get("fs", FS), b["names"], b["size"], b["data"](),
                  t_next + b.get("dt", 0.0), 15)
    expected_kind = {"non_finite_inf": "non_finite", "renamed": "channels"}.get(case, case)
    assert err.value.kind == expected_kind
    # The next good chunk is processed as if the bad one never came.
    for k in range(15, 30):
        out += p.process(FS, NAMES, 20, good[k].ravel(), 10.0 + k * 0.02, k)
    assert len(out) == len(ref)
    for a, r in zip(out, ref):
        assert np.array_equal(a.values, r.values) and a.flags == r.flags


def test_gap_is_flagged_on_windows_that_span_it():
    data = chunks(40, seed=2)
    p = FeaturePipeline()
    out = feed(p, data[:20])
    # Chunks 20..22 are lost: the next one arrives with sequence 23 and a later stamp.
    for k in range(23, 40):
        out += p.process(FS, NAMES, 20, data[k].ravel(), 10.0 + k * 0.02, k)
    gap_index = 20 * 20          # stream sample index after which the gap lies
    # Windows that contain samples from both sides of the gap carry FLAG_GAP.
    flagged = [w for w in out if w.flags & FLAG_GAP]
    assert flagged, "no window flagged"
    # 200-sample windows every INC: exactly the windows whose span crosses index 400.
    n_cross = sum(1 for i in range(len(out)) if INC * i < gap_index < INC * i + 200)
    assert len(flagged) == n_cross
    # Times after the gap come from the stamps: 740 samples were received (400 before the
    # gap, then chunks 23..39); the last window ends at received sample `last`, which lies
    # in the chunk with sequence 23 + (last - 400) // 20.
    assert len(out) == (740 - 200) // INC + 1
    last = 199 + INC * ((740 - 200) // INC)
    seq, offset = 23 + (last - 400) // 20, (last - 400) % 20
    assert out[-1].end_time == pytest.approx(10.0 + seq * 0.02 + offset / FS)


@pytest.mark.faults
def test_sequence_going_back_rejected_but_jitter_accepted():
    p = FeaturePipeline()
    feed(p, chunks(5))
    with pytest.raises(ChunkRejected) as err:
        p.process(FS, NAMES, 20, np.zeros(160), 10.0 + 5 * 0.02, 3)
    assert err.value.kind == "sequence"
    # A stamp a fraction of a sample late is jitter, not a gap.
    p.process(FS, NAMES, 20, np.zeros(160), 10.0 + 5 * 0.02 + 0.0002, 5)
    assert not p._gaps


def test_late_start_cuts_the_same_windows():
    """A pipeline that starts at chunk 7 of a stream cuts the windows (same end stamps) of
    one that saw it from chunk 0, and after the filters' transient the same features."""
    data = chunks(120, seed=3)
    full = feed(FeaturePipeline(), data)
    late = feed(FeaturePipeline(), data[7:], t0=10.0 + 7 * 20 / FS, seq0=7)
    ends_full = {round(w.end_time * 1e6): w for w in full}
    ends_late = [round(w.end_time * 1e6) for w in late]
    # 7 chunks = 140 samples: without the phase the grid would be off by 140 mod 25 = 15.
    assert ends_late and all(e in ends_full for e in ends_late)
    assert late[0].end_time == pytest.approx(10.0 + (150 + 199) / FS)
    # The notch filter (Q 30) rings longest: ~1.5 s to settle to 1e-5.
    settled = [w for w in late if w.start_time > late[0].start_time + 1.5]
    assert len(settled) > 5
    for w in settled:
        ref = ends_full[round(w.end_time * 1e6)]
        assert np.allclose(w.values, ref.values, rtol=1e-4, atol=0)


def test_a_recordings_labelled_windows_are_the_same_however_it_is_chunked():
    """emg-train's windows (training.windows_of) do not depend on the chunk the recording
    is fed in: the live node's 20 ms chunks and the offline half second agree."""
    from emg_classifier.training import synthetic_session, windows_of
    from emg_hand_sim.forearm.synthesis import ForearmConfig
    rec = synthetic_session(ForearmConfig(), ["rest", "hand_close", "wrist_flexion"],
                            repetitions=1, levels=(0.5,), hold=1.5, rest=1.0)
    cfg = PipelineConfig(window_length=0.2, window_increment=0.025, features="hudgins_rms")
    live, offline = windows_of(rec, cfg, chunk=0.02), windows_of(rec, cfg, chunk=0.5)
    assert len(live.labels) > 100
    assert np.array_equal(live.labels, offline.labels)
    assert np.allclose(live.times, offline.times, rtol=0, atol=1e-9)
    assert np.allclose(live.values, offline.values, rtol=1e-12, atol=0)
