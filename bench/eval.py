"""Grasp trials per minute: a fixed suite of 80 trials (five grasps of the default suite
on a box or a bar, short phases), serially in this process and on a local Ray instance
of 2 workers, in one run, with the same results trial by trial (the serial run in two
halves, before and after the parallel ones). Ray's start, its workers' imports and its
shut-down cost a fixed 8-11 s whatever the suite's length, which a sweep of hundreds of
trials hardly notices and a short suite does: with 40 of these trials the Ray run's
speed-up was 1.58x where its steady state gave 2.15x. Besides the whole runs, the
steady state: the rate from each run's first results to its last (on Ray, once every
worker has delivered one, so without the instance's start, its workers' imports and its
shut-down), and what the start and shut-down cost the Ray run.

The reference for the parallel runs is the machine's own: the same trials on a plain
pool of 2 processes (multiprocessing, no Ray) in the same run. Two trials at once on
this machine's two cores each run slower than one alone, so the pool's speed-up is what
2 cores give this work here, and Ray's share of it is what Ray costs.

Ray runs inside a network namespace with only loopback up (common.netns): its
processes talk over the machine's address otherwise.

Last line: ``eval_trials_per_min: X`` (the Ray run, this machine).
"""
import functools
import multiprocessing
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from emg_hand_sim.common import netns  # noqa: E402
from emg_hand_sim.evaluation.runner import rows_equal, run_row, run_rows  # noqa: E402
from emg_hand_sim.evaluation.suite import base_spec, combinations  # noqa: E402

WORKERS = 2
SUITE = {
    "name": "bench", "seed": 0,
    "timing": {"rest": 0.5, "preshape": 0.8, "hold": 0.5, "disturbance": 1.5,
               "settle": 0.5, "open": 0.5, "end": 0.3},
    "factors": {"grasp": ["lateral", "tripod", "pinch", "point", "power"],
                "subject_seed": [1, 2], "pose_offset": 0.003},
    "repetitions": 8,
    "objects_for": {"lateral": ["box"], "tripod": ["box"], "pinch": ["box"],
                    "point": ["box"], "power": ["bar"]},
    "objects": {"box": {"shape": "box", "size": [0.02, 0.025, 0.015],
                        "position": [0.065, 0.0, 0.028]},
                "bar": {"shape": "box", "size": [0.012, 0.045, 0.012],
                        "position": [0.075, 0.0, 0.024]}},
}


def timed(rows, workers: int):
    """(results, wall seconds, each result's arrival [s from the start]) of the rows on
    ``workers`` (0: serial)."""
    t0 = time.perf_counter()
    arrivals = []
    out = run_rows(rows, SUITE["objects"], base_spec(SUITE), workers,
                   lambda r: arrivals.append(time.perf_counter() - t0))
    return out, time.perf_counter() - t0, arrivals


def pooled(rows):
    """(results, wall seconds, arrivals) of the rows on a plain pool of ``WORKERS``
    processes (started afresh, as Ray's workers are)."""
    t0 = time.perf_counter()
    arrivals, results = [], {}
    trial = functools.partial(run_row, objects=SUITE["objects"], base=base_spec(SUITE))
    with multiprocessing.get_context("spawn").Pool(WORKERS) as pool:
        for result in pool.imap_unordered(trial, rows):
            arrivals.append(time.perf_counter() - t0)
            results[result["trial"]] = result
    return [results[r["trial"]] for r in rows], time.perf_counter() - t0, arrivals


def steady_rate(arrivals: list, first: int) -> float:
    """Trials per second between result ``first`` (0-based) and the last."""
    return (len(arrivals) - 1 - first) / (arrivals[-1] - arrivals[first])


def main() -> int:
    netns.run_isolated([sys.executable, __file__])   # where Ray's sockets stay on loopback
    rows = combinations(SUITE)
    # The serial run in two halves, one before the parallel runs and one after, so that
    # a change of the shared machine's speed during the run weighs on both sides alike.
    half = len(rows) // 2
    first, t_first, at_first = timed(rows[:half], 0)
    parallel, t_ray, at_ray = timed(rows, WORKERS)
    pool, t_pool, at_pool = pooled(rows)
    second, t_second, at_second = timed(rows[half:], 0)
    serial, t_serial = first + second, t_first + t_second
    n = len(rows)
    print(f"{n} trials ({sum(r['success'] for r in serial)} successes): serially "
          f"{t_serial:.0f} s ({60 * n / t_serial:.1f} trials/min), on Ray with {WORKERS} "
          f"workers {t_ray:.0f} s ({60 * n / t_ray:.1f} trials/min), on a plain pool of "
          f"{WORKERS} processes {t_pool:.0f} s ({60 * n / t_pool:.1f} trials/min)")
    r_serial = (n - 2) / (at_first[-1] - at_first[0] + at_second[-1] - at_second[0])
    r_ray = steady_rate(at_ray, WORKERS - 1)
    r_pool = steady_rate(at_pool, WORKERS - 1)
    print(f"steady state: serially {60 * r_serial:.1f} trials/min, on Ray "
          f"{60 * r_ray:.1f} trials/min ({r_ray / r_serial:.2f}x), on the pool "
          f"{60 * r_pool:.1f} ({r_pool / r_serial:.2f}x); Ray's start (until every worker's "
          f"first result) and shut-down took {t_ray - (n - WORKERS) / r_ray:.1f} s of its run")
    same = rows_equal(parallel, serial) and rows_equal(pool, serial)
    raised = sum(bool(r["error"]) for r in serial)
    print(f"the same results trial by trial: {same}; trials that raised: {raised}")
    print(f"what {WORKERS} cores give this work here (the pool over the serial run): "
          f"{t_serial / t_pool:.2f}x; Ray reaches {t_pool / t_ray:.2f} of it")
    print(f"parallel speed-up over the serial run: {t_serial / t_ray:.2f}x")
    print(f"eval_trials_per_min: {60 * n / t_ray:.1f}")
    return 0 if same and not raised else 1


if __name__ == "__main__":
    sys.exit(main())
