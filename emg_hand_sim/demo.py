"""The main job (``make demo``): run the node graph from its installed executables on the
scripted user intent, record every topic to a bag, print a summary and draw figures
from the bag.

Each node is a separate process started from ``install/myo_hand/lib/myo_hand`` (what
``ros2 run myo_hand <node>`` runs) with its parameter file from ``config/``. This module
only orchestrates processes and reads the bag; it imports no rclpy.

    python -m emg_hand_sim.demo --out out/demo
"""
from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from emg_hand_sim.links import linked, missing_links


def isolate_discovery() -> None:
    """Localhost-only DDS discovery on a domain of this run's own, unless the environment
    already says otherwise (tools/bootstrap.sh does): for the main job and the benchmarks
    when they are started without it. Call before rclpy loads or a node starts."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 90 + 5))


# The pipeline under test, from the EMG features to the actuator commands: on a prosthesis
# these run at a real-time priority above everything else on its processor. The graph runs
# them at SCHED_FIFO with this priority where the system permits it (0: the default
# scheduling, as the simulator and the recorder always run).
PIPELINE = ("emg_features", "emg_classifier", "grasp_controller")
PIPELINE_PRIORITY = 10
# The EMG source stands for the device's driver, which on a prosthesis is real-time too:
# one step below the pipeline, so that it never delays the pipeline's processing but a
# chunk it has begun to send is not held up by the simulator or the recorder.
SOURCES = ("emg_source", "emg_replay")


def source_priority(pipeline_priority: int) -> int:
    """The EMG source's SCHED_FIFO priority beside the pipeline's (0: default)."""
    return max(pipeline_priority - 1, 1) if pipeline_priority > 0 else 0


def realtime_permitted(priority: int) -> bool:
    """Whether a thread of this process may run at SCHED_FIFO ``priority`` (root, or
    CAP_SYS_NICE, or an rtprio limit that high). Tried on a short-lived thread of its own,
    so that no other thread's scheduling changes."""
    if priority <= 0 or not hasattr(os, "SCHED_FIFO"):
        return False
    result = []

    def trial():
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            result.append(True)
        except OSError:
            result.append(False)

    t = threading.Thread(target=trial)
    t.start()
    t.join()
    return bool(result and result[0])


def pipeline_scheduling(requested: int) -> tuple[int, str]:
    """The SCHED_FIFO priority the pipeline gets for ``requested`` (0: the default
    scheduling, also where real-time priority is not permitted), and what to say of it."""
    names = ", ".join(PIPELINE)
    if requested > 0 and realtime_permitted(requested):
        return requested, (f"pipeline ({names}) at SCHED_FIFO priority {requested}, the EMG "
                           f"source at {source_priority(requested)}")
    why = (f" (SCHED_FIFO priority {requested} is not permitted here)" if requested > 0
           else "")
    return 0, f"pipeline ({names}) at the default scheduling{why}"


def install_paths():
    from ament_index_python import get_package_prefix, get_package_share_directory
    prefix = Path(get_package_prefix("myo_hand"))
    return prefix / "lib" / "myo_hand", Path(get_package_share_directory("myo_hand"))


def _child_setup(nice: int, priority: int):
    """What a child process runs before its executable: its nice value, or SCHED_FIFO at
    ``priority`` (every thread it starts inherits it). None when there is nothing to do."""
    if not nice and not priority:
        return None

    def setup():
        if nice:
            os.nice(nice)
        if priority:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    return setup


class Proc:
    def __init__(self, name, cmd, log_dir: Path, nice: int = 0, priority: int = 0):
        self.name = name
        self.log = log_dir / f"{name}.log"
        self.fh = open(self.log, "wb")
        env = dict(os.environ)
        # Log lines reach the file at once (the graph's start waits for some of them).
        env.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "0")
        env.setdefault("PYTHONUNBUFFERED", "1")
        self.popen = subprocess.Popen(cmd, stdout=self.fh, stderr=subprocess.STDOUT, env=env,
                                      stdin=subprocess.DEVNULL, start_new_session=True,
                                      preexec_fn=_child_setup(nice, priority))

    def alive(self):
        return self.popen.poll() is None

    def stop(self, timeout=15.0):
        if self.alive():
            os.killpg(self.popen.pid, signal.SIGINT)
            try:
                self.popen.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.popen.pid, signal.SIGKILL)
                self.popen.wait(5)
        self.fh.close()
        return self.popen.returncode


