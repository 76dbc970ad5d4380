"""Figures drawn from a recorded bag (matplotlib, no display needed).

    python -m emg_hand_sim.figures BAG OUT_DIR      # every figure the bag has data for
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_emg(bag, out) -> Path:
    """Raw EMG of one channel, MAV of every channel, and the intent cues over time."""
    from emg_hand_sim.recording import read_bag, stamp_sec
    plt = _plt()
    msgs = read_bag(bag, {"/emg/raw", "/emg/features", "/emg/intent"})
    raws = [m for _, m in msgs.get("/emg/raw", [])]
    feats = [m for _, m in msgs.get("/emg/features", [])]
    intents = [m for _, m in msgs.get("/emg/intent", [])]
    if not raws:
        raise ValueError(f"{bag}: no raw EMG to plot")
    t0 = stamp_sec(raws[0].header)
    n_ch = len(raws[0].channel_names)
    x = np.vstack([np.asarray(m.data).reshape(m.num_samples, n_ch) for m in raws])
    t = t0 + np.arange(x.shape[0]) / raws[0].sample_rate - t0
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True,
                             gridspec_kw={"height_ratios": [2, 2, 1]})
    axes[0].plot(t, x[:, 0] * 1e6, lw=0.4)
    axes[0].set_ylabel(f"{raws[0].channel_names[0]} [uV]")
    axes[0].set_title("Synthetic surface EMG, features and intent")
    if feats:
        te = np.array([stamp_sec(m.header) for m in feats]) - t0
        mav = np.array([np.asarray(m.values)[:len(m.channel_names)] for m in feats])
        for c in range(mav.shape[1]):
            axes[1].plot(te, mav[:, c] * 1e6, lw=0.8, label=feats[0].channel_names[c])
        axes[1].set_ylabel("MAV [uV]")
        axes[1].legend(ncol=8, fontsize=7, loc="upper right")
    names = sorted({m.intent for m in intents}) or ["rest"]
    if intents:
        ti = [stamp_sec(m.header) - t0 for m in intents] + [t[-1]]
        yi = [names.index(m.intent) for m in intents]
        axes[2].step(ti, yi + [yi[-1]], where="post")
        axes[2].set_yticks(range(len(names)), names, fontsize=7)
    axes[2].set_xlabel("time [s]")
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Draw the figures of a recorded bag.")
    ap.add_argument("bag")
    ap.add_argument("out_dir")
    a = ap.parse_args(argv)
    out = Path(a.out_dir)
    print(plot_emg(a.bag, out / "emg_features.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
