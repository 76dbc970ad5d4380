"""The main job (``make demo``): run the node graph from its installed executables on the
scripted user intent, record every topic to a bag, print a summary and draw figures
from the bag.

Each node is a separate process started from ``install/myo_hand/lib/myo_hand`` (what
``ros2 run myo_hand <node>`` runs) with its parameter file from ``config/``. This module
only orchestrates processes and reads the bag; it imports no rclpy.

    python -m emg_hand_sim.system.demo --out out/demo
"""
from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path

from emg_hand_sim.common.discovery import linked
from emg_hand_sim.system.graph import Graph, isolate_discovery, share, wait_for_links
from emg_hand_sim.system.scheduling import PIPELINE, PIPELINE_PRIORITY, pipeline_scheduling, \
    priority_of

NODES = ("hand_sim", "bag_recorder", "emg_features", "emg_classifier", "grasp_controller",
         "emg_source")
SIM_TIME = ["-p", "use_sim_time:=true"]
#: The simulator's nice value: below the pipeline's CPU priority (see start_pipeline).
SIM_NICE = 10
# The scenario starts once every link of the pipeline and the recorder listen (discovery
# between processes started together takes seconds).
SOURCE_WAITS = ["-p", "wait_for_subscribers:=2",
                "-p", "wait_for_topics:=['/emg/features:2','/sensing_vector:2',"
                      "'/hand/actuator_command:2','/grasp_controller/state:1',"
                      "'/joint_states:2']"]


def start_node(graph: Graph, name: str, *ros_args, priority: int = 0, nice: int = 0,
               params_file: bool = True, log_name: str | None = None):
    """Start one node of the graph from its installed executable, with its parameter file
    from the installed config/ and the SCHED_FIFO priority of its role; its output in
    ``log_name`` (default ``<name>.log``)."""
    files = ["--params-file", str(share("config", f"{name}.yaml"))] if params_file else []
    return graph.start(name, args=["--ros-args", *files, *ros_args], nice=nice,
                       priority=priority_of(name, priority),
                       log_name=log_name or f"{name}.log")


def start_pipeline(graph: Graph, bag: Path, priority: int, sim_nice: int,
                   node_args: dict | None = None) -> None:
    """Start the simulator, the recorder and the pipeline (``node_args``: a node's extra
    ROS arguments, by its name); wait for their links."""
    extra = node_args or {}
    # The simulator first: it publishes /clock, the time base of every other node. It runs
    # at a lower CPU priority: on two cores it would otherwise take the time of the
    # pipeline under test (which on a prosthesis runs without it); when it falls behind,
    # simulated time slows down for every node alike.
    start_node(graph, "hand_sim", *extra.get("hand_sim", ()), nice=sim_nice)
    start_node(graph, "bag_recorder", "-p", f"output:={bag}", *SIM_TIME, params_file=False)
    # The features node answers messages only and stamps its output with the EMG's own
    # stamps: it needs no clock (and so no /clock subscription to wake it 200 times a
    # second). The classifier judges each window's age on its clock (stale_after).
    start_node(graph, "emg_features", priority=priority)
    start_node(graph, "emg_classifier", *SIM_TIME, *extra.get("emg_classifier", ()),
               priority=priority)
    start_node(graph, "grasp_controller", *SIM_TIME, *extra.get("grasp_controller", ()),
               priority=priority)
    # The scenario starts once every link between the nodes above is up as its subscriber
    # sees it: discovery between two processes sometimes waits for the next periodic
    # announcement (seen: hand_sim and the controller found each other 2.7 s after each
    # had found the rest of the graph).
    wait_for_links(graph.procs, {n: linked(n) for n in
                                 ("hand_sim", "grasp_controller", "emg_classifier")})


