"""Faults of the graph's own nodes, injected for real into the main job's graph (installed
nodes as processes, simulated time): a node killed with SIGKILL during Hold and started
again. The hand must never close harder because a process restarted, and the graph must
resume and obey the user."""
import math
import os
import signal
import time

import pytest
import yaml
from rclpy.qos import QoSProfile, ReliabilityPolicy

from emg_hand_sim.common.stamps import header_sec as stamp_sec
from emg_hand_sim.system.demo import start_node, start_pipeline, start_source
from grasp_controller.controller import ControllerParams
from harness import Collector, spin_until

pytestmark = pytest.mark.faults

# Select the lateral grasp, close it, hold for long enough to kill and restart a node,
# then open: the cue the restarted graph must obey.
SCENARIO = {"name": "fault", "loop": False, "steps": [
    {"intent": "rest", "level": 0.0, "duration": 1.0},
    {"intent": "select_lateral", "level": 0.6, "duration": 0.6},
    {"intent": "rest", "level": 0.0, "duration": 1.0},
    {"intent": "hand_close", "level": 0.6, "duration": 0.6},
    # Holding this long: a node killed in Hold, restarted, must be linked again before
    # the open cue (on a loaded machine a restarted emg_features once started 10.6 s
    # after the kill, and the cue, 12 s into Hold, had come 8.6 s after it).
    {"intent": "rest", "level": 0.0, "duration": 20.0},
    {"intent": "hand_open", "level": 0.6, "duration": 0.8},
    {"intent": "rest", "level": 0.0, "duration": 1.5}]}


#: [s] An open cue after a restart is obeyed within this of its stamp (simulated time).
#: The main job meets 125 ms (Farrell and Weir, 2007; asserted in make test); the fault
#: suite's graph, recorder included, took 0.42-0.51 s on a machine loaded by other tests.
OPEN_CUE_BOUND = 1.0


#: [s] of Hold (simulated time) after which the grasp counts as settled.
HOLD_SETTLED = 1.0


def thumb(msg) -> float:
    return msg.actuator_torque[list(msg.actuator_names).index("thumb")]


@pytest.fixture
def held_graph(graph, ros_node, tmp_path):
    """The graph with the lateral grasp in Hold; the test's view of its commands and
    states (each with its arrival time)."""
    from myo_hand.msg import ActuatorCommand, ControllerState
    qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
    cmds = Collector(ros_node, ActuatorCommand, "/hand/actuator_command", qos)
    states = Collector(ros_node, ControllerState, "/grasp_controller/state", qos)
    scenario = tmp_path / "fault.yaml"
    scenario.write_text(yaml.safe_dump(SCENARIO))
    start_pipeline(graph, tmp_path / "bag", priority=0, sim_nice=0)
    start_source(graph, 0, str(scenario), None)
    # Settled: the close cue's Squeeze (if it came) is over and the object at rest.
    spin_until(ros_node, lambda: any(m.state_name == "Hold" and m.time_in_state >= HOLD_SETTLED
                                     for m in states.msgs), 40,
               "the lateral grasp's settled Hold", graph.procs,
               detail=lambda: f"states {[m.state_name for m in states.msgs][-5:]}")
    return cmds, states


def proc_of(graph, name):
    return next(p for p in graph.procs if p.name == name and p.alive())


@pytest.mark.slow
def test_hand_sim_killed_and_restarted_during_hold_never_raises_the_torque(
        graph, ros_node, held_graph, request):
    cmds, states = held_graph
    request.node.user_properties.append(("tried", "SIGKILL hand_sim in Hold, restart"))
    t_hold = time.monotonic()
    spin_until(ros_node, lambda: time.monotonic() > t_hold + 0.5, 2, "0.5 s of Hold")
    held = max(thumb(m) for m in cmds.msgs[-20:])
    sim = proc_of(graph, "hand_sim")
    os.killpg(sim.popen.pid, signal.SIGKILL)
    sim.wait_exit(10)
    t_kill = time.monotonic()
    spin_until(ros_node, lambda: time.monotonic() > t_kill + 2.0, 3, "2 s without the hand")
    start_node(graph, "hand_sim", log_name="hand_sim_restarted.log")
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
    spin_until(ros_node, lambda: any(m.state_name == "Extend" for m, t in
                                     zip(states.msgs, states.times) if t > t_restart), 60,
               "the open cue after the restart", running,
               detail=lambda: f"states {[m.state_name for m in states.msgs][-5:]}")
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


@pytest.mark.slow
@pytest.mark.parametrize("node", [
    "emg_features", "emg_classifier", "emg_source",
    "grasp_controller"])
def test_a_pipeline_node_killed_during_hold_keeps_the_object_held(
        graph, ros_node, held_graph, request, node):
    from geometry_msgs.msg import PoseStamped
    from myo_hand.msg import UserIntent
    cmds, states = held_graph
    poses = Collector(ros_node, PoseStamped, "/object/pose")
    cues = Collector(ros_node, UserIntent, "/emg/intent",
                     QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    t_hold = time.monotonic()
    spin_until(ros_node, lambda: len(object_at(poses, t_hold)) > 10, 5, "object poses")
    victim = proc_of(graph, node)
    os.killpg(victim.popen.pid, signal.SIGKILL)
    victim.wait_exit(10)
    request.node.user_properties.append(("tried", f"SIGKILL {node} in Hold, restart"))
    t_kill = time.monotonic()
    spin_until(ros_node, lambda: time.monotonic() > t_kill + 2.0, 3, "2 s without it")
    n_before = len(cmds.msgs)          # what the victim sent before it died is in by now
    # The grip the controller last commanded (a slip may have raised it up to its death).
    held = max(thumb(m) for m in cmds.msgs[n_before - 20:n_before])
    args = ["-p", "use_sim_time:=true"] if node in ("grasp_controller", "emg_source") else []
    if node == "emg_source":
        args += ["-p", "intent_source:=topic"]      # at rest: the user does nothing new
    start_node(graph, node, *args, log_name=f"{node}_restarted.log")
    running = [p for p in graph.procs if p is not victim]
    alive = [p for p in running if p.name != "emg_source"]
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
    path = object_at(poses, t_hold)
    drift = max(abs(a - b) for p in path for a, b in zip(p, path[0]))
    assert drift < 0.002, drift
    if node == "emg_source":
        return                         # restarted at rest: it sends no open cue
    # The graph obeys the open cue as it did before the fault.

    def opening():
        return [m for m in states.msgs if m.state_name == "Opening"]

    def open_cues():
        return [stamp_sec(m.header) for m in cues.msgs if m.intent == "hand_open"]

    spin_until(ros_node, lambda: opening() and open_cues(), 60, "Opening on the open cue",
               alive, detail=lambda: f"states {[m.state_name for m in states.msgs][-5:]}")
    t_cue = min(open_cues())
    t_open = stamp_sec(opening()[0].header)
    assert t_cue < t_open < t_cue + OPEN_CUE_BOUND, (t_cue, t_open)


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
    # Started again at once, to a new bag: the streams' publishers keep their last 200
    # messages (5 s) for it.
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
