"""Closed-loop task speed: simulated seconds per wall-clock second of a Box and Block Test
(``emg_hand_sim.evaluation.box_and_blocks``) with the whole EMG pipeline in the loop (the
synthetic forearm's EMG, the features, the classifier, the controller, the hand carried
by the arm, the block in the box), in this process on one core.

The reference in the same run is bare stepping: the same hand and block, the simulator's
step alone (no EMG, no controller, no arm) for as many steps, so that the factor is what
the closed loop and the task add to the physics. Each timing is the fastest of REPEATS
runs of the same deterministic work (the test with its seed; the steps with the hand at
rest), so that another process's burst on this shared machine does not set the figure.
The test's first run compiles nothing (the step's machine code is cached by the first
import); its set-up (the world, the URDF, the model file) is left out of the timing.

Last line: ``task_rtf: X`` (simulated seconds of the test per wall-clock second).
"""
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from emg_hand_sim.evaluation.box_and_blocks import BlocksLoop  # noqa: E402
from emg_hand_sim.evaluation.suite import load_suite, suite_parts, trial_spec  # noqa: E402
from emg_hand_sim.evaluation.task_spec import BoxAndBlocks  # noqa: E402
from emg_hand_sim.evaluation.trial import TrialSpec  # noqa: E402

SECONDS = 30.0
REPEATS = 3


def test_spec() -> TrialSpec:
    """The benchmark's test: the task suite's (config/eval_tasks.yaml) first Box and Block
    Test, the tripod's, SECONDS long."""
    part = next(p for p in suite_parts(load_suite(ROOT / "config" / "eval_tasks.yaml"))
                if p.base.task == "box_and_blocks")
    row = next(r for r in part.rows if r["grasp"] == "tripod")
    spec = trial_spec(row, part.objects, part.base)
    return replace(spec, box_and_blocks=BoxAndBlocks(duration=SECONDS))


def timed_test(spec: TrialSpec) -> tuple[float, float, int]:
    """(simulated seconds, wall seconds, blocks moved) of one test, set-up excluded."""
    loop = BlocksLoop(spec)
    t0 = time.perf_counter()
    record = loop.run()
    return record.t[-1], time.perf_counter() - t0, len(record.transfers)


def timed_steps(spec: TrialSpec, n: int) -> float:
    """Wall seconds of ``n`` bare steps of the test's hand and block."""
    loop = BlocksLoop(spec)
    sim = loop.sim
    t0 = time.perf_counter()
    for _ in range(n):
        sim.step()
    wall = time.perf_counter() - t0
    sim.close()
    return wall


def main() -> int:
    spec = test_spec()
    runs = [timed_test(spec) for _ in range(REPEATS)]
    simulated, wall, moved = min(runs, key=lambda r: r[1])
    if len({r[2] for r in runs}) != 1:
        print(f"the test is not deterministic: blocks moved {[r[2] for r in runs]}")
        return 1
    steps = round(simulated * spec.sim.physics_rate)
    bare = min(timed_steps(spec, steps) for _ in range(REPEATS))
    print(f"Box and Block Test, tripod, {simulated:.1f} s simulated, {moved} blocks moved")
    print(f"  closed loop: {wall:6.2f} s wall, {wall / steps * 1e6:6.1f} us a step")
    print(f"  bare steps:  {bare:6.2f} s wall, {bare / steps * 1e6:6.1f} us a step "
          f"(the loop costs {wall / bare:.2f}x the physics)")
    print(f"task_rtf: {simulated / wall:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