def start_source(graph: Graph, priority: int, scenario: str | None, replay: str | None,
                 extra=()):
    """Start the EMG source: the synthetic forearm on the scenario (``extra``: more of
    its ROS arguments), or the replay of a bag's raw EMG on the same contract (the rest
    of the graph is unchanged)."""
    if replay:
        return start_node(graph, "emg_replay", "-p", f"source:={replay}", "-p",
                          "restamp:=true", *SOURCE_WAITS, *SIM_TIME, priority=priority,
                          params_file=False)
    args = ["-p", "exit_when_done:=true", *SIM_TIME, *SOURCE_WAITS, *extra]
    args += ["-p", f"scenario_file:={scenario}"] if scenario else []
    return start_node(graph, "emg_source", *args, priority=priority)


def wait_for_source(graph: Graph, src, timeout: float) -> None:
    """Wait for the source to finish its scenario; fail if another process ends first."""
    deadline = time.monotonic() + timeout
    while src.alive():
        for p in graph.procs:
            if not p.alive() and p is not src:
                raise RuntimeError(f"{p.name} exited early; see {p.log}")
        if time.monotonic() > deadline:
            raise RuntimeError(f"the scenario did not finish within {timeout} s")
        time.sleep(0.2)
    if src.popen.returncode != 0:
        raise RuntimeError(f"{src.name} failed; see {src.log}")


def run_graph(out: Path, scenario: str | None = None, timeout: float = 600.0,
              replay: str | None = None, sim_nice: int = SIM_NICE,
              pipeline_priority: int = PIPELINE_PRIORITY, node_args: dict | None = None,
              player: bool = False) -> Path:
    """Start the whole graph on simulated time, run the scenario to its end, stop; return
    the bag path. Every node is a separate process from its installed executable. With
    ``replay``, the raw EMG (and intent cues) of that bag come from ``emg_replay`` instead
    of the synthetic forearm. The nodes of ``PIPELINE`` run at SCHED_FIFO
    ``pipeline_priority`` where that is permitted (said on stdout either way).
    ``node_args``: a node's extra ROS arguments, by its name. With ``player``, the user
    is ``task_player``'s (the EMG source on its intent commands, the arm on its path), and
    the run ends with its task."""
    bag = out / "bag"
    if bag.exists():
        shutil.rmtree(bag)
    priority, said = pipeline_scheduling(pipeline_priority)
    print(said, flush=True)
    graph = Graph(out / "logs")
    try:
        start_pipeline(graph, bag, priority, sim_nice, node_args)
        extra = node_args or {}
        src = start_source(graph, priority, scenario, replay, extra.get("emg_source", ()))
        if player:
            src = start_node(graph, "task_player", *SIM_TIME, *extra.get("task_player", ()))
        wait_for_source(graph, src, timeout)
        time.sleep(1.0)   # the last windows through the pipeline
    finally:
        # Stop the pipeline first, then the simulator, the recorder last.
        graph.stop_all(last=("hand_sim", "bag_recorder"))
    return bag


