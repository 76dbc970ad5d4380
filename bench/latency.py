"""End-to-end delay of the graph: from the EMG that caused a sensing-vector change to the
first actuator command and the first joint state that reflect it.

Runs the main job's graph (every node its own process, simulated time) on
config/scenario_latency.yaml (a grasp, then repeated close and open signals) and reads
the bag. For every change of the published decision to hand_close or hand_open:

* windowing and voting: from the cue of the intent to the end of the EMG window whose
  sensing vector first carries the new decision (the stamp of that sensing vector: the
  time of its last EMG sample) — muscle activation, the window filling with the new
  contraction, and the majority vote;
* pipeline: from that EMG sample to the first actuator command that changed (the
  recorder's receive time, on the same simulated clock) — chunking (a sample is sent
  when its 20 ms chunk is complete), features, classifier, controller period and
  transport;
* to the first joint state in which the closing or opening digit moves.

Last line: ``pipeline_overhead_p99_ms: X``.
"""
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from emg_hand_sim.demo import run_graph  # noqa: E402
from emg_hand_sim.recording import iter_bag, read_bag, stamp_sec  # noqa: E402


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        bag = run_graph(Path(tmp), str(ROOT / "config" / "scenario_latency.yaml"))
        msgs = read_bag(bag, {"/emg/intent", "/sensing_vector", "/hand/actuator_command",
                              "/joint_states"})
    cues = [(stamp_sec(m.header), m.intent) for _, m in msgs["/emg/intent"]]
    svs = [(t * 1e-9, m) for t, m in msgs["/sensing_vector"]]
    cmds = [(t * 1e-9, m) for t, m in msgs["/hand/actuator_command"]]
    js = [(t * 1e-9, m) for t, m in msgs["/joint_states"]]
    rows = []
    prev = None
    for log_t, sv in svs:
        dec = sv.decision
        if dec != prev and dec in ("hand_close", "hand_open"):
            t_emg = stamp_sec(sv.header)
            cue = [t for t, i in cues if i == dec and t <= t_emg]
            # The first command after it whose torques differ from the previous command.
            t_cmd = None
            before = [m for t, m in cmds if t <= log_t]
            last = list(before[-1].actuator_torque) if before else None
            for t, m in cmds:
                if t > log_t and list(m.actuator_torque) != last:
                    t_cmd = t
                    break
            t_js = None
            if t_cmd is not None:
                j0 = [m for t, m in js if t <= t_cmd]
                base = np.array(j0[-1].position) if j0 else None
                for t, m in js:
                    if t > t_cmd and base is not None and \
                            np.max(np.abs(np.array(m.position) - base)) > 0.01:
                        t_js = t
                        break
            if cue and t_cmd is not None:
                rows.append((dec, t_emg - cue[-1], t_cmd - t_emg,
                             None if t_js is None else t_js - t_emg, t_cmd - cue[-1]))
        prev = dec
    if not rows:
        raise SystemExit("no sensing-vector changes found")
    wv = np.array([r[1] for r in rows]) * 1e3
    pipe = np.array([r[2] for r in rows]) * 1e3
    js_d = np.array([r[3] for r in rows if r[3] is not None]) * 1e3
    total = np.array([r[4] for r in rows]) * 1e3
    print(f"{len(rows)} decision changes (hand_close / hand_open)")
    print(f"windowing and voting (cue -> last EMG sample of the deciding window): "
          f"median {np.median(wv):.1f} ms, max {wv.max():.1f} ms")
    print(f"pipeline (that EMG sample -> first actuator command): median {np.median(pipe):.1f} ms,"
          f" p99 {np.percentile(pipe, 99):.1f} ms")
    if js_d.size:
        print(f"EMG sample -> first joint state that moves: median {np.median(js_d):.1f} ms")
    print(f"total controller delay (cue -> first actuator command): median "
          f"{np.median(total):.1f} ms, max {total.max():.1f} ms (bound of Farrell and Weir "
          f"2007: 125 ms)")
    print(f"pipeline_overhead_p99_ms: {np.percentile(pipe, 99):.2f}")


if __name__ == "__main__":
    main()
