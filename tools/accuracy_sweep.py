"""Accuracy of the shipped default model as electrode shift and noise grow.

Held-out synthetic sessions (another session seed) with the electrode ring rotated by
0-30 degrees and the noise sources (amplifier noise, power line, cardiac and motion
artefacts, baseline wander) scaled by 1, 4 and 16. Writes docs/accuracy_vs_shift_noise.png
and prints the table docs/classifier.md shows.

    tools/bootstrap.sh python tools/accuracy_sweep.py
"""
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from emg_classifier.model import ClassifierModel  # noqa: E402
from emg_classifier.pipeline import PipelineConfig  # noqa: E402
from emg_classifier.training import assess, synthetic_session, windows_of  # noqa: E402
from emg_hand_sim.forearm.synthesis import ForearmConfig  # noqa: E402

SHIFTS = [0, 5, 10, 15, 20, 30]
NOISE = [1, 4, 16]


def main():
    model = ClassifierModel.load(ROOT / "config" / "default_model.json")
    pipe = PipelineConfig(**model.pipeline)
    base = ForearmConfig()
    acc = np.zeros((len(NOISE), len(SHIFTS)))
    for i, k in enumerate(NOISE):
        for j, s in enumerate(SHIFTS):
            cfg = base.with_(session_seed=3,
                             electrode_shift_deg=float(s)).with_noise_scale(k)
            rec = synthetic_session(cfg, model.classes, repetitions=1, seed_order=11)
            acc[i, j] = assess(model, windows_of(rec, pipe))["accuracy"]
            print(f"noise x{k:<3} shift {s:>2} deg: {acc[i, j] * 100:6.2f} %", flush=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for i, k in enumerate(NOISE):
        ax.plot(SHIFTS, acc[i] * 100, "o-", label=f"noise x{k}")
    ax.axhline(95, color="grey", ls=":", lw=1)
    ax.set_xlabel("electrode shift [deg] (electrode spacing 45 deg)")
    ax.set_ylabel("held-out accuracy [%]")
    ax.set_title("Default LDA model on sessions it was not trained on")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    out = ROOT / "docs" / "accuracy_vs_shift_noise.png"
    fig.savefig(out, dpi=110)
    print("| noise \\ shift | " + " | ".join(f"{s} deg" for s in SHIFTS) + " |")
    print("|---" * (len(SHIFTS) + 1) + "|")
    for i, k in enumerate(NOISE):
        print(f"| x{k} | " + " | ".join(f"{a * 100:.1f} %" for a in acc[i]) + " |")
    print(out)


if __name__ == "__main__":
    main()
