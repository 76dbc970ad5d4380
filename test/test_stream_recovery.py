"""The raw-EMG stream recovers (emg_classifier.stream through the features pipeline): an
absurd chunk is rejected rather than taken as a gap, a stream that restarts (sequence back
to 0, a clock reset) or a wrong first chunk gives way to a consistent new stream after
``restart_chunks`` chunks, and one stray chunk never takes over."""
import numpy as np
import pytest

from emg_classifier.pipeline import FLAG_RESTARTED, ChunkRejected, FeaturePipeline

pytestmark = pytest.mark.faults
FS = 1000.0
NAMES = [f"ch{i}" for i in range(8)]
SIZE = 20
DT = SIZE / FS


def chunks(n, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.standard_normal((SIZE, 8)) * 1e-4 for _ in range(n)]


def good(p, data, k, t0=10.0, seq0=0):
    """Feed chunk k of the stream (stamps from t0, sequence from seq0)."""
    return p.process(FS, NAMES, SIZE, data[k].ravel(), t0 + k * DT, seq0 + k)


STRAYS = {
    "stamp 1e6 s ahead": dict(dt=1e6, kind="jump"),
    "sequence 2^63": dict(seq=2 ** 63, kind="jump"),
    "a valid chunk of 125 s": dict(size=125_000, kind="size"),
    "1e9 Hz": dict(fs=1e9, kind="sample_rate"),
    "50 Hz": dict(fs=50.0, kind="sample_rate"),
}
RESTARTS = {"sequence back to 0": dict(seq0=-30), "stamps 100 s behind": dict(t0=-100.0)}


@pytest.mark.parametrize("name", STRAYS)
def test_an_absurd_chunk_is_rejected_and_the_stream_goes_on(name):
    stray = STRAYS[name]
    data = chunks(40, seed=1)
    ref = FeaturePipeline()
    expected = [w for k in range(40) for w in good(ref, data, k)]
    p = FeaturePipeline()
    out = [w for k in range(20) for w in good(p, data, k)]
    size = stray.get("size", SIZE)
    with pytest.raises(ChunkRejected) as err:
        p.process(stray.get("fs", FS), NAMES, size, np.zeros(size * 8),
                  10.0 + 20 * DT + stray.get("dt", 0.0), stray.get("seq", 20))
    assert err.value.kind == stray["kind"]
    out += [w for k in range(20, 40) for w in good(p, data, k)]
    assert len(out) == len(expected) and p.guard.restarts == 0
    for a, b in zip(out, expected):
        assert np.array_equal(a.values, b.values) and a.flags == b.flags


@pytest.mark.parametrize("name", RESTARTS)
def test_a_restarted_stream_takes_over_after_restart_chunks(name):
    restart = RESTARTS[name]
    data = chunks(80, seed=2)
    p = FeaturePipeline()
    for k in range(30):
        good(p, data, k)
    n = p.cfg.restart_chunks
    t0, seq0 = 10.0 + restart.get("t0", 0.0), restart.get("seq0", 0)
    for k in range(30, 30 + n - 1):        # the new stream's first chunks: rejected
        with pytest.raises(ChunkRejected):
            good(p, data, k, t0=t0, seq0=seq0)
    out = []
    for k in range(30 + n - 1, 80):         # then it is the stream
        out += good(p, data, k, t0=t0, seq0=seq0)
    assert p.guard.restarts == 1 and "chunks in a row" in p.guard.last_restart
    assert out and out[0].flags & FLAG_RESTARTED and not any(w.flags for w in out[1:])
    # The new stream's windows are on its own clock, one increment apart, the first the
    # first full window of its first chunk taken (within an increment: the windows' grid).
    ends = np.array([w.end_time for w in out])
    assert np.allclose(np.diff(ends), p.increment / FS)
    start = t0 + (30 + n - 1) * DT
    first = start + (p.window - 1) / FS
    assert first - 1e-9 <= ends[0] <= first + p.increment / FS + 1e-9, (ends[0], first)


def test_a_wrong_first_chunk_gives_way_to_the_consistent_stream():
    data = chunks(40, seed=3)
    p = FeaturePipeline()
    p.process(FS, [f"e{i}" for i in range(8)], SIZE, np.zeros(SIZE * 8), 5.0, 0)
    n = p.cfg.restart_chunks
    for k in range(n - 1):
        with pytest.raises(ChunkRejected) as err:
            good(p, data, k)
        assert err.value.kind == "channels"
    out = [w for k in range(n - 1, 40) for w in good(p, data, k)]
    assert p.stream[1] == tuple(NAMES) and p.guard.restarts == 1 and out


def test_one_stray_chunk_among_good_ones_never_takes_over():
    data = chunks(60, seed=4)
    p = FeaturePipeline()
    for k in range(60):
        good(p, data, k)
        if k % 2:       # a second publisher's chunk between every two good ones
            with pytest.raises(ChunkRejected):
                p.process(FS, NAMES, SIZE, np.zeros(SIZE * 8), 500.0 + k * DT, k // 2)
    assert p.guard.restarts == 0