def wait_for_links(procs, wanted: dict, timeout: float = 60.0) -> None:
    """Wait until each process's log shows its inputs linked (name -> {topic: publishers},
    :mod:`emg_hand_sim.links`); fail naming what is missing, or the process that exited."""
    by_name = {p.name: p for p in procs}
    deadline = time.monotonic() + timeout
    while True:
        missing = {}
        for name, links in wanted.items():
            p = by_name[name]
            if not p.alive():
                raise RuntimeError(f"{name} exited early; see {p.log}")
            gap = missing_links(p.log.read_text(errors="replace"), links)
            if gap:
                missing[name] = gap
        if not missing:
            return
        if time.monotonic() > deadline:
            raise RuntimeError(f"the graph's links did not come up within {timeout:g} s: "
                               f"missing (publishers seen) {missing}")
        time.sleep(0.1)


NODES = ("hand_sim", "bag_recorder", "emg_features", "emg_classifier", "grasp_controller",
         "emg_source")


def run_graph(out: Path, scenario: str | None = None, timeout: float = 600.0,
              replay: str | None = None, sim_nice: int = 10,
              pipeline_priority: int = PIPELINE_PRIORITY) -> Path:
    """Start the whole graph on simulated time, run the scenario to its end, stop; return
    the bag path. Every node is a separate process from its installed executable. With
    ``replay``, the raw EMG (and intent cues) of that bag come from ``emg_replay`` instead
    of the synthetic forearm. The nodes of ``PIPELINE`` run at SCHED_FIFO
    ``pipeline_priority`` where that is permitted (said on stdout either way)."""
    lib, share = install_paths()
    cfg = share / "config"
    logs = out / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    bag = out / "bag"
    if bag.exists():
        shutil.rmtree(bag)
    procs = []
    sim_time = ["-p", "use_sim_time:=true"]
    priority, said = pipeline_scheduling(pipeline_priority)
    print(said, flush=True)

    def start(name, *ros_args, params_file=True, nice=0):
        cmd = [str(lib / name), "--ros-args"]
        if params_file:
            cmd += ["--params-file", str(cfg / f"{name}.yaml")]
        p = Proc(name, cmd + list(ros_args), logs, nice,
                 priority if name in PIPELINE else
                 source_priority(priority) if name in SOURCES else 0)
        procs.append(p)
        return p

    try:
        # The simulator first: it publishes /clock, the time base of every other node. It
        # runs at a lower CPU priority: on two cores it would otherwise take the time of
        # the pipeline under test (which on a prosthesis runs without it); when it falls
        # behind, simulated time slows down for every node alike.
        start("hand_sim", nice=sim_nice)
        start("bag_recorder", "-p", f"output:={bag}", *sim_time, params_file=False)
        # Features and classifier answer messages only and stamp their output with the
        # EMG's own stamps: they need no clock (and so no /clock subscription to wake them
        # 200 times a second).
        start("emg_features")
        start("emg_classifier")
        start("grasp_controller", *sim_time)
        # The scenario starts once every link between the nodes above is up as its
        # subscriber sees it: discovery between two processes sometimes waits for the next
        # periodic announcement (seen: hand_sim and the controller found each other 2.7 s
        # after each had found the rest of the graph).
        wait_for_links(procs, {n: linked(n) for n in
                               ("hand_sim", "grasp_controller", "emg_classifier")})
        src_args = ["-p", "exit_when_done:=true", *sim_time,
                    # The scenario starts once every link of the pipeline and the recorder
                    # listen (discovery between processes started together takes seconds).
                    "-p", "wait_for_subscribers:=2",
                    "-p", "wait_for_topics:=['/emg/features:2','/sensing_vector:2',"
                          "'/hand/actuator_command:2','/grasp_controller/state:1',"
                          "'/joint_states:2']"]
        if replay:
            # The replay source on the same contract: the rest of the graph is unchanged.
            waits = [a for a in src_args if a.startswith("wait_for")]
            src = start("emg_replay", "-p", f"source:={replay}", "-p", "restamp:=true",
                        *[x for w in waits for x in ("-p", w)], *sim_time,
                        params_file=False)
        else:
            if scenario:
                src_args += ["-p", f"scenario_file:={scenario}"]
            src = start("emg_source", *src_args)
        deadline = time.monotonic() + timeout
        while src.alive():
            for p in procs:
                if not p.alive() and p is not src:
                    raise RuntimeError(f"{p.name} exited early; see {p.log}")
            if time.monotonic() > deadline:
                raise RuntimeError(f"the scenario did not finish within {timeout} s")
            time.sleep(0.2)
        if src.popen.returncode != 0:
            raise RuntimeError(f"emg_source failed; see {src.log}")
        time.sleep(1.0)   # the last windows through the pipeline
    finally:
        # Stop the pipeline first, then the simulator, the recorder last.
        order = [p for p in procs if p.name not in ("bag_recorder", "hand_sim")]
        for p in reversed(order):
            p.stop()
        for name in ("hand_sim", "bag_recorder"):
            for p in procs:
                if p.name == name:
                    p.stop()
    return bag


