"""End-to-end delay of the graph: from the EMG that caused a sensing-vector change to the
first actuator command and the first joint state that reflect it.

Runs the main job's graph (every node its own process, simulated time) on
config/scenario_latency.yaml (a grasp, then 12 close and open signals whose cues fall at 24
phases of the window grid), twice: the pipeline (emg_features, emg_classifier,
grasp_controller) at the default scheduling, then at SCHED_FIFO priority 10 as the main job
runs it where that is permitted (skipped, and said, where not). A probe node in this
process, at the pipeline's scheduling (it stands for the actuators' driver), listens to the
raw EMG, the features, the sensing vector and the actuator commands and notes when each
was published (the publisher's own stamp, which the middleware passes on) and when the
command arrived (the middleware's receive stamp); the bag gives the simulated clock. For
every change of the published decision to hand_close or hand_open (the deciding window:
the first whose sensing vector carries the new decision with a hand signal above the
controller's threshold, the first the controller acts on):

* windowing and voting: from the cue of the intent to the last EMG sample of the
  deciding window: muscle activation, the window filling with the new contraction and
  the majority vote (EMG time, exact);
* chunking: from that sample to the end of its raw chunk, when the source can send it
  (EMG time, exact; 25 ms chunks, which end with every window: 1 ms);
* pipeline (processing and transport, wall clock): from the publication of that raw chunk
  to the arrival of the first actuator command that changed: emg_features,
  emg_classifier and grasp_controller, and four hops through DDS (the chunk's to
  emg_features included); the headline. Split per stage between the publishers' stamps
  (raw chunk, features, sensing vector, command) and the command's last hop;
* total: from the cue to the command's own stamp (the controller's simulated clock), and
  to the first joint state in which a digit moves (the simulator's stamp).

For reference it first measures one rclpy hop between two processes on the idle machine
(bench/hop.py), the floor under each of the pipeline's four hops.

The first command that changes after a decision change is taken as its answer; in this
scenario every such change comes while the commands are steady (Neutral, Hold), not while
the Closing torque ramps at every controller tick.

The wall-clock figures are those of the processes as they run on this machine: with the
simulation slower than real time they are not scaled to simulated time.

Last line: ``pipeline_overhead_p99_ms: X``, from the run at SCHED_FIFO (at the default
scheduling where that is not permitted); the line before it gives both runs.
"""
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from emg_hand_sim.system.demo import run_graph  # noqa: E402
from emg_hand_sim.system.graph import isolate_discovery, share  # noqa: E402
from emg_hand_sim.system.scheduling import (PIPELINE, PIPELINE_PRIORITY,  # noqa: E402
                                            realtime_permitted)

isolate_discovery()
import hop as hop_bench  # noqa: E402  (bench/hop.py)
from emg_hand_sim.common.stamps import header_sec  # noqa: E402
from emg_hand_sim.forearm.recording import read_bag  # noqa: E402

# A command that changes in answer to a sensing vector does so in the controller's callback
# for it (a few ms); a change this much later is not an answer to that decision.
RESPONSE_WINDOW = 0.1    # [s]
OUT = ROOT / "out" / "bench_latency"


