"""The re-calibration table: the shipped default model on another day's sessions with the
ring turned by 0 to 360 degrees in steps of 15, unadapted, after the synchronisation
gesture (2 s of one gesture), after 1 s and 2 s of every class, and a full new
calibration (emg_classifier.recalibration_study). Writes docs/adaptation_vs_rotation.png,
prints the table docs/classifier.md shows, and exits 1 if a goal is missed: after the sync
gesture within 3 points of the unturned accuracy at every angle, after 1 s of every class
at least the full calibration's accuracy minus 2 points.

    make adaptation        (tools/bootstrap.sh python tools/adaptation_table.py)
"""
import sys
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from emg_classifier import train_cli  # noqa: E402
from emg_classifier.adaptation import AdaptationConfig  # noqa: E402
from emg_classifier.model import ClassifierModel  # noqa: E402
from emg_classifier.recalibration_study import CONDITIONS, accuracies_at  # noqa: E402

ANGLES = list(range(0, 361, 15))
SYNC_MARGIN, CLASSES_MARGIN = 0.03, 0.02


def row(angle, protocol, training, shifts, weights):
    """The accuracies at one angle."""
    model = ClassifierModel.load(ROOT / "config" / "default_model.json")
    return accuracies_at(model, float(angle), protocol, training, shifts, weights)


def plot(rows, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4))
    for name, style in zip(CONDITIONS, ("o-", "s-", "^-", "v-", "k--")):
        ax.plot(ANGLES, [100 * r["accuracy"][name] for r in rows], style, ms=4, label=name)
    ax.set_xlabel("ring rotation [deg] (electrode spacing 45 deg)")
    ax.set_ylabel("accuracy on the other day [%]")
    ax.set_xticks(range(0, 361, 45))
    ax.set_title("Default model on another day's sessions, ring turned")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def missed_goals(rows) -> list:
    """The goals each angle misses."""
    unturned = rows[0]["accuracy"]["unadapted"]
    missed = []
    for angle, r in zip(ANGLES, rows):
        a = r["accuracy"]
        if a["sync gesture"] < unturned - SYNC_MARGIN:
            missed.append(f"{angle} deg: sync gesture {a['sync gesture']:.3f} < unturned "
                          f"{unturned:.3f} - {SYNC_MARGIN}")
        if a["1 s of every class"] < a["full calibration"] - CLASSES_MARGIN:
            missed.append(f"{angle} deg: 1 s of every class {a['1 s of every class']:.3f} < "
                          f"full calibration {a['full calibration']:.3f} - {CLASSES_MARGIN}")
    return missed


def main() -> int:
    cfg = train_cli.load_config(train_cli.default_config())
    training, shifts = train_cli.training_of(cfg)
    work = partial(row, protocol=cfg.get("protocol", {}), training=training, shifts=shifts,
                   weights=AdaptationConfig.from_config(cfg))
    with ProcessPoolExecutor(max_workers=2) as pool:
        rows = []
        for angle, r in zip(ANGLES, pool.map(work, ANGLES)):
            rows.append(r)
            said = ", ".join(f"{k} {v * 100:.1f} %" for k, v in r["accuracy"].items())
            print(f"{angle:3d} deg: {said}", flush=True)
    out = ROOT / "docs" / "adaptation_vs_rotation.png"
    plot(rows, out)
    print("| rotation | rotation found (sync) | " + " | ".join(CONDITIONS) + " |")
    print("|---" * (len(CONDITIONS) + 2) + "|")
    for angle, r in zip(ANGLES, rows):
        print(f"| {angle} deg | {r['rotation']['sync gesture']:.1f} deg | "
              + " | ".join(f"{r['accuracy'][c] * 100:.1f} %" for c in CONDITIONS) + " |")
    print(out)
    missed = missed_goals(rows)
    for line in missed:
        print(f"goal missed: {line}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
