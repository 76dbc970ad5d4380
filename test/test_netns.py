"""A network namespace of the process's own (emg_hand_sim.common.netns): a process moved
into one sees only loopback, up; one already inside stays as it is; ``hand-eval`` run as
a program enters one before it starts a local Ray instance."""
import os
import subprocess
import sys

import pytest
import yaml

from emg_hand_sim.common import netns
from harness import ROOT

LINKS = ("import subprocess; print(subprocess.run(['ip', '-o', 'link'], capture_output=True,"
         " text=True).stdout)")


def outside_env() -> dict:
    """This environment as a process outside any namespace of ours has it."""
    return {k: v for k, v in os.environ.items() if k not in (netns.INSIDE, netns.OPT_OUT)}


needs_netns = pytest.mark.skipif(not netns.permitted(),
                                 reason="network namespaces are not permitted here")


@needs_netns
def test_a_process_moved_into_a_namespace_sees_only_loopback_up():
    code = ("import sys; from emg_hand_sim.common import netns; "
            f"netns.run_isolated([sys.executable, '-c', {LINKS!r}]); print('not moved')")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=60, cwd=ROOT, env=outside_env())
    assert r.returncode == 0, r.stderr
    links = [line for line in r.stdout.splitlines() if line.strip()]
    assert len(links) == 1 and " lo:" in links[0] and ",UP" in links[0], r.stdout
    assert "not moved" not in r.stdout
    assert "[netns] running in a network namespace" in r.stderr


def test_a_process_already_inside_stays_as_it_is():
    code = ("import sys; from emg_hand_sim.common import netns; "
            "netns.run_isolated([sys.executable, '-c', 'print(1)']); print('stayed')")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=60, cwd=ROOT, env={**outside_env(), netns.INSIDE: "1"})
    assert r.returncode == 0 and r.stdout.strip() == "stayed" and not r.stderr, r.stderr


@needs_netns
def test_hand_eval_enters_a_namespace_before_it_starts_ray(tmp_path):
    suite = tmp_path / "suite.yaml"
    suite.write_text(yaml.safe_dump({
        "timing": {"rest": 0.3, "preshape": 0.5, "hold": 0.3, "disturbance": 0.3,
                   "settle": 0.3, "open": 0.3, "end": 0.2},
        "factors": {"grasp": ["pinch"]}}))
    r = subprocess.run([sys.executable, "-m", "emg_hand_sim.evaluation.cli", str(suite),
                        "--workers", "1", "--out", str(tmp_path / "out")],
                       capture_output=True, text=True, timeout=300, cwd=ROOT,
                       env=outside_env())
    assert r.returncode == 0, r.stderr[-2000:]
    assert "[netns] running in a network namespace" in r.stderr
    assert (tmp_path / "out" / "trials.csv").read_text().count("\n") == 2
