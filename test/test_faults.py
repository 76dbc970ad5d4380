"""Faults of the graph's own nodes, injected for real into the main job's graph (installed
nodes as processes, simulated time): a node killed with SIGKILL during Hold and started
again. The hand must never close harder because a process restarted, and the graph must
resume and obey the user."""
import math
import os
import signal
import time
from pathlib import Path

import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy

from emg_hand_sim.common.stamps import header_sec as stamp_sec
from emg_hand_sim.system.demo import SIM_NICE, SIM_TIME, start_node, start_pipeline
from grasp_controller.controller import ControllerParams
from harness import Collector, spin_until, wait_linked

HELPERS = Path(__file__).parent / "helpers"

pytestmark = pytest.mark.faults

# The user's cues, sent by the test to the EMG source (intent_source: topic): select the
# tripod grasp and close it (the tripod: the lateral grasp's Hold on the box at times loses
# its contact by itself, a failure of that grasp, docs/evaluation.md, not of a fault); the
# open cue comes once the graph has recovered from the fault (a restarted node takes from
# 1 to over 10 s to start on a loaded machine: a cue at a fixed time may come while the
# node is still down, and is then rightly ignored).
CLOSE_CUES = [("rest", 0.0, 1.0), ("select_tripod", 0.6, 0.6), ("rest", 0.0, 1.0),
              ("hand_close", 0.6, 0.6), ("rest", 0.0, 0.0)]
OPEN_CUES = [("hand_open", 0.6, 0.8), ("rest", 0.0, 0.0)]


class User:
    """The user of the prosthesis, as the test plays them: intent commands to the EMG
    source, each held for its duration (wall-clock seconds) while the test's node spins."""

    def __init__(self, ros_node):
        from emg_hand_sim.common import qos
        from myo_hand.msg import UserIntent
        self.node, self.msg_type = ros_node, UserIntent
        self.pub = ros_node.create_publisher(UserIntent, "/emg/intent_command",
                                             qos.INTENT_COMMAND)

    def cue(self, steps, source, procs) -> None:
        """Express each (intent, level, duration [s]) of ``steps`` in turn, once the EMG
        source ``source`` (its process) takes this user's commands."""
        wait_linked(self.node, source, {"/emg/intent_command": 1}, procs=procs)
        for intent, level, duration in steps:
            self.pub.publish(self.msg_type(intent=intent, level=level))
            t_end = time.monotonic() + duration
            spin_until(self.node, lambda: time.monotonic() > t_end, duration + 1, intent, procs)


#: [s] An open cue after a restart is obeyed within this of its stamp (simulated time):
#: obeyed, not ignored. The main job meets 125 ms (Farrell and Weir, 2007; asserted in make
#: test, on an idle machine); the fault suite's graph, recorder included, on two loaded
#: cores, took 0.42-0.51 s, and 1.55 and 1.74 s in a run where the sensing vectors
#: stopped for the controller's input_timeout (0.5 s) just after the cue.
OPEN_CUE_BOUND = 2.0


#: [m] How far a held object may move after the fault: the tripod's box, once at rest in
#: Hold, creeps under the contact model's regularised friction (seen: up to 3.3 mm over 6 s).
HELD_DRIFT = 0.005
#: [m] over [s]: the held object counts as at rest once it moved less than this over the
#: last REST_SPAN of its poses (it settles into the grip for 1-2 s after Hold, by 0-7 mm).
REST_MOTION, REST_SPAN = 0.0005, 0.5


#: [s] of Hold (simulated time) after which the grasp counts as settled.
HOLD_SETTLED = 1.0


def thumb(msg) -> float:
    return msg.actuator_torque[list(msg.actuator_names).index("thumb")]


