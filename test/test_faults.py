"""Faults of the graph's own nodes, injected for real into the main job's graph (installed
nodes as processes, simulated time): a node killed with SIGKILL during Hold and started
again. The hand must never close harder because a process restarted, and the graph must
resume and obey the user."""
import os
import signal
import time

import pytest
import yaml
from rclpy.qos import QoSProfile, ReliabilityPolicy

from emg_hand_sim.system.demo import start_node, start_pipeline, start_source
from harness import Collector, spin_until

pytestmark = pytest.mark.faults

# Select the lateral grasp, close it, hold for long enough to kill and restart a node,
# then open: the cue the restarted graph must obey.
SCENARIO = {"name": "fault", "loop": False, "steps": [
    {"intent": "rest", "level": 0.0, "duration": 1.0},
    {"intent": "select_lateral", "level": 0.6, "duration": 0.6},
    {"intent": "rest", "level": 0.0, "duration": 1.0},
    {"intent": "hand_close", "level": 0.6, "duration": 0.6},
    {"intent": "rest", "level": 0.0, "duration": 12.0},
    {"intent": "hand_open", "level": 0.6, "duration": 0.8},
    {"intent": "rest", "level": 0.0, "duration": 1.5}]}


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
    spin_until(ros_node, lambda: any(m.state_name == "Hold" for m in states.msgs), 40,
               "the lateral grasp's Hold", graph.procs,
               detail=lambda: f"states {[m.state_name for m in states.msgs][-5:]}")
    return cmds, states


def proc_of(graph, name):
    return next(p for p in graph.procs if p.name == name and p.alive())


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
                                     zip(states.msgs, states.times) if t > t_restart), 30,
               "the open cue after the restart", running,
               detail=lambda: f"states {[m.state_name for m in states.msgs][-5:]}")
    assert max(thumb(m) for m in after()) <= held + 1e-9
    assert not any(m.state_name in ("Closing", "Squeeze") for m, t in
                   zip(states.msgs, states.times) if t > t_restart)
    src = proc_of(graph, "emg_source")
    assert "the clock went back" in src.output()
    assert "raw EMG stream restarted" in proc_of(graph, "emg_features").output()
    assert "no time has passed on the node's clock" in ctl.output()


def object_at(poses, since):
    """The object's positions [m] received since ``since`` (monotonic time)."""
    return [(m.pose.position.x, m.pose.position.y, m.pose.position.z)
            for m, t in zip(poses.msgs, poses.times) if t > since]


@pytest.mark.slow
@pytest.mark.parametrize("node", [
    "emg_features", "emg_classifier", "emg_source",
    pytest.param("grasp_controller", marks=pytest.mark.xfail(
        strict=True, reason="a restarted controller starts in Neutral and releases the "
                            "object: it does not yet resume its predecessor's Hold"))])
def test_a_pipeline_node_killed_during_hold_keeps_the_object_held(
        graph, ros_node, held_graph, request, node):
    from geometry_msgs.msg import PoseStamped
    cmds, states = held_graph
    poses = Collector(ros_node, PoseStamped, "/object/pose")
    t_hold = time.monotonic()
    spin_until(ros_node, lambda: len(object_at(poses, t_hold)) > 10, 5, "object poses")
    held = max(thumb(m) for m in cmds.msgs[-20:])
    victim = proc_of(graph, node)
    os.killpg(victim.popen.pid, signal.SIGKILL)
    victim.wait_exit(10)
    request.node.user_properties.append(("tried", f"SIGKILL {node} in Hold, restart"))
    t_kill = time.monotonic()
    spin_until(ros_node, lambda: time.monotonic() > t_kill + 2.0, 3, "2 s without it")
    args = ["-p", "use_sim_time:=true"] if node in ("grasp_controller", "emg_source") else []
    if node == "emg_source":
        args += ["-p", "intent_source:=topic"]      # at rest: the user does nothing new
    start_node(graph, node, *args, log_name=f"{node}_restarted.log")
    t_restart = time.monotonic()
    running = [p for p in graph.procs if p is not victim]
    spin_until(ros_node, lambda: time.monotonic() > t_restart + 3.0, 5, "3 s after the restart",
               [p for p in running if p.name != "emg_source"])
    # Held through the outage and the restart: the grip never rose, the object stayed put.
    after = [m for m, t in zip(cmds.msgs, cmds.times) if t > t_kill]
    assert after and max(thumb(m) for m in after) <= held + 1e-9
    assert min(thumb(m) for m in after) > 0.5 * held, "the grip was let go"
    path = object_at(poses, t_hold)
    drift = max(abs(a - b) for p in path for a, b in zip(p, path[0]))
    assert drift < 0.002, drift
