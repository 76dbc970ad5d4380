"""The re-calibration table: the shipped default model on another day's sessions with the
ring turned by 0 to 360 degrees in steps of 15, unadapted, after the synchronisation
gesture (2 s of one gesture), after 1 s and 2 s of every class, and a full new
calibration (emg_classifier.recalibration_study); the same every 45 degrees on a day with
4 times the noise. Writes docs/adaptation_vs_rotation.png, prints the tables
docs/classifier.md shows, and exits 1 if a goal is missed at the default noise: after the
sync gesture within 3 points of the unturned accuracy at every angle, after 1 s of every
class at least the full calibration's accuracy minus 2 points.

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
from emg_classifier.recalibration_study import (CONDITIONS, StudyDay,  # noqa: E402
                                                accuracies_at)

#: (noise scale, angles [deg]) of the two tables
TABLES = ((1.0, list(range(0, 361, 15))), (4.0, list(range(0, 361, 45))))
SYNC_MARGIN, CLASSES_MARGIN = 0.03, 0.02


def row(job, protocol, training, shifts, weights):
    """The accuracies at one (noise scale, angle)."""
    noise, angle = job
    model = ClassifierModel.load(ROOT / "config" / "default_model.json")
    return accuracies_at(model, float(angle), protocol, training, shifts, weights,
                         StudyDay(noise_scale=noise))


def plot(tables, out):
    """One panel per noise scale: accuracy against the angle, per condition."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(tables), figsize=(11, 4), sharey=True)
    for ax, (noise, angles, rows) in zip(axes, tables):
        for name, style in zip(CONDITIONS, ("o-", "s-", "^-", "v-", "k--")):
            ax.plot(angles, [100 * r["accuracy"][name] for r in rows], style, ms=4,
                    label=name)
        ax.set_xlabel("ring rotation [deg] (electrode spacing 45 deg)")
        ax.set_xticks(range(0, 361, 45))
        ax.set_title(f"another day, noise x{noise:g}")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("accuracy on the other day [%]")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def print_table(noise, angles, rows) -> None:
    """The markdown table of one noise scale."""
    print(f"noise x{noise:g}:")
    print("| rotation | found (sync) | " + " | ".join(CONDITIONS) + " |")
    print("|---" * (len(CONDITIONS) + 2) + "|")
    for angle, r in zip(angles, rows):
        print(f"| {angle} deg | {r['rotation']['sync gesture']:.1f} deg | "
              + " | ".join(f"{r['accuracy'][c] * 100:.1f} %" for c in CONDITIONS) + " |")


def missed_goals(angles, rows) -> list:
    """The goals each angle misses."""
    unturned = rows[0]["accuracy"]["unadapted"]
    missed = []
    for angle, r in zip(angles, rows):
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
    jobs = [(noise, angle) for noise, angles in TABLES for angle in angles]
    results = {}
    with ProcessPoolExecutor(max_workers=2) as pool:
        for job, r in zip(jobs, pool.map(work, jobs)):
            results[job] = r
            said = ", ".join(f"{k} {v * 100:.1f} %" for k, v in r["accuracy"].items())
            print(f"noise x{job[0]:g} {job[1]:3d} deg: {said}", flush=True)
    tables = [(noise, angles, [results[(noise, a)] for a in angles]) for noise, angles in TABLES]
    out = ROOT / "docs" / "adaptation_vs_rotation.png"
    plot(tables, out)
    for table in tables:
        print_table(*table)
    print(out)
    missed = missed_goals(*tables[0][1:])
    for line in missed:
        print(f"goal missed: {line}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
