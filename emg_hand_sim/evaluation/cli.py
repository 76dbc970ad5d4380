"""``hand-eval``: run a suite of trials (grasp trials or tasks) and write their table.

    hand-eval SUITE.yaml [--workers N] [--address ADDR] [--out DIR] [--limit K]
              [--heatmap X,Y] [--metric M] [--graph N]

Every trial of the suite (``config/eval_*.yaml``, :mod:`emg_hand_sim.evaluation.suite`)
runs on Ray, on N workers of a local instance (default 2), or on the cluster at
``--address``; ``--workers 0`` runs them one after another in this process, without Ray,
with the same results. Writes ``DIR/trials.parquet`` and ``DIR/trials.csv`` (a row per
trial: its task, every factor and every metric), ``DIR/success.png`` (the success rate
over two factors, default grasp and object; for a task, its completion) and
``DIR/<metric>.png`` (a metric's distribution per grasp, default the hold force, for pick
and place the peak grip force), and prints a summary: the success rate and the median
metrics per grasp and object. A suite of several tasks (``parts``) has each task's plots
and summary, the plots named ``DIR/<task>_success.png`` and ``DIR/<task>_<metric>.png``.
``--graph N`` also runs the first N trials the node graph
can run through it (:mod:`emg_hand_sim.evaluation.graph_compare`), writes
``DIR/graph.csv`` and prints whether each agrees with the trial in one process. A suite
file that cannot be run is one line and exit 2; a trial that raises is a failed row whose
``error`` says why, the others run on, and the exit status is 1. Run as a program, it
starts a local Ray instance only inside a network namespace with only loopback up where
the system permits one (:mod:`emg_hand_sim.common.netns`): Ray's processes talk over the
machine's address otherwise.
"""
from __future__ import annotations

import argparse
import math
import sys
from collections import defaultdict
from pathlib import Path
from typing import NamedTuple

import numpy as np

from emg_hand_sim.common import netns
from emg_hand_sim.evaluation.plots import plot_metric, plot_success
from emg_hand_sim.evaluation.runner import run_rows
from emg_hand_sim.evaluation.suite import (Part, SuiteError, load_suite, suite_parts,
                                           trial_spec)
from emg_hand_sim.evaluation.tasks import TASK_KINDS, Task


