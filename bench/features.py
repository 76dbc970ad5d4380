"""Feature extraction speed: this project against LibEMG on the same windows.

8 channels at 2000 Hz, 200 ms windows every 50 ms, >= 20,000 windows, the Hudgins set
(MAV, ZC, SSC, WL) plus RMS. LibEMG runs in its reference environment (it pins
numpy<2) on the same signal, windowed by its own get_windows; both timings are the best
of several repetitions in one run of this script. Also reports the per-increment
processing time of the features node's pipeline (filter, window, features) at
8 channels x 2000 Hz in 20 ms chunks.

Last line: ``features_speedup_vs_libemg: X`` (our windows per second over LibEMG's).
"""
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from emg_classifier.dsp import sliding_windows  # noqa: E402
from emg_classifier.features import FeatureConfig, FeatureExtractor  # noqa: E402
from emg_classifier.pipeline import FeaturePipeline, PipelineConfig  # noqa: E402

FS, WIN, INC, CH = 2000.0, 400, 100, 8
N_WINDOWS = 20000
FEATURES = ("MAV", "ZC", "SSC", "WL", "RMS")
REPEAT = 3


def best_of(fn, repeat=REPEAT):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    n = (N_WINDOWS - 1) * INC + WIN
    rng = np.random.default_rng(0)
    x = rng.standard_normal((n, CH)) * 1e-4
    ours = FeatureExtractor(FeatureConfig(features=FEATURES, sample_rate=FS, window=WIN,
                                          increment=INC))
    t_slide, f_slide = best_of(lambda: ours.extract_sliding(x))
    windows = sliding_windows(x, WIN, INC)
    t_direct, f_direct = best_of(lambda: ours.extract(windows))
    assert f_slide.shape == (N_WINDOWS, len(FEATURES), CH)

    ref_py = subprocess.run(["bash", str(ROOT / "tools" / "ref_env.sh")], check=True,
                            capture_output=True, text=True).stdout.strip().splitlines()[-1]
    with tempfile.TemporaryDirectory() as tmp:
        src, dst = Path(tmp) / "in.npz", Path(tmp) / "out.npz"
        np.savez(src, signal=x, window=WIN, increment=INC, features=np.array(FEATURES),
                 fs=FS, repeat=REPEAT)
        subprocess.run([ref_py, str(ROOT / "test" / "reference" / "libemg_features.py"),
                        str(src), str(dst)], check=True)
        with np.load(dst) as r:
            t_libemg = float(r["seconds_best"])
            ref = {k: r[k] for k in FEATURES}
            n_ref = int(r["n_windows"])
            versions = (str(r["libemg_version"]), str(r["numpy_version"]))
    assert n_ref == N_WINDOWS
    worst = max(float(np.max(np.abs(f_slide[:, i] - ref[k]) / np.maximum(np.abs(ref[k]), 1e-300)))
                for i, k in enumerate(FEATURES))

    # The node's per-increment work: filter + window + features, 20 ms chunks of 40 samples.
    pipe = FeaturePipeline(PipelineConfig(features="hudgins_rms"))
    names = [f"ch{i}" for i in range(CH)]
    chunk = int(0.02 * FS)
    per_chunk, windows_out = [], 0
    for k in range(3000):
        data = x[k * chunk:(k + 1) * chunk]
        t0 = time.perf_counter()
        windows_out += len(pipe.process(FS, names, chunk, data.ravel(), k * 0.02, k))
        per_chunk.append(time.perf_counter() - t0)
    per_chunk = np.array(per_chunk[50:])
    per_increment = per_chunk.sum() / max(1, windows_out) * 1e3 * (3000 - 50) / 3000

    def rate(t):
        return N_WINDOWS / t

    print(f"windows: {N_WINDOWS} (8 ch x 2000 Hz, 200 ms / 50 ms), "
          f"features: {', '.join(FEATURES)}")
    print(f"libemg {versions[0]} (numpy {versions[1]}): {rate(t_libemg):,.0f} windows/s")
    print(f"ours, sliding (offline path): {rate(t_slide):,.0f} windows/s")
    print(f"ours, per-window batch: {rate(t_direct):,.0f} windows/s")
    print(f"max relative difference to libemg: {worst:.2e}")
    print(f"features node pipeline at 8 ch x 2000 Hz: {per_increment:.3f} ms per 50 ms increment "
          f"(chunk median {np.median(per_chunk) * 1e3:.3f} ms, p99 "
          f"{np.percentile(per_chunk, 99) * 1e3:.3f} ms per 20 ms chunk)")
    print(f"features_direct_speedup_vs_libemg: {t_libemg / t_direct:.2f}")
    print(f"features_speedup_vs_libemg: {t_libemg / t_slide:.2f}")


if __name__ == "__main__":
    main()
