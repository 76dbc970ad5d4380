"""LDA training and prediction speed: this project against scikit-learn on identical data.

Features of the default synthetic calibration session (Hudgins + RMS, log amplitudes,
8 channels: 40 inputs, 14 classes). Training: best of 5 fits, with and without
shrinkage. Prediction: one window at a time, as the classifier node does it (our
``predict_one`` against scikit-learn's ``predict_proba`` on a 1-row array), and in a batch.

Last line: ``lda_predict_speedup_vs_sklearn: X`` (single-window, ours over theirs).
"""
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sklearn.discriminant_analysis import LinearDiscriminantAnalysis  # noqa: E402

from emg_classifier.lda import LDA  # noqa: E402
from emg_classifier.model import ClassifierModel  # noqa: E402
from emg_classifier.pipeline import PipelineConfig  # noqa: E402
from emg_classifier.training import synthetic_session, windows_of  # noqa: E402
from emg_hand_sim.forearm.synthesis import ForearmConfig, all_classes  # noqa: E402


def best(fn, n):
    b = np.inf
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        b = min(b, time.perf_counter() - t0)
    return b


def main() -> None:
    model = ClassifierModel.load(ROOT / "config" / "default_model.json")
    data = windows_of(synthetic_session(ForearmConfig(), all_classes(), repetitions=1),
                      PipelineConfig())
    x, y = model.vectorize(data.values), data.labels
    print(f"training set: {x.shape[0]} windows x {x.shape[1]} inputs, {len(set(y))} classes")
    for name, ours_kw, sk_kw in [("no shrinkage", {}, {}),
                                 ("Ledoit-Wolf", {"shrinkage": "auto"},
                                  {"solver": "lsqr", "shrinkage": "auto"})]:
        t_ours = best(lambda: LDA(**ours_kw).fit(x, y), 5)
        t_sk = best(lambda: LinearDiscriminantAnalysis(**sk_kw).fit(x, y), 5)
        print(f"train ({name}): ours {t_ours * 1e3:.2f} ms, sklearn {t_sk * 1e3:.2f} ms, "
              f"ratio {t_sk / t_ours:.2f}")
    ours = LDA(shrinkage="auto").fit(x, y)
    ref = LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto").fit(x, y)
    rows = x[:2000]
    n = len(rows)

    def ours_single():
        for r in rows:
            ours.predict_one(r)

    def sk_single():
        for r in rows:
            ref.predict_proba(r[None, :])

    t_ours1 = best(ours_single, 3) / n
    t_sk1 = best(sk_single, 3) / n
    t_oursb = best(lambda: ours.predict_proba(x), 5)
    t_skb = best(lambda: ref.predict_proba(x), 5)
    print(f"predict one window: ours {t_ours1 * 1e6:.1f} us, sklearn {t_sk1 * 1e6:.1f} us")
    print(f"predict batch of {x.shape[0]}: ours {t_oursb * 1e3:.2f} ms, sklearn "
          f"{t_skb * 1e3:.2f} ms, ratio {t_skb / t_oursb:.2f}")
    agree = np.mean(ours.predict(x) == ref.predict(x))
    print(f"label agreement {agree * 100:.2f} %, max posterior difference "
          f"{np.max(np.abs(ours.predict_proba(x) - ref.predict_proba(x))):.1e}")
    print(f"lda_predict_speedup_vs_sklearn: {t_sk1 / t_ours1:.2f}")


if __name__ == "__main__":
    main()