def summarize(bag: Path) -> str:
    import numpy as np
    from emg_hand_sim.common.stamps import header_sec
    from emg_hand_sim.forearm.recording import read_bag
    msgs = read_bag(bag)
    lines = [f"bag {bag}:"]
    for topic in sorted(msgs):
        lines.append(f"  {topic}: {len(msgs[topic])} messages")
    intents = [(header_sec(m.header), m.intent, m.level) for _, m in msgs.get("/emg/intent", [])]
    feats = [m for _, m in msgs.get("/emg/features", [])]
    if intents and feats:
        t0 = intents[0][0]
        ends = np.array([header_sec(m.header) for m in feats])
        mav = np.array([np.asarray(m.values)[:len(m.channel_names)] for m in feats])
        lines.append("  intent cues (time from the first, mean MAV over channels while held):")
        for i, (t, cls, lvl) in enumerate(intents):
            t_end = intents[i + 1][0] if i + 1 < len(intents) else ends[-1]
            sel = (ends > t + 0.2) & (ends <= t_end)
            level = f"{mav[sel].mean() * 1e6:7.1f} uV" if sel.any() else "      -"
            lines.append(f"    {t - t0:6.2f} s  {cls:<16} level {lvl:.2f}  MAV {level}")
    svs = [m for _, m in msgs.get("/sensing_vector", [])]
    if svs and intents:
        lines.append("  sensing vector (decision runs, from the first cue):")
        t0 = intents[0][0]
        run_start, cur = 0, None
        for i, m in enumerate(svs + [None]):
            key = None if m is None else (m.decision, m.grasp)
            if key != cur:
                if cur is not None and i - run_start >= 3:
                    ms = svs[run_start:i]
                    h = np.median([x.hand for x in ms])
                    lines.append(f"    {header_sec(ms[0].header) - t0:6.2f} s  {cur[0]:<16} "
                                 f"grasp {cur[1] or '-':<9} H {h:+.2f}  ({i - run_start} windows)")
                run_start, cur = i, key
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/demo", help="output folder")
    ap.add_argument("--scenario", default=None, help="scenario file (default: the package's)")
    ap.add_argument("--replay", default=None, help="replay the raw EMG of this bag instead")
    ap.add_argument("--pipeline-priority", type=int, default=PIPELINE_PRIORITY,
                    help=f"SCHED_FIFO priority of {', '.join(PIPELINE)} (1-99; 0: the "
                         f"default scheduling; default %(default)s, used where permitted)")
    args = ap.parse_args(argv)
    if not 0 <= args.pipeline_priority <= 99:
        ap.error(f"--pipeline-priority {args.pipeline_priority}: accepted range 0-99")
    isolate_discovery()
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    print(f"running the graph; output in {out}", flush=True)
    bag = run_graph(out, args.scenario, replay=args.replay,
                    pipeline_priority=args.pipeline_priority)
    return report(bag, out)


def report(bag: Path, out: Path) -> int:
    """Print the run's summary and its grasps', draw its figures and pictures into
    ``out``; the exit code: 0 if every grasp kept its object over its Hold, else 1."""
    text = summarize(bag)
    print(text)
    from emg_hand_sim.system.figures import draw_all, grasp_summary, grasp_windows
    for fig in draw_all(bag, out):
        print(f"figure: {fig}")
    summary = grasp_summary(bag)
    lines = ["per grasp:"]
    for g, s in summary.items():
        lines.append(f"  {g}: states {' -> '.join(f'{n} ({t:+.2f} s)' for t, n in s['states'])}")
        lines.append(f"    contact at {s['contact_time']} s, hold force {s['hold_force']} N, "
                     f"object gripped: {'yes' if s['object_gripped'] else 'NO'} (kept: "
                     f"{'yes' if s['object_kept'] else 'NO'}), close cue to Closing "
                     f"{s['cue_to_closing']} s")
    print("\n".join(lines))
    # Pictures: the hand in the middle of each grasp's Hold.
    from emg_hand_sim.common.stamps import header_sec
    from emg_hand_sim.forearm.recording import read_bag
    from emg_hand_sim.system.render import render_state, state_from_bag
    states = [m for _, m in read_bag(bag, {"/grasp_controller/state"}).get(
        "/grasp_controller/state", [])]
    js = [m for _, m in read_bag(bag, {"/joint_states"}).get("/joint_states", [])]
    t_js0 = header_sec(js[0].header) if js else 0.0
    for g in grasp_windows(bag):
        holds = [header_sec(m.header) for m in states if m.grasp == g and m.state_name == "Hold"]
        if holds:
            mid = 0.5 * (holds[0] + holds[-1]) - t_js0
            joints, pos, orn = state_from_bag(bag, mid)
            pic = render_state(out / f"hand_{g}.png", joints, pos, orn)
            print(f"picture: {pic}")
    (out / "summary.txt").write_text(text + "\n" + "\n".join(lines) + "\n")
    return 0 if all(s["object_kept"] for s in summary.values()) and summary else 1


if __name__ == "__main__":
    sys.exit(main())