@pytest.fixture
def held_graph(graph, ros_node, tmp_path):
    """The graph with the tripod grasp in Hold and the object at rest in it; the test's
    view of its commands, states and the object's poses (each with its arrival time)."""
    from geometry_msgs.msg import PoseStamped
    from myo_hand.msg import ActuatorCommand, ControllerState
    qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
    cmds = Collector(ros_node, ActuatorCommand, "/hand/actuator_command", qos)
    states = Collector(ros_node, ControllerState, "/grasp_controller/state", qos)
    poses = Collector(ros_node, PoseStamped, "/object/pose", qos)
    # The simulator at a lower CPU priority, as in the main job: on two cores the graph,
    # the recorder and this test take all the CPU, and the pipeline then lags simulated
    # time by up to 2 s; a simulator that yields slows simulated time instead.
    start_pipeline(graph, tmp_path / "bag", priority=0, sim_nice=SIM_NICE)
    src = start_node(graph, "emg_source", "-p", "intent_source:=topic", *SIM_TIME)
    # The user begins once the controller has sensing vectors from the source's EMG.
    t_source = time.monotonic()
    spin_until(ros_node, lambda: any(not m.input_timed_out for m, t in
                                     zip(states.msgs, states.times) if t > t_source), 40,
               "sensing vectors at the controller", graph.procs,
               detail=lambda: transitions(states))
    user = User(ros_node)
    user.cue(CLOSE_CUES, src, graph.procs)
    # Settled: the close cue's Squeeze (if it came) is over and the object at rest.
    spin_until(ros_node, lambda: any(m.state_name == "Hold" and m.time_in_state >= HOLD_SETTLED
                                     for m in states.msgs), 40,
               "the tripod grasp's settled Hold", graph.procs,
               detail=lambda: transitions(states))
    spin_until(ros_node, lambda: drift(object_at(poses, time.monotonic() - REST_SPAN))
               < REST_MOTION, 20, "the held object at rest", graph.procs,
               detail=lambda: f"{drift(object_at(poses, time.monotonic() - REST_SPAN))} m")
    return cmds, states, user, poses


#: [s] How far the sensing vectors may lag the controller's clock once the graph has
#: recovered: a restarted EMG source starts behind the clock on a loaded machine (seen:
#: 3.5 s) and catches up at about 0.4 s a second, and the controller takes what arrives.
CAUGHT_UP = 0.3


def wait_recovered(ros_node, states, since: float, state: str, procs) -> None:
    """Wait until two successive controller states received after ``since`` (monotonic
    time) say the controller is in ``state`` with its input and the hand's state, and
    the sensing vectors have caught up with its clock."""
    from myo_hand.msg import SensingVector
    from emg_hand_sim.common import qos
    sensing = Collector(ros_node, SensingVector, "/sensing_vector", qos.STREAM_IN)

    def recovered():
        recent = [m for m, t in zip(states.msgs, states.times) if t > since][-2:]
        return len(recent) == 2 and all(
            m.state_name == state and not m.input_timed_out and not m.hand_state_stale
            for m in recent) and len(sensing.msgs) > 5 and stamp_sec(
            sensing.msgs[-1].header) > stamp_sec(recent[-1].header) - CAUGHT_UP

    spin_until(ros_node, recovered, 60, f"the controller in {state} with its input and the "
               f"hand's state, the sensing vectors caught up", procs,
               detail=lambda: transitions(states) + (
                   f"; the last sensing vector at {stamp_sec(sensing.msgs[-1].header):.2f} s"
                   if sensing.msgs else "; no sensing vector"))


def transitions(states) -> str:
    """The controller's states as the test received them, each change once (for a
    failure's message)."""
    said = []
    for m in states.msgs:
        now = (m.state_name, m.input_timed_out, m.hand_state_stale)
        if not said or said[-1][1:] != now:
            said.append((round(stamp_sec(m.header), 2), *now))
    return "states (stamp, name, input timed out, hand's state stale): " + str(said[-12:])


def proc_of(graph, name):
    return next(p for p in graph.procs if p.name == name and p.alive())


