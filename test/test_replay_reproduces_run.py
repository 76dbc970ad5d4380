"""Replaying the main job's recorded raw EMG through emg_replay reproduces the run: the
same decisions from the classifier, the same controller states (issue #7)."""
import subprocess
import sys

from harness import ROOT


def run_demo(out, *extra):
    r = subprocess.run([sys.executable, "-m", "emg_hand_sim.system.demo", "--out", str(out),
                        *extra], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]


def sec(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


def decisions(bag):
    """{window end stamp [s]: (decision, grasp, hand)} and {raw chunk sequence: its stamp}."""
    from emg_hand_sim.forearm.recording import read_bag
    msgs = read_bag(bag, {"/sensing_vector", "/emg/raw"})
    raw = {m.sequence: sec(m.header.stamp) for _, m in msgs["/emg/raw"]}
    svs = {sec(m.header.stamp): (m.decision, m.grasp, m.hand)
           for _, m in msgs["/sensing_vector"]}
    return svs, raw


def state_runs(bag):
    """The runs of (state, grasp), with Squeeze counted as Hold: whether the contact comes
    while the close signal still lasts (Squeeze) or just after (Hold) is a race between the
    physics and the EMG stream, whose relative timing differs between runs by up to a step
    of the simulated clock; every other transition follows the user's signals."""
    from emg_hand_sim.forearm.recording import read_bag
    st = [m for _, m in read_bag(bag, {"/grasp_controller/state"})["/grasp_controller/state"]]
    names = [("Hold" if m.state_name == "Squeeze" else m.state_name, m.grasp) for m in st]
    return [n for i, n in enumerate(names) if i == 0 or names[i - 1] != n]


def test_replay_reproduces_decisions_and_states(tmp_path, main_job):
    live_bag = main_job["out"] / "bag"
    run_demo(tmp_path / "replay", "--replay", str(live_bag))
    live, raw_live = decisions(live_bag)
    again, raw_again = decisions(tmp_path / "replay" / "bag")
    # The replay restamps the recorded timeline to its own start: the shift is the same for
    # every chunk (the same raw chunk, by its sequence number, in both bags).
    common = sorted(set(raw_live) & set(raw_again))
    assert len(common) > 500, (len(raw_live), len(raw_again))
    shifts = [raw_again[s] - raw_live[s] for s in common]
    assert max(shifts) - min(shifts) < 1e-6
    shift = shifts[0]
    # The same EMG windows (matched by their end stamps) give the same decisions; windows
    # before the live recorder subscribed, or after the replay stopped, are in one bag only.
    live_by_key = {round(t * 1e4): v for t, v in live.items()}
    again_by_key = {round((t - shift) * 1e4): v for t, v in again.items()}
    keys = sorted(set(live_by_key) & set(again_by_key))
    assert len(keys) > 200, (len(live), len(again), len(keys))
    # Identical decisions; the force agrees to 1e-6 (the filters' state goes back further
    # in the live run than the recorded chunks do, a difference that has decayed by then).
    differ = [(k, live_by_key[k], again_by_key[k]) for k in keys
              if live_by_key[k][:2] != again_by_key[k][:2]
              or abs(live_by_key[k][2] - again_by_key[k][2]) > 1e-6]
    assert not differ, differ[:5]
    assert state_runs(live_bag) == state_runs(tmp_path / "replay" / "bag")