class Probe:
    """Arrival times (system clock, the middleware's receive stamps) of raw EMG chunks,
    sensing vectors and commands."""

    def __init__(self, priority: int = 0):
        # The probe stands for the actuators' driver: it runs at the pipeline's priority.
        # Its threads (the middleware's, which take the receive stamps, and the executor's)
        # inherit that of the thread that creates them; this one returns to the default
        # after, so that the graph's processes it starts do not inherit it.
        if priority:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        try:
            self._start()
        finally:
            if priority:
                os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))

    def _start(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        import myo_hand.msg as M
        from emg_hand_sim.common.loopback import bind_to_loopback
        bind_to_loopback()
        rclpy.init()
        self.rclpy = rclpy
        self.node = rclpy.create_node("latency_probe")
        qos = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
        self.raw, self.sv, self.cmd = [], [], []
        self.late = []      # the probe's own delay: its callback's time - the arrival
        self.delivery = []  # the middleware's: received - published (source stamp)

        def arrival(info, topic):
            # When the middleware received the message (system clock), not when this
            # probe's executor got round to the callback: the probe's own delays (a few
            # ms at times on two busy cores) stay out of the figures.
            t = info["received_timestamp"] * 1e-9
            self.late.append(time.time() - t)
            self.delivery.append((topic, t, t - info["source_timestamp"] * 1e-9))
            return t

        def published(info):
            # When the publisher wrote the message (its process, system clock).
            return info["source_timestamp"] * 1e-9

        self.node.create_subscription(
            M.EmgRaw, "/emg/raw", lambda m, i: self.raw.append(
                (arrival(i, "/emg/raw"), header_sec(m.header), m.num_samples / m.sample_rate,
                 published(i))),
            qos)
        self.node.create_subscription(
            M.SensingVector, "/sensing_vector", lambda m, i: self.sv.append(
                (arrival(i, "/sensing_vector"), header_sec(m.header), m.decision, m.hand,
                 published(i))), qos)
        self.features = {}  # window end (EMG time) -> publication of its features message
        self.node.create_subscription(
            M.EmgFeatures, "/emg/features", lambda m, i: self.features.__setitem__(
                round(header_sec(m.header), 6), published(i)), qos)
        self.node.create_subscription(
            M.ActuatorCommand, "/hand/actuator_command", lambda m, i: self.cmd.append(
                (arrival(i, "/hand/actuator_command"), command_key(m), published(i))), qos)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def close(self):
        self.executor.shutdown()
        self.thread.join(timeout=5.0)    # a spinning thread left at exit aborts Python
        self.node.destroy_node()
        self.rclpy.shutdown()


def decision_changes(svs, threshold):
    """(index, decision) of every change of the decision to hand_close / hand_open: the
    index of its deciding window, the first of the new decision whose hand signal |H| is
    above the controller's threshold (the controller does nothing below it: a window that
    has just begun to fill with the contraction may carry the decision at a level below
    it). ``svs``: (decision, H) per sensing vector."""
    out, prev, pending = [], None, None
    for i, (dec, hand) in enumerate(svs):
        if dec != prev:
            pending = dec if dec in ("hand_close", "hand_open") else None
        if pending is not None and abs(hand) > threshold:
            out.append((i, pending))
            pending = None
        prev = dec
    return out


def controller_threshold() -> float:
    """The controller's threshold in the parameter file the graph runs with (run_graph's:
    the installed config/)."""
    import yaml
    cfg = yaml.safe_load(share("config", "grasp_controller.yaml").read_text())
    return float(cfg["grasp_controller"]["ros__parameters"]["threshold"])


def command_key(m):
    """What a command asks for: torques, joint modes and targets."""
    return (tuple(m.actuator_torque), tuple(m.joint_modes), tuple(m.joint_positions),
            tuple(m.joint_velocities))


def first_changed(cmds, t, within):
    """Index of the first command in (t, t + within] that differs from the last one before
    t; None if the controller changed nothing in that time (the decision changed nothing:
    e.g. a close signal while the hand is already closing)."""
    before = [c[1] for c in cmds if c[0] <= t]
    last = before[-1] if before else None
    return next((k for k, c in enumerate(cmds) if t < c[0] <= t + within and c[1] != last),
                None)


def run(hop: dict, priority: int) -> dict:
    """Run the graph once with the pipeline at SCHED_FIFO ``priority`` (0: the default
    scheduling) and the probe at the same; print its figures; return the headline
    figures."""
    # The run's bag and its nodes' logs stay in out/ (the last run of each kind).
    out = OUT / (f"fifo{priority}" if priority else "default")
    probe = Probe(priority)
    try:
        bag = run_graph(out, str(ROOT / "config" / "scenario_latency.yaml"),
                        pipeline_priority=priority)
        msgs = read_bag(bag, {"/emg/intent", "/sensing_vector", "/hand/actuator_command",
                              "/joint_states"})
    finally:
        time.sleep(0.5)
        probe.close()
    print(f"(bag and logs in {out})")
    return report(probe, msgs, hop)


def bag_rows(msgs: dict, threshold: float) -> list:
    """Per decision change in the bag, on the simulated clock: (windowing, total delay,
    first joint motion after the EMG) [s]."""
    cues = [(header_sec(m.header), m.intent) for _, m in msgs["/emg/intent"]]
    # Simulated clock (bag): windowing and voting, total delay, first joint motion. Each on
    # its publisher's own stamp: the EMG's, the controller's clock when it sent the command,
    # the simulator's time of the joint state; not when the recorder got them (it runs at
    # the default scheduling and can be late when the pipeline is not).
    svs = [m for _, m in msgs["/sensing_vector"]]
    cmds = [(header_sec(m.header), command_key(m)) for _, m in msgs["/hand/actuator_command"]]
    js = [(header_sec(m.header), np.array(m.position)) for _, m in msgs["/joint_states"]]
    sim_rows = []
    for i, dec in decision_changes([(m.decision, m.hand) for m in svs], threshold):
        t_emg = header_sec(svs[i].header)
        cue = [t for t, c in cues if c == dec and t <= t_emg]
        # The controller's clock (the latest /clock it got) can be behind the EMG's time by
        # a /clock period (5 ms): look from 10 ms before.
        k_cmd = first_changed(cmds, t_emg - 0.01, RESPONSE_WINDOW)
        if not cue or k_cmd is None:
            continue
        t_cmd = cmds[k_cmd][0]
        base = [q for t, q in js if t <= t_cmd]
        t_js = next((t for t, q in js if t > t_cmd and base and
                     np.max(np.abs(q - base[-1])) > 0.01), None)
        sim_rows.append((t_emg - cue[-1], t_cmd - cue[-1],
                         None if t_js is None else t_js - t_emg))
    return sim_rows


def probe_rows(probe: "Probe", threshold: float) -> tuple[list, int, int]:
    """Per decision change the probe saw, on the wall clock: (chunking, pipeline from the
    raw chunk's publication, to the sensing vector's publication, and the four stages)
    [s]; the changes seen, and how many changed no command."""
    # Wall clock (probe): chunking, and the pipeline's processing and transport.
    wall_rows, unanswered = [], 0
    changes = decision_changes([(d, h) for _, _, d, h, _ in probe.sv], threshold)
    for i, dec in changes:
        _, t_emg, _, _, p_sv = probe.sv[i]
        chunk = [(w, s, d, p) for w, s, d, p in probe.raw if s <= t_emg + 1e-9 < s + d]
        # The first changed command to arrive after the sensing vector was published (it
        # can reach the probe before the sensing vector itself: they travel apart).
        k_cmd = first_changed(probe.cmd, p_sv, RESPONSE_WINDOW)
        p_feat = probe.features.get(round(t_emg, 6))
        if not chunk or p_feat is None:
            continue
        if k_cmd is None:
            unanswered += 1
            continue
        w_cmd, _, p_cmd = probe.cmd[k_cmd]
        _, s, d, p_raw = chunk[0]
        wall_rows.append((s + d - t_emg, w_cmd - p_raw, p_sv - p_raw,
                          # per stage, between the publishers' own stamps
                          p_feat - p_raw, p_sv - p_feat, p_cmd - p_sv, w_cmd - p_cmd))
    return wall_rows, len(changes), unanswered


def nothing_found(probe: "Probe", msgs: dict, n_bag: int, n_probe: int) -> str:
    """What the bag and the probe got, when no decision change was found in one of them."""
    from collections import Counter
    svs = [m for _, m in msgs["/sensing_vector"]]
    cmds, cues = msgs["/hand/actuator_command"], msgs["/emg/intent"]
    return (
        f"no sensing-vector changes found (bag {n_bag}, probe {n_probe})"
        f": the bag has {len(svs)} sensing vectors (decisions "
        f"{dict(Counter(m.decision for m in svs))}, max |H| "
        f"{max((abs(m.hand) for m in svs), default=0):.2f}), {len(cmds)} commands, "
        f"{len(cues)} cues; the probe got {len(probe.raw)} raw chunks, "
        f"{len(probe.features)} features, {len(probe.sv)} sensing vectors, "
        f"{len(probe.cmd)} commands")


def report(probe: "Probe", msgs: dict, hop: dict) -> dict:
    """Print the run's figures; the headline figures."""
    threshold = controller_threshold()
    sim_rows = bag_rows(msgs, threshold)
    wall_rows, n_changes, unanswered = probe_rows(probe, threshold)
    if not sim_rows or not wall_rows:
        raise SystemExit(nothing_found(probe, msgs, len(sim_rows), len(wall_rows)))

    def ms(rows, k):
        return np.array([r[k] for r in rows if r[k] is not None]) * 1e3

    wv, total, js_d = ms(sim_rows, 0), ms(sim_rows, 1), ms(sim_rows, 2)
    chunking, from_pub, to_sv_pub, st_feat, st_cls, st_ctrl, st_hop = (
        ms(wall_rows, k) for k in range(7))
    print(f"{n_changes} changes of the decision to hand_close / hand_open seen by the "
          f"probe: {len(wall_rows)} changed the actuator command, {unanswered} changed nothing "
          f"within {RESPONSE_WINDOW * 1e3:.0f} ms (the controller had nothing to do); "
          f"{len(sim_rows)} in the bag")
    print(f"windowing and voting (cue -> last EMG sample of the deciding window): "
          f"median {np.median(wv):.1f} ms, max {wv.max():.1f} ms")
    print(f"chunking (that sample -> end of its raw chunk): median {np.median(chunking):.1f} ms,"
          f" max {chunking.max():.1f} ms")
    # From the raw chunk's publication (the source's own stamp of its write) to the
    # command's arrival: the headline. Its arrival at the probe, the other start below,
    # can itself be late (the probe's delivery), which shortens that figure and can make
    # its split negative; the publishers' stamps do not depend on the probe.
    print(f"pipeline, wall clock (raw chunk published -> first changed actuator command "
          f"arrives; four hops): median {np.median(from_pub):.2f} ms, p99 "
          f"{np.percentile(from_pub, 99):.2f} ms, max {from_pub.max():.2f} ms; of which to "
          f"the sensing vector's publication (features + classifier, two hops): median "
          f"{np.median(to_sv_pub):.2f} ms, min {to_sv_pub.min():.2f} ms")
    print("  per stage, between the publishers' own stamps (median / p99 / max ms): "
          + "; ".join(f"{name} {np.median(v):.2f} / {np.percentile(v, 99):.2f} / {v.max():.2f}"
                      for name, v in (("raw -> features (hop + emg_features)", st_feat),
                                      ("-> sensing vector (hop + emg_classifier)", st_cls),
                                      ("-> command (hop + grasp_controller)", st_ctrl),
                                      ("-> arrival (hop)", st_hop))))
    print(f"  for reference, {hop_bench.describe(hop)}, measured before the graph started; "
          f"the pipeline has four such hops: its median is "
          f"{np.median(from_pub) / (4 * hop['median_ms']):.1f}x four idle hops")
    print("  per change, in order (emg_features / emg_classifier / grasp_controller stage, ms): "
          + ", ".join(f"{a:.1f}/{b:.1f}/{c:.1f}" for a, b, c in zip(st_feat, st_cls, st_ctrl)))
    if js_d.size:
        print(f"EMG sample -> first joint state that moves (simulated clock): median "
              f"{np.median(js_d):.1f} ms")
    after = np.array([r[1] - r[0] for r in sim_rows]) * 1e3
    print(f"total controller delay (cue -> first changed actuator command, simulated clock): "
          f"median {np.median(total):.1f} ms, max {total.max():.1f} ms (bound of Farrell and "
          f"Weir 2007: 125 ms); of which after the deciding window's last sample (chunking, "
          f"the source's timer, pipeline, /clock steps of 5 ms): median "
          f"{np.median(after):.1f} ms, max {after.max():.1f} ms")
    print_deliveries(probe)
    return {"p99": float(np.percentile(from_pub, 99)), "median": float(np.median(from_pub)),
            "total_max": float(total.max())}


def print_deliveries(probe: "Probe") -> None:
    """Every delivery to the probe from 1 s into the scenario, and the late ones grouped
    in bursts."""
    # From 1 s after the scenario's first raw chunk on: until then discovery is still
    # settling, and a reader matched late gets a writer's queued messages in one batch.
    t_start = (probe.raw[0][0] if probe.raw else 0.0) + 1.0
    running = [(tp, t, d) for tp, t, d in probe.delivery if t >= t_start]
    deliv = np.array([d for _, _, d in running] or [0.0]) * 1e3
    print(f"delivery to the probe (publisher's source stamp -> receive stamp) of all "
          f"{deliv.size} raw chunks, sensing vectors and commands from 1 s into the "
          f"scenario: median {np.median(deliv):.2f} ms, p99 {np.percentile(deliv, 99):.2f} "
          f"ms, max {deliv.max():.1f} ms; {int((deliv > 50).sum())} took longer than 50 ms")
    # Late deliveries that arrive together (within 10 ms) are one burst: the probe got
    # nothing for a while, then everything at once.
    bursts = []
    for tp, t, d in sorted((r for r in running if r[2] > 0.05), key=lambda r: r[1]):
        if bursts and t - bursts[-1]["t"] < 0.01:
            b = bursts[-1]
            b["n"] += 1
            b["topics"].add(tp)
            b["worst"] = max(b["worst"], d)
        else:
            bursts.append({"t": t, "n": 1, "topics": {tp}, "worst": d})
    for b in bursts[:10]:
        print(f"  at {b['t'] - t_start + 1.0:.2f} s into the scenario: {b['n']} message(s) "
              f"at once, up to "
              f"{b['worst'] * 1e3:.0f} ms late ({', '.join(sorted(b['topics']))})")
    if len(bursts) > 10:
        print(f"  ... and {len(bursts) - 10} more bursts")
    late = np.array(probe.late) * 1e3
    print(f"(arrival times from the middleware's receive stamps; the probe's callbacks ran "
          f"a median {np.median(late):.2f} ms, p99 {np.percentile(late, 99):.2f} ms later)")


def main() -> None:
    # The floor: one rclpy hop on this machine while it is idle (bench/hop.py).
    hop = hop_bench.measure(10.0)
    results = {}
    for priority in (0, PIPELINE_PRIORITY):
        if priority and not realtime_permitted(priority):
            print(f"== SCHED_FIFO priority {priority} is not permitted here: the headline is "
                  f"the default scheduling's")
            continue
        label = (f"SCHED_FIFO priority {priority}" if priority else "the default scheduling")
        print(f"== the pipeline ({', '.join(PIPELINE)}) and the probe at {label}", flush=True)
        results[label] = run(hop, priority)
    print("pipeline p99 / median / total max (ms): " + "; ".join(
        f"{label}: {r['p99']:.2f} / {r['median']:.2f} / {r['total_max']:.0f}"
        for label, r in results.items()))
    print(f"pipeline_overhead_p99_ms: {list(results.values())[-1]['p99']:.2f}")


if __name__ == "__main__":
    main()
