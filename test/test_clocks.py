"""Nodes started on different clocks (simulated time against wall time) are said, not
silently mixed: the figures tool names the topics it cannot align, hand_sim says once
that its commands come on another clock, and the README's commands set use_sim_time."""
import re
import time

import pytest
from rclpy.serialization import serialize_message

from emg_hand_sim.forearm.recording import BagWriter
from emg_hand_sim.common.stamps import sec_to_stamp
from emg_hand_sim.system.figures import clock_mismatches
from harness import ROOT, share, spin_until, wait_linked


def write_bag(path, stamps: dict):
    """A bag with one message per topic, each stamped as ``stamps`` says [s]."""
    from myo_hand.msg import ControllerState, SensingVector
    from geometry_msgs.msg import PoseStamped
    types = {"/grasp_controller/state": (ControllerState, "myo_hand/msg/ControllerState"),
             "/sensing_vector": (SensingVector, "myo_hand/msg/SensingVector"),
             "/object/pose": (PoseStamped, "geometry_msgs/msg/PoseStamped")}
    with BagWriter(path) as w:
        for topic, t in stamps.items():
            cls, name = types[topic]
            msg = cls()
            msg.header.stamp = sec_to_stamp(t, type(msg.header.stamp))
            w.add_topic(topic, name)
            w.write(topic, 1, serialize_message(msg))


def test_the_figures_tool_names_the_topics_on_another_clock(tmp_path):
    write_bag(tmp_path / "mixed", {"/grasp_controller/state": 1.7e9,
                                   "/sensing_vector": 1.7e9 + 0.1, "/object/pose": 12.0})
    assert clock_mismatches(tmp_path / "mixed") == ["/object/pose"]
    write_bag(tmp_path / "one", {"/grasp_controller/state": 5.0, "/sensing_vector": 5.1,
                                 "/object/pose": 5.0})
    assert clock_mismatches(tmp_path / "one") == []


@pytest.mark.faults
def test_hand_sim_says_once_that_its_commands_come_on_another_clock(graph, ros_node):
    from myo_hand.msg import ActuatorCommand
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    pub = ros_node.create_publisher(ActuatorCommand, "/hand/actuator_command",
                                    QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    sim = graph.start("hand_sim", params_files=[share("config", "hand_sim.yaml")])
    wait_linked(ros_node, sim, {"/hand/actuator_command": 1}, procs=[sim])
    for _ in range(20):                         # stamped with wall time: another clock
        msg = ActuatorCommand(actuator_names=["thumb"], actuator_torque=[0.0])
        msg.header.stamp = ros_node.get_clock().now().to_msg()
        pub.publish(msg)
        time.sleep(0.02)
    spin_until(ros_node, lambda: "use_sim_time" in sim.output(), 10, "the warning", [sim])
    time.sleep(0.5)
    assert sim.output().count("on another clock") == 1, sim.output()


def test_the_readmes_commands_start_the_graph_on_one_clock():
    text = (ROOT / "README.md").read_text()
    block = text.split("## Running it", 1)[1].split("```sh", 1)[1].split("```", 1)[0]
    assert "hand_sim" in block and "use_sim_time:=true" in block
    for node in ("emg_classifier", "grasp_controller", "emg_source"):
        assert re.search(rf"\b{node}\b", block), node