def write_table(rows: list, out: Path) -> tuple[Path, Path]:
    """The trials' rows as Parquet and CSV in ``out``; the columns are every row's (a
    suite of several tasks has each task's metrics), empty where a row has none."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq
    out.mkdir(parents=True, exist_ok=True)
    names = list(dict.fromkeys(k for r in rows for k in r))
    table = pa.Table.from_pylist([{k: r.get(k) for k in names} for r in rows])
    parquet, csv = out / "trials.parquet", out / "trials.csv"
    pq.write_table(table, parquet)
    pacsv.write_csv(table, csv)
    return parquet, csv


def summary(rows: list, task: Task = TASK_KINDS["grasp"], by=("grasp", "object")) -> str:
    """Success rate and median metrics (``task``'s) per combination of the ``by`` factors
    present."""
    keys = [k for k in by if rows and k in rows[0]]
    groups = defaultdict(list)
    for r in rows:
        groups[tuple(r[k] for k in keys)].append(r)
    head = " ".join(f"{k:<12}" for k in keys) + f" {'trials':>6} {task.success:>9} " + \
        " ".join(f"{m:>15}" for m in task.summary)
    lines = [head]
    for key in sorted(groups, key=str):
        g = groups[key]
        medians = [np.nanmedian([r[m] for r in g]) if any(
            not math.isnan(r[m]) for r in g) else math.nan for m in task.summary]
        lines.append(" ".join(f"{str(v):<12}" for v in key) + f" {len(g):>6} "
                     f"{np.mean([r[task.success] for r in g]):>9.0%} "
                     + " ".join(f"{v:>15.4g}" for v in medians))
    return "\n".join(lines)


def _heat_factors(rows: list, asked: str) -> list:
    """The heat map's two factors: those asked for, else grasp and object, else the
    suite's first two (one twice when it has one)."""
    if asked:
        return asked.split(",")
    factors = [k for k in rows[0] if k not in ("trial", "seed")] if rows else []
    if "grasp" in factors and "object" in factors:
        return ["grasp", "object"]
    return (factors * 2)[:2] if factors else ["trial", "seed"]


def _check_plots(rows: list, heat: list, metric: str, task: Task) -> None:
    """The plots' factors and ``task``'s metric exist (else :class:`SuiteError`)."""
    names = set(rows[0]) if rows else set()
    if len(heat) != 2 or not set(heat) <= names:
        raise SuiteError(f"--heatmap {','.join(heat)}: two of the suite's factors "
                         f"({', '.join(sorted(names))})")
    if metric not in task.metrics.__dataclass_fields__:
        raise SuiteError(f"--metric {metric}: one of "
                         f"{', '.join(task.metrics.__dataclass_fields__)}")


def _progress(total: int):
    """A progress bar (trials done, successes, rate, time left) and its update, which
    hears a result and the name of the metric that says its trial succeeded."""
    from tqdm import tqdm
    bar = tqdm(total=total, unit="trial", file=sys.stderr, dynamic_ncols=True)
    done = {"success": 0}

    def update(result: dict, success: str) -> None:
        done["success"] += bool(result[success])
        bar.set_postfix({"succeeded": done["success"]})
        bar.update(1)
    return bar, update


class _Plan(NamedTuple):
    """What one part of a suite runs and draws."""

    part: Part
    task: Task
    heat: list          # the success rate's heat map's two factors
    metric: str         # the metric drawn per grasp
    prefix: str         # the plots' file names' ("" for a suite of one task)


def _plans(suite: dict, args) -> list[_Plan]:
    """Each part's plan, every trial's values checked before any runs (SuiteError,
    ValueError or TypeError names what is wrong)."""
    parts, plans, left = suite_parts(suite), [], args.limit or math.inf
    for part in parts:
        rows = part.rows[:int(min(left, len(part.rows)))]
        left -= len(rows)
        if not rows:
            continue
        for row in rows:
            trial_spec(row, part.objects, part.base)
        task = TASK_KINDS[part.base.task]
        heat = _heat_factors(rows, args.heatmap)
        metric = args.metric or task.metric
        _check_plots(rows, heat, metric, task)
        plans.append(_Plan(part._replace(rows=rows), task, heat, metric,
                           f"{part.base.task}_" if len(parts) > 1 else ""))
    if not plans:
        raise SuiteError(f"{args.suite}: the suite has no trial")
    return plans


def _draw(results: list, plan: _Plan, out: Path) -> list:
    """A part's plots in ``out``: the success rate's heat map and the metric's
    distribution."""
    success = out / f"{plan.prefix}success.png"
    metric = out / f"{plan.prefix}{plan.metric}.png"
    plot_success(results, plan.heat[0], plan.heat[1], success, plan.task.success)
    plot_metric(results, plan.metric, metric,
                by="grasp" if "grasp" in results[0] else plan.heat[0])
    return [success, metric]


def main(argv=None) -> int:
    """The program (``argv`` None: this process's own arguments, and a local Ray
    instance moves the process into a network namespace of its own first)."""
    as_program = argv is None
    args = _parser().parse_args(argv)
    if args.workers < 0 or args.graph < 0:
        print("hand-eval: --workers and --graph must be >= 0", file=sys.stderr)
        return 2
    try:
        suite = load_suite(args.suite)
        plans = _plans(suite, args)
    except (SuiteError, ValueError, TypeError) as exc:
        print(f"hand-eval: {exc}", file=sys.stderr)
        return 2
    if as_program and args.workers and not args.address:
        netns.run_isolated([sys.executable, "-m", "emg_hand_sim.evaluation.cli",
                            *sys.argv[1:]])
    out, results, plots = Path(args.out), [], []
    bar, update = _progress(sum(len(p.part.rows) for p in plans))
    with bar:
        for plan in plans:
            part = plan.part
            done = run_rows(part.rows, part.objects, part.base, args.workers,
                            lambda r, s=plan.task.success: update(r, s), args.address)
            results.append([{"task": part.base.task, **r} for r in done])
    parquet, csv = write_table([r for done in results for r in done], out)
    for plan, done in zip(plans, results):
        plots += _draw(done, plan, out)
    print(f"suite '{suite['name']}': {sum(map(len, results))} trials -> {parquet}, {csv}, "
          + ", ".join(map(str, plots)))
    for plan, done in zip(plans, results):
        print(f"{plan.part.base.task}:\n{summary(done, plan.task)}")
    if args.graph:
        _compare_with_graph(plans, args.graph, out, Path(args.suite))
    return _report_errors([r for done in results for r in done])


def _parser() -> argparse.ArgumentParser:
    """hand-eval's arguments."""
    ap = argparse.ArgumentParser(prog="hand-eval", description=__doc__.split("\n\n")[0])
    ap.add_argument("suite", help="suite file (config/eval_*.yaml)")
    ap.add_argument("--workers", type=int, default=2,
                    help="Ray workers of a local instance (0: serial, no Ray)")
    ap.add_argument("--address", default=None, help="an existing Ray cluster's address")
    ap.add_argument("--out", default="out/eval", help="where the table goes")
    ap.add_argument("--limit", type=int, default=0, help="run only the first K trials")
    ap.add_argument("--heatmap", default="",
                    help="the two factors of the success rate's heat map (default: grasp "
                         "and object, else the suite's first two factors)")
    ap.add_argument("--metric", default="",
                    help="the metric whose distribution per grasp is drawn (default: the "
                         "hold force, for a task its own: docs/evaluation.md)")
    ap.add_argument("--graph", type=int, default=0,
                    help="also run the first N trials through the node graph and compare")
    return ap


def _report_errors(results: list) -> int:
    """Say each trial that raised, one line each; the exit status: 1 if any did."""
    raised = [r for r in results if r["error"]]
    for r in raised:
        print(f"hand-eval: trial {r['trial']} (seed {r['seed']}) raised {r['error']}",
              file=sys.stderr)
    return 1 if raised else 0


def _compare_with_graph(plans: list, n: int, out: Path, suite_file: Path) -> None:
    """``--graph N``: the comparison's table over the suite's parts, written and
    printed."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    from emg_hand_sim.evaluation.graph_compare import compare_rows, comparison_table
    done = []
    for plan in plans:
        part = plan.part
        done += compare_rows(part.rows, part.objects, part.base, n - len(done),
                             out / "graph", suite_file)
    if done:
        pacsv.write_csv(pa.Table.from_pylist(done), out / "graph.csv")
        print(f"the node graph ({out / 'graph.csv'}):")
    print(comparison_table(done))


if __name__ == "__main__":
    sys.exit(main())
