"""Replaying the main job's recorded raw EMG through emg_replay reproduces the run: the
same decisions from the classifier, the same controller states (issue #7)."""
import subprocess
import sys

from harness import ROOT


def run_demo(out, *extra):
    r = subprocess.run([sys.executable, "-m", "emg_hand_sim.demo", "--out", str(out), *extra],
                       capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]


def decisions(bag):
    from emg_hand_sim.recording import read_bag
    svs = [m for _, m in read_bag(bag, {"/sensing_vector"})["/sensing_vector"]]
    return [(m.decision, m.grasp, round(m.hand, 9)) for m in svs]


def state_runs(bag):
    from emg_hand_sim.recording import read_bag
    st = [m for _, m in read_bag(bag, {"/grasp_controller/state"})["/grasp_controller/state"]]
    names = [(m.state_name, m.grasp) for m in st]
    return [n for i, n in enumerate(names) if i == 0 or names[i - 1] != n]


def test_replay_reproduces_decisions_and_states(tmp_path):
    run_demo(tmp_path / "live")
    run_demo(tmp_path / "replay", "--replay", str(tmp_path / "live" / "bag"))
    live, again = decisions(tmp_path / "live" / "bag"), decisions(tmp_path / "replay" / "bag")
    # The same EMG windows give the same decisions; the live run may hold a few more at the
    # start (windows before its recorder subscribed are in neither).
    n = min(len(live), len(again))
    assert n > 200
    tail_live, tail_again = live[-n:], again[-n:]
    same = sum(a == b for a, b in zip(tail_live, tail_again)) / n
    assert same >= 0.99, same
    assert state_runs(tmp_path / "live" / "bag") == state_runs(tmp_path / "replay" / "bag")
