"""Test configuration: the source tree on sys.path, a DDS domain of this session's own,
localhost-only discovery, and the fixtures of the multi-process harness."""
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

# Before anything can start rclpy: never discover beyond loopback, and use a domain of this
# test session's own so that concurrent runs on one machine do not hear each other.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["ROS_DOMAIN_ID"] = os.environ.get("MYO_HAND_TEST_DOMAIN_ID",
                                             str(5 + os.getpid() % 95))
os.environ.setdefault("MPLBACKEND", "Agg")

from emg_hand_sim.system.graph import TRANSPORTS, UDP_ONLY  # noqa: E402

os.environ.setdefault(TRANSPORTS, UDP_ONLY)     # Fast DDS's transport, as the graph's processes


@pytest.fixture(scope="session")
def rclpy_context():
    import rclpy
    from emg_hand_sim.common.loopback import bind_to_loopback
    bind_to_loopback()
    rclpy.init()
    yield rclpy
    rclpy.try_shutdown()


@pytest.fixture
def ros_node(rclpy_context, request):
    """A test-side rclpy node, destroyed after the test."""
    name = "test_" + "".join(c if c.isalnum() else "_" for c in request.node.name)[:50]
    node = rclpy_context.create_node(name)
    yield node
    node.destroy_node()


@pytest.fixture
def graph(tmp_path):
    """Start installed node executables; every one is stopped at the end of the test."""
    from emg_hand_sim.system.graph import Graph
    g = Graph(tmp_path)
    yield g
    g.stop_all()
    print(g.report())


@pytest.fixture(scope="session")
def main_job(tmp_path_factory):
    """The main job (``python -m emg_hand_sim.system.demo``), run once for the session: its
    output folder, stdout, every message of its bag, the grasp summary and windows."""
    import subprocess
    from harness import ROOT
    out = tmp_path_factory.mktemp("demo")
    run = subprocess.run([sys.executable, "-m", "emg_hand_sim.system.demo", "--out", str(out)],
                         capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    from emg_hand_sim.forearm.recording import read_bag
    from emg_hand_sim.system.figures import grasp_summary, grasp_windows
    bag = out / "bag"
    return {"out": out, "stdout": run.stdout, "msgs": read_bag(bag),
            "summary": grasp_summary(bag), "windows": grasp_windows(bag)}


def _selects_faults(markexpr: str) -> bool:
    """Whether ``-m markexpr`` is a fault suite: it selects a test marked ``faults`` alone
    and no unmarked test (``faults`` is; ``not faults`` and ``not slow`` are not)."""
    if not markexpr:
        return False
    from _pytest.mark.expression import Expression
    expr = Expression.compile(markexpr)
    return (expr.evaluate(lambda name, **_: name == "faults")
            and not expr.evaluate(lambda name, **_: False))


#: A test's result from its reports (setup, call, teardown; a file that fails to import is
#: one collection report): the worst of them.
_WORST = ("error", "failed", "xfailed", "survived")


def fault_rows(stats) -> list[tuple[str, str, str, str]]:
    """(test, what was tried, result, what was lost), one row per test."""
    rows = {}
    for outcome, reports in stats.items():
        result = {"passed": "survived", "failed": "failed", "xfailed": "xfailed",
                  "error": "error"}.get(outcome)
        for rep in reports:
            when = getattr(rep, "when", None)
            if result is None or not hasattr(rep, "nodeid") or (
                    outcome == "passed" and when != "call"):
                continue
            if outcome == "failed" and when in ("setup", "teardown"):
                result = "error"
            test = rep.nodeid.split("::", 1)[-1] if "::" in rep.nodeid else rep.nodeid
            props = dict(getattr(rep, "user_properties", ()))
            old = rows.get(test)
            if old is None or _WORST.index(result) < _WORST.index(old[2]):
                rows[test] = (test, props.get("tried", old[1] if old else "-"), result,
                              props.get("lost", old[3] if old else "-"))
    return sorted(rows.values())


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    """With ``-m faults`` (make faults): a table of the fault tests (test, what was tried,
    result, what was lost) and, last, ``faults_survived: N/M``; a test that passed and then
    failed its teardown counts once, as an error, and a file that fails to import as a
    fault not survived."""
    if not _selects_faults(config.getoption("markexpr") or ""):
        return
    rows = fault_rows(terminalreporter.stats)
    if not rows:
        return
    width = max(len(r[0]) for r in rows)
    terminalreporter.write_line("")
    terminalreporter.write_line(f"{'test':<{width}}  result    lost  tried")
    for test, tried, result, lost in rows:
        terminalreporter.write_line(f"{test:<{width}}  {result:<8}  {lost:<4}  {tried}")
    survived = sum(r[2] == "survived" for r in rows)
    terminalreporter.write_line(f"faults_survived: {survived}/{len(rows)}")