@pytest.mark.slow
def test_hand_sim_killed_and_restarted_during_hold_never_raises_the_torque(
        graph, ros_node, held_graph, request):
    cmds, states, user, _ = held_graph
    request.node.user_properties.append(("tried", "SIGKILL hand_sim in Hold, restart"))
    t_hold = time.monotonic()
    spin_until(ros_node, lambda: time.monotonic() > t_hold + 0.5, 2, "0.5 s of Hold")
    held = max(thumb(m) for m in cmds.msgs[-20:])
    sim = proc_of(graph, "hand_sim")
    os.killpg(sim.popen.pid, signal.SIGKILL)
    sim.wait_exit(10)
    t_kill = time.monotonic()
    spin_until(ros_node, lambda: time.monotonic() > t_kill + 2.0, 3, "2 s without the hand")
    start_node(graph, "hand_sim", nice=SIM_NICE, log_name="hand_sim_restarted.log")
    t_restart = time.monotonic()
    running = [p for p in graph.procs if p is not sim]      # every process must stay up
    ctl = proc_of(graph, "grasp_controller")
    # The controller sees its clock go back and starts afresh in Neutral, without torque.
    spin_until(ros_node, lambda: "the clock went back" in ctl.output(), 30,
               "the controller to see the clock go back", running)

    def after():
        return [m for m, t in zip(cmds.msgs, cmds.times) if t > t_restart]

    spin_until(ros_node, lambda: len(after()) > 20, 20, "commands after the restart", running)
    assert max(thumb(m) for m in after()) <= held + 1e-9
    # The graph resumes and obeys the open cue: from Neutral an open signal is Extend.
    wait_recovered(ros_node, states, t_restart, "Neutral", running)
    user.cue(OPEN_CUES, proc_of(graph, "emg_source"), running)
    spin_until(ros_node, lambda: any(m.state_name == "Extend" for m, t in
                                     zip(states.msgs, states.times) if t > t_restart), 60,
               "the open cue after the restart", running, detail=lambda: transitions(states))
    assert max(thumb(m) for m in after()) <= held + 1e-9
    assert not any(m.state_name in ("Closing", "Squeeze") for m, t in
                   zip(states.msgs, states.times) if t > t_restart)
    src = proc_of(graph, "emg_source")
    assert "the clock went back" in src.output()
    assert "raw EMG stream restarted" in proc_of(graph, "emg_features").output()
    assert "no time has passed on the node's clock" in ctl.output()


#: The controller's slip response: its hold torque rises at ``slip_gain`` [N m/s] while
#: the object moves faster than ``slip_speed`` [m/s] (config/grasp_controller.yaml).
SLIP_GAIN, SLIP_SPEED = ControllerParams.slip_gain, ControllerParams.slip_speed
#: [s] what the controller may see of a slip that the test's poses do not show (it takes
#: the latest pose each period; the test takes every one): two control periods.
SLIP_LAG = 0.02


def slip_time(poses, since):
    """[s] The simulated time after ``since`` [s] during which the object moved faster
    than SLIP_SPEED, from successive received poses."""
    track = sorted((stamp_sec(m.header), (m.pose.position.x, m.pose.position.y,
                                          m.pose.position.z)) for m in poses.msgs)
    total = 0.0
    for (t0, p0), (t1, p1) in zip(track, track[1:]):
        if t1 > max(t0, since) and math.dist(p0, p1) > SLIP_SPEED * (t1 - t0):
            total += t1 - t0
    return total


def object_at(poses, since):
    """The object's positions [m] received since ``since`` (monotonic time)."""
    return [(m.pose.position.x, m.pose.position.y, m.pose.position.z)
            for m, t in zip(poses.msgs, poses.times) if t > since]


def drift(path) -> float:
    """[m] The farthest any position of ``path`` is from its first, per axis (inf for
    fewer than two positions)."""
    if len(path) < 2:
        return math.inf
    return max(abs(a - b) for p in path for a, b in zip(p, path[0]))


@pytest.mark.slow
@pytest.mark.parametrize("node", [
    "emg_features", "emg_classifier", "emg_source",
    "grasp_controller"])
