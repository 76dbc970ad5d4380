"""Regenerate the README's headline results of the grasp suites and compare them with what
the README says: the default suite's and the design sweep's trials and successes
(``hand-eval`` on ``config/eval_grasps.yaml`` and ``config/eval_design.yaml``)::

    tools/bootstrap.sh tools/netns.sh python tools/check_headlines.py   # make headlines

Prints each figure, the README's and the run's; exits 1 naming each that differs.
"""
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from emg_hand_sim.evaluation.runner import run_rows  # noqa: E402
from emg_hand_sim.evaluation.suite import base_spec, combinations, load_suite  # noqa: E402

#: Each suite and how the README states its trials and successes.
HEADLINES = {
    "config/eval_grasps.yaml": r"The default grasp suite \(`make eval`, (\d+) trials.*?"
                               r"succeeds in (\d+)",
    "config/eval_design.yaml": r"The design sweep \(`config/eval_design.yaml`, (\d+) trials"
                               r".*?succeeds in (\d+)",
}


def said(readme: str, pattern: str) -> tuple[int, int]:
    """(trials, successes) as the README states them."""
    m = re.search(pattern, readme, re.DOTALL)
    if m is None:
        raise SystemExit(f"check_headlines: the README states no figure for /{pattern}/")
    return int(m.group(1)), int(m.group(2))


def measured(path: str, workers: int) -> tuple[int, int]:
    """(trials, successes) of a run of the suite."""
    suite = load_suite(ROOT / path)
    rows = combinations(suite)
    results = run_rows(rows, suite.get("objects", {}), base_spec(suite), workers,
                       lambda r: None)
    return len(results), sum(bool(r["success"]) for r in results)


def main() -> int:
    readme = (ROOT / "README.md").read_text()
    workers = 2 if "--serial" not in sys.argv else 0
    differ = []
    for path, pattern in HEADLINES.items():
        want, got = said(readme, pattern), measured(path, workers)
        print(f"{path}: the README says {want[1]} of {want[0]} trials succeed; "
              f"the run: {got[1]} of {got[0]}")
        if want != got:
            differ.append(path)
    if differ:
        print(f"check_headlines: the README's figures differ from the run for "
              f"{', '.join(differ)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