def summarize(bag: Path) -> str:
    import numpy as np
    from emg_hand_sim.recording import read_bag, stamp_sec
    msgs = read_bag(bag)
    lines = [f"bag {bag}:"]
    for topic in sorted(msgs):
        lines.append(f"  {topic}: {len(msgs[topic])} messages")
    intents = [(stamp_sec(m.header), m.intent, m.level) for _, m in msgs.get("/emg/intent", [])]
    feats = [m for _, m in msgs.get("/emg/features", [])]
    if intents and feats:
        t0 = intents[0][0]
        ends = np.array([stamp_sec(m.header) for m in feats])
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
                    lines.append(f"    {stamp_sec(ms[0].header) - t0:6.2f} s  {cur[0]:<16} "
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
    text = summarize(bag)
    print(text)
    from emg_hand_sim.figures import draw_all, grasp_summary, grasp_windows
    for fig in draw_all(bag, out):
        print(f"figure: {fig}")
    summary = grasp_summary(bag)
    lines = ["per grasp:"]
    for g, s in summary.items():
        lines.append(f"  {g}: states {' -> '.join(f'{n} ({t:+.2f} s)' for t, n in s['states'])}")
        lines.append(f"    contact at {s['contact_time']} s, hold force {s['hold_force']} N, "
                     f"object held: {'yes' if s['object_held'] else 'NO'}, close cue to "
                     f"Closing {s['cue_to_closing']} s")
    print("\n".join(lines))
    # Pictures: the hand in the middle of each grasp's Hold.
    from emg_hand_sim.recording import read_bag, stamp_sec
    from emg_hand_sim.render import render_state, state_from_bag
    states = [m for _, m in read_bag(bag, {"/grasp_controller/state"}).get(
        "/grasp_controller/state", [])]
    js = [m for _, m in read_bag(bag, {"/joint_states"}).get("/joint_states", [])]
    t_js0 = stamp_sec(js[0].header) if js else 0.0
    for g in grasp_windows(bag):
        holds = [stamp_sec(m.header) for m in states if m.grasp == g and m.state_name == "Hold"]
        if holds:
            mid = 0.5 * (holds[0] + holds[-1]) - t_js0
            joints, pos, orn = state_from_bag(bag, mid)
            pic = render_state(out / f"hand_{g}.png", joints, pos, orn)
            print(f"picture: {pic}")
    (out / "summary.txt").write_text(text + "\n" + "\n".join(lines) + "\n")
    return 0 if all(s["object_held"] for s in summary.values()) and summary else 1


if __name__ == "__main__":
    sys.exit(main())
