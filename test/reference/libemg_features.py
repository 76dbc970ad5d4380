"""Run in the LibEMG reference environment: compute LibEMG features of given windows.

    python libemg_features.py IN.npz OUT.npz

IN holds ``windows`` (n, channels, samples) or ``signal`` (samples, channels) with
``window`` and ``increment`` [samples], ``features`` (names), ``fs`` and optional
``ssc_threshold``; OUT gets one array per feature, and ``seconds`` per feature when
``repeat`` > 0 is given (timing for bench/features.py).
"""
import sys
import time

import numpy as np
from libemg.feature_extractor import FeatureExtractor


def main() -> None:
    src, dst = sys.argv[1], sys.argv[2]
    data = np.load(src, allow_pickle=False)
    if "windows" in data:
        windows = data["windows"]
    else:  # a continuous signal, windowed by LibEMG itself (not timed)
        from libemg.utils import get_windows
        windows = get_windows(data["signal"], int(data["window"]), int(data["increment"]))
    names = [str(n) for n in data["features"]]
    fs = float(data["fs"])
    params = {"MNF_fs": fs, "MDF_fs": fs, "WENG_fs": fs,
              "SSC_threshold": float(data["ssc_threshold"]) if "ssc_threshold" in data else 0.0}
    fe = FeatureExtractor()
    out = {}
    repeat = int(data["repeat"]) if "repeat" in data else 0
    t0 = time.perf_counter()
    feats = fe.extract_features(names, windows, feature_dic=params)
    out["seconds_first"] = np.array(time.perf_counter() - t0)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fe.extract_features(names, windows, feature_dic=params)
        best = min(best, time.perf_counter() - t0)
    out["seconds_best"] = np.array(best if repeat else out["seconds_first"])
    for k, v in feats.items():
        out[k] = np.asarray(v, dtype=float)
    import libemg
    out["libemg_version"] = np.array(getattr(libemg, "__version__", "2.0.3"))
    out["numpy_version"] = np.array(np.__version__)
    out["n_windows"] = np.array(windows.shape[0])
    np.savez(dst, **out)


if __name__ == "__main__":
    main()