def test_a_pipeline_node_killed_during_hold_keeps_the_object_held(
        graph, ros_node, held_graph, request, node):
    from myo_hand.msg import ControllerState, UserIntent
    cmds, states, user, poses = held_graph
    cues = Collector(ros_node, UserIntent, "/emg/intent",
                     QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    t_hold = time.monotonic()
    victim = proc_of(graph, node)
    os.killpg(victim.popen.pid, signal.SIGKILL)
    victim.wait_exit(10)
    request.node.user_properties.append(("tried", f"SIGKILL {node} in Hold, restart"))
    t_kill = time.monotonic()
    spin_until(ros_node, lambda: time.monotonic() > t_kill + 2.0, 3, "2 s without it")
    n_before = len(cmds.msgs)          # what the victim sent before it died is in by now
    # The grip the controller last commanded (a slip may have raised it up to its death).
    held = max(thumb(m) for m in cmds.msgs[n_before - 20:n_before])
    # On the graph's clock, as start_pipeline starts it: a classifier on wall time would
    # take the features for another clock's and classify none.
    args = SIM_TIME if node in ("grasp_controller", "emg_classifier") else []
    if node == "emg_source":
        args = ["-p", "intent_source:=topic", *SIM_TIME]
    start_node(graph, node, *args, log_name=f"{node}_restarted.log")
    t_restart = time.monotonic()
    alive = [p for p in graph.procs if p is not victim]
    if node == "grasp_controller":     # the new controller must command, not the hand alone
        ctl = proc_of(graph, node)
        spin_until(ros_node, lambda: "the hand confirms the resumed Hold" in ctl.output(), 30,
                   "the restarted controller to resume the Hold", alive)
    spin_until(ros_node, lambda: len(cmds.msgs) > n_before + 100, 30,
               "commands after the restart", alive)
    # Held through the outage and the restart: the restart never raised the grip (only
    # the slip response may, at its rate while the object moves), the object stayed put.
    after = cmds.msgs[n_before:]
    assert thumb(after[0]) <= held + 1e-9, "the restart raised the grip"
    slip_rise = SLIP_GAIN * (slip_time(poses, stamp_sec(after[0].header)) + SLIP_LAG)
    assert max(thumb(m) for m in after) <= held + slip_rise + 1e-9, (held, slip_rise)
    assert min(thumb(m) for m in after) > 0.5 * held, "the grip was let go"
    assert drift(object_at(poses, t_hold - REST_SPAN)) < HELD_DRIFT, [
        (round(t - t_hold, 2), p) for t, p in zip(poses.times, object_at(poses, 0))
        if t > t_hold - REST_SPAN][::50]
    # The graph obeys the open cue as it did before the fault.
    wait_recovered(ros_node, states, t_restart, "Hold", alive)
    user.cue(OPEN_CUES, proc_of(graph, "emg_source"), alive)

    def opening():
        # The open signal's transition: Hold to Opening or, should a loss of contact have
        # started a Closing again just before the cue, Closing to Neutral.
        return [m for m, t in zip(states.msgs, states.times) if t > t_restart and (
            m.state_name == "Opening" or (m.state_name == "Neutral"
                                          and m.previous_state == ControllerState.CLOSING))]

    def open_cues():
        return [stamp_sec(m.header) for m in cues.msgs if m.intent == "hand_open"]

    spin_until(ros_node, lambda: opening() and open_cues(), 30, "Opening on the open cue",
               alive, detail=lambda: transitions(states))
    t_cue = min(open_cues())
    t_open = stamp_sec(opening()[0].header)
    assert t_cue < t_open < t_cue + OPEN_CUE_BOUND, (t_cue, t_open)


#: [s] How long a pipeline node is stopped (SIGSTOP) in Hold, and when, into the stop,
#: the user cues an open that the node's backlog then carries.
STOPPED, CUE_INTO_STOP = 3.0, 0.5


@pytest.mark.slow
@pytest.mark.parametrize("node", [
    "emg_source", "emg_features", "emg_classifier", "grasp_controller"])
def test_a_pipeline_node_stopped_during_hold_acts_on_none_of_its_backlog(
        graph, ros_node, held_graph, request, node):
    """SIGSTOP of a pipeline node in Hold for 3 s, an open cued and taken back during the
    stop: when the node runs again, its backlog of old EMG (an open seconds old) is not
    acted on; the Hold stays, the object held; the graph then obeys a fresh open cue."""
    cmds, states, user, poses = held_graph
    request.node.user_properties.append(("tried", f"SIGSTOP {node} in Hold for "
                                         f"{STOPPED:g} s, an open cued during the stop"))
    victim = proc_of(graph, node)
    src = proc_of(graph, "emg_source")
    t_hold = time.monotonic()
    os.killpg(victim.popen.pid, signal.SIGSTOP)
    try:
        spin_until(ros_node, lambda: time.monotonic() > t_hold + CUE_INTO_STOP, 2, "the stop")
        user.pub.publish(user.msg_type(intent="hand_open", level=0.6))
        spin_until(ros_node, lambda: time.monotonic() > t_hold + CUE_INTO_STOP + 0.6, 2,
                   "the open cue")
        user.pub.publish(user.msg_type(intent="rest", level=0.0))
        spin_until(ros_node, lambda: time.monotonic() > t_hold + STOPPED, 3, "the stop's end")
    finally:
        os.killpg(victim.popen.pid, signal.SIGCONT)
    t_cont = time.monotonic()
    # The backlog arrives at once and is judged within a second or two; the Hold stays.
    spin_until(ros_node, lambda: time.monotonic() > t_cont + 4.0, 6, "the backlog", graph.procs)
    after = [m for m, t in zip(states.msgs, states.times) if t > t_hold]
    assert after and all(m.state_name == "Hold" for m in after), transitions(states)
    assert drift(object_at(poses, t_hold - REST_SPAN)) < HELD_DRIFT
    judge = "emg_classifier" if node != "grasp_controller" else node
    assert "old by its EMG" in proc_of(graph, judge).output()
    # Not deaf: the graph obeys a fresh open cue.
    wait_recovered(ros_node, states, t_cont, "Hold", graph.procs)
    t_cue = time.monotonic()
    user.cue(OPEN_CUES, src, graph.procs)
    spin_until(ros_node, lambda: any(m.state_name == "Opening" for m, t in
                                     zip(states.msgs, states.times) if t > t_cue), 30,
               "Opening on the fresh open cue", graph.procs, detail=lambda: transitions(states))


@pytest.mark.slow
def test_the_simulator_stopped_during_hold_stops_the_clock_and_the_hand_stays_held(
        graph, ros_node, held_graph, request):
    """SIGSTOP of hand_sim in Hold for 3 s: simulated time stands still; the controller's
    watchdog on the steady clock says so and reports the hand's state stale, no
    transition comes, the grip is not raised, and once the simulator runs again the Hold
    goes on with the object held and the clock running."""
    cmds, states, user, poses = held_graph
    request.node.user_properties.append(("tried", f"SIGSTOP hand_sim in Hold for "
                                         f"{STOPPED:g} s"))
    sim, ctl = proc_of(graph, "hand_sim"), proc_of(graph, "grasp_controller")
    held = max(thumb(m) for m in cmds.msgs[-20:])
    t_stop, sim_stop = time.monotonic(), stamp_sec(cmds.msgs[-1].header)
    os.killpg(sim.popen.pid, signal.SIGSTOP)
    try:
        spin_until(ros_node, lambda: time.monotonic() > t_stop + STOPPED, STOPPED + 2,
                   "the stop")
        # The controller's timers stop with its clock: it says the stop once (its
        # watchdog runs on the steady clock), with the hand's state stale.
        during = [m for m, t in zip(states.msgs, states.times) if t > t_stop]
    finally:
        os.killpg(sim.popen.pid, signal.SIGCONT)
    t_cont = time.monotonic()
    assert "no time has passed on the node's clock" in ctl.output()
    assert during and during[-1].hand_state_stale, transitions(states)
    assert all(m.state_name == "Hold" for m in during), transitions(states)
    wait_recovered(ros_node, states, t_cont, "Hold", graph.procs)
    assert "the node's clock runs again" in ctl.output()
    after = [m for m, t in zip(states.msgs, states.times) if t > t_stop]
    assert all(m.state_name == "Hold" for m in after), transitions(states)
    assert max(thumb(m) for m, t in zip(cmds.msgs, cmds.times) if t > t_stop) <= \
        held + SLIP_GAIN * (slip_time(poses, sim_stop) + SLIP_LAG) + 1e-9
    assert drift(object_at(poses, t_stop - REST_SPAN)) < HELD_DRIFT


#: A second publisher's flood on /emg/raw: chunks a second, for seconds.
FLOOD_RATE, FLOOD_SECONDS = 2000, 5
#: [kB] How much the features node's resident memory may grow during the flood.
FLOOD_MEMORY = 50_000


def resident_kb(pid: int) -> int:
    """[kB] A process's resident memory (VmRSS)."""
    with open(f"/proc/{pid}/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))


@pytest.mark.slow
@pytest.mark.parametrize("source", ["", "/emg_source_2"])
def test_a_second_publisher_on_the_raw_emg_never_takes_the_stream_over(
        graph, ros_node, held_graph, request, source):
    """A second process floods /emg/raw (2000 chunks/s for 5 s, a stream consistent in
    itself, a strong contraction) during the Hold, under no source or another: the
    features node ignores it and says so, the real stream's windows go on unbroken, the
    Hold stays, and the node's memory stays bounded."""
    from myo_hand.msg import EmgFeatures
    _, states, _, poses = held_graph
    request.node.user_properties.append(("tried", f"a second /emg/raw publisher "
                                         f"({source or 'no source'}), {FLOOD_RATE} chunks/s "
                                         f"for {FLOOD_SECONDS} s, in Hold"))
    windows = Collector(ros_node, EmgFeatures, "/emg/features",
                        QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE))
    features = proc_of(graph, "emg_features")
    before = resident_kb(features.popen.pid)
    t_start = time.monotonic()
    flood = graph.start("emg_flood", python_script=HELPERS / "emg_flood.py",
                        args=[source, str(FLOOD_RATE), str(FLOOD_SECONDS)])
    spin_until(ros_node, lambda: "sent" in flood.output(), 40, "the flood", graph.procs)
    grown = resident_kb(features.popen.pid) - before
    t_end = time.monotonic()
    spin_until(ros_node, lambda: time.monotonic() > t_end + 1.0, 2, "a second after it")
    during = [m for m, t in zip(windows.msgs, windows.times) if t_start < t < t_end]
    sent = int(flood.output().split("sent ")[1].split()[0])
    assert sent > FLOOD_RATE * FLOOD_SECONDS / 2, flood.output()
    assert len(during) > 40, len(during)
    index = [m.window_index for m in during]
    assert index == list(range(index[0], index[0] + len(index))), "the real stream broke"
    assert not any(m.flags for m in during), [m.flags for m in during if m.flags][:5]
    assert all(m.state_name == "Hold" for m, t in zip(states.msgs, states.times)
               if t > t_start), transitions(states)
    assert drift(object_at(poses, t_start - REST_SPAN)) < HELD_DRIFT
    assert f"ignored raw EMG from {source!r}" in features.output()
    assert "takes the stream over" not in features.output()
    assert grown < FLOOD_MEMORY, grown


def sequences(bag, topic, field, read):
    """The ``field`` of every ``topic`` message in ``bag`` as read by ``read``."""
    from rclpy.serialization import deserialize_message
    from emg_hand_sim.nodes.bag_recorder import message_class
    out = []
    for bm in read(bag, {topic}):
        out.append(getattr(deserialize_message(bm.raw, message_class(bm.msgtype)), field))
    return out


#: The EMG streams and the field that numbers their messages.
NUMBERED = {"/emg/raw": "sequence", "/emg/features": "window_index"}


@pytest.mark.slow
def test_the_recorder_killed_during_hold_loses_nothing(
        graph, ros_node, held_graph, tmp_path, request):
    from myo_hand.msg import EmgRaw
    from emg_hand_sim.forearm.bag_recovery import iter_readable
    from emg_hand_sim.forearm.recording import iter_bag
    request.node.user_properties.append(("tried", "SIGKILL bag_recorder in Hold, restart"))
    raws = Collector(ros_node, EmgRaw, "/emg/raw")
    spin_until(ros_node, lambda: len(raws.msgs) > 40, 10, "a second of raw EMG")
    victim = proc_of(graph, "bag_recorder")
    os.killpg(victim.popen.pid, signal.SIGKILL)
    victim.wait_exit(10)
    t_kill = time.monotonic()
    # Started again at once, to a new bag: the streams' publishers keep their last 400
    # messages (10 s) for it.
    again = start_node(graph, "bag_recorder", "-p", f"output:={tmp_path / 'bag.restarted'}",
                       "-p", "use_sim_time:=true", params_file=False,
                       log_name="bag_recorder_restarted.log")
    spin_until(ros_node, lambda: "recording /emg/features" in again.output(), 30,
               "the restarted recorder", [again])
    spin_until(ros_node, lambda: time.monotonic() > t_kill + 8.0, 10, "more of the run")
    assert again.stop() == 0, again.output()
    # The killed recorder's bag holds, once rescued, all it had received up to its last
    # flush (flush_period 0.2 s): every chunk the test had a second before the kill.
    killed = sequences(tmp_path / "bag", "/emg/raw", "sequence", iter_readable)
    early = [m.sequence for m, t in zip(raws.msgs, raws.times) if t < t_kill - 1.0]
    assert set(early) <= set(killed), sorted(set(early) - set(killed))[:10]
    # The two bags together hold every message of the numbered streams, from the first.
    lost = 0
    for topic, field in NUMBERED.items():
        both = set(sequences(tmp_path / "bag", topic, field, iter_readable))
        both |= set(sequences(tmp_path / "bag.restarted", topic, field, iter_bag))
        missing = set(range(max(both) + 1)) - both
        lost += len(missing)
        assert not missing, (topic, sorted(missing)[:10])
    request.node.user_properties.append(("lost", lost))
