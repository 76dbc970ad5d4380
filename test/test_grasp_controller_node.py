"""grasp_controller with hand_sim, from their installed executables: each grasp of the
library driven by a scripted sensing vector through Neutral, Closing and Hold on the test
object and back to open; and the loss of input with the object still held. And the
controller alone, the test playing the hand: no closing without the hand's joint states
(bad ones rejected), the closing torque held when they stop."""
import math
import time

import numpy as np
import pytest
import yaml
from rclpy.qos import QoSProfile, ReliabilityPolicy

from emg_hand_sim.common.discovery import linked
from emg_hand_sim.hand.model import HandModel
from emg_hand_sim.system.grip import grip_force_needed, gripped_fraction
from harness import ROOT, Collector, share, spin_until, wait_linked, wait_matched

GRASPS = list(yaml.safe_load((ROOT / "config" / "grasps.yaml").read_text()))
SIM = yaml.safe_load((ROOT / "config" / "hand_sim.yaml").read_text())["hand_sim"][
    "ros__parameters"]


#: [N] The digits' force that grips the test object (box or bar, of the same mass): what
#: carries its weight by friction on two sides.
GRIP_FORCE = grip_force_needed(SIM["object_mass"], SIM["friction"])


def gripped(contacts, t0, t1):
    """The share of the contacts messages received in [t0, t1] (monotonic time) that grip
    the object (emg_hand_sim.system.grip), and how many there were."""
    msgs = [[(c.body_a, c.body_b, c.normal_force) for c in m.contacts]
            for m, t in zip(contacts.msgs, contacts.times) if t0 <= t <= t1]
    return gripped_fraction(msgs, HandModel(), GRIP_FORCE), len(msgs)


def drive(ros_node, pub, plan, collectors_ok=lambda: True):
    """Publish the sensing vector of each (seconds, grasp, H) step at 20 Hz."""
    from myo_hand.msg import SensingVector
    import rclpy
    for seconds, grasp, hand in plan:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if grasp is not None:
                msg = SensingVector(grasp=grasp, hand=hand, decision="scripted",
                                    confidence=1.0)
                msg.header.stamp = ros_node.get_clock().now().to_msg()
                pub.publish(msg)
            t_next = time.monotonic() + 0.05
            while time.monotonic() < t_next:
                rclpy.spin_once(ros_node, timeout_sec=0.01)
            assert collectors_ok()


# The test object per grasp: the box on the palm of the main job (config/hand_sim.yaml),
# or, for the grasps that wrap the fingers around what they hold, a bar across the palm
# at the fingers' roots. Over the box their fingers curl past its top, and only the
# thumb, if it meets the box, holds it.
BAR = {"object_size": [0.012, 0.045, 0.012], "object_position": [0.075, 0.0, 0.024]}
OBJECT = {"power": BAR, "hook": BAR, "spherical": BAR}


def start_pair(graph, ros_node, grasp=""):
    from geometry_msgs.msg import PoseStamped
    from myo_hand.msg import Contacts, ControllerState, SensingVector
    states = Collector(ros_node, ControllerState, "/grasp_controller/state")
    poses = Collector(ros_node, PoseStamped, "/object/pose")
    contacts = Collector(ros_node, Contacts, "/hand/contacts")
    pub = ros_node.create_publisher(SensingVector, "/sensing_vector",
                                    QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    sim = graph.start("hand_sim", params_files=[share("config", "hand_sim.yaml")],
                      params=OBJECT.get(grasp, {}))
    ctl = graph.start("grasp_controller", params_files=[share("config", "grasp_controller.yaml")])
    wait_matched(ros_node, states.sub, procs=[sim, ctl])
    wait_matched(ros_node, poses.sub, procs=[sim, ctl])
    spin_until(ros_node, lambda: pub.get_subscription_count() >= 1, 20, "controller", [sim, ctl])
    # Each node hears the other, from its own side, before we start: the test's view of
    # the graph does not show that (hand_sim once took the first command 2.5 s after the
    # controller sent it, and the grasp closed from no preshape at a wound-up torque).
    wait_linked(ros_node, sim, linked("hand_sim"), procs=[sim, ctl])
    wait_linked(ros_node, ctl, linked("grasp_controller"), procs=[sim, ctl])
    return sim, ctl, states, poses, contacts, pub


def wait_for_hold(ros_node, pub, states, grasp, alive, limit=5.0):
    """Keep publishing 'no signal' until the controller holds, at most ``limit`` s: Closing
    lasts until the object stops the digits (about 1-1.5 s; longer in wall time when the
    simulator runs behind real time on a loaded machine)."""
    end = time.monotonic() + limit
    while time.monotonic() < end and states.msgs[-1].state_name != "Hold":
        drive(ros_node, pub, [(0.1, grasp, 0.0)], alive)


def xyz_at(poses, t0, t1):
    """The object's positions [m] received in [t0, t1] (monotonic time)."""
    return np.array([(p.pose.position.x, p.pose.position.y, p.pose.position.z)
                     for p, tt in zip(poses.msgs, poses.times) if t0 <= tt <= t1])


@pytest.mark.parametrize("grasp", GRASPS)
def test_grasp_closes_holds_and_opens(graph, ros_node, grasp):
    sim, ctl, states, poses, contacts, pub = start_pair(graph, ros_node, grasp)

    def alive():
        return sim.alive() and ctl.alive()

    drive(ros_node, pub, [(1.0, grasp, 0.0), (0.3, grasp, 0.6)], alive)
    wait_for_hold(ros_node, pub, states, grasp, alive)
    t_hold = time.monotonic()
    drive(ros_node, pub, [(1.0, grasp, 0.0)], alive)
    t_hold_end = time.monotonic()
    drive(ros_node, pub, [(0.3, grasp, -0.6), (0.8, grasp, 0.0)], alive)
    t_open = time.monotonic()
    names = [m.state_name for m in states.msgs]
    runs = [n for i, n in enumerate(names) if i == 0 or names[i - 1] != n]
    assert "Closing" in runs and "Hold" in runs, runs
    assert runs.index("Closing") < runs.index("Hold"), runs
    assert runs[-1] == "Neutral" and "Opening" in runs[runs.index("Hold"):], runs
    assert all(m.grasp == grasp for m in states.msgs if m.state_name in ("Closing", "Hold"))
    holds = [(m, t) for m, t in zip(states.msgs, states.times) if m.state_name == "Hold"]
    assert any(m.digits_in_contact for m, _ in holds)
    assert all(max(m.actuator_torque) <= 0.15 + 1e-9 for m in states.msgs)
    # Held: gripped from two sides over the Hold, and not moved; let go once open (the
    # object still lies on the palm then: a criterion a released object fails).
    share, n = gripped(contacts, t_hold, t_hold_end)
    assert n > 20 and share >= 0.9, (share, n)
    xyz = xyz_at(poses, t_hold, t_hold_end)
    assert np.linalg.norm(xyz - xyz[0], axis=1).max() < 0.02
    # The open hand's last 0.4 s, and on a slow machine as long as it takes for 10 of the
    # hand's contacts messages (in Neutral the hand stays open).
    spin_until(ros_node, lambda: sum(t >= t_open - 0.4 for t in contacts.times) > 10, 10,
               "contacts of the open hand", [sim, ctl])
    share, n = gripped(contacts, t_open - 0.4, time.monotonic())
    assert n > 10 and share == 0.0, (share, n)
    assert "reset" not in sim.output()


def test_loss_of_input_keeps_the_object_held(graph, ros_node):
    sim, ctl, states, poses, contacts, pub = start_pair(graph, ros_node, "power")

    def alive():
        return sim.alive() and ctl.alive()

    drive(ros_node, pub, [(1.0, "power", 0.0), (0.3, "power", 0.6)], alive)
    wait_for_hold(ros_node, pub, states, "power", alive)
    drive(ros_node, pub, [(0.5, "power", 0.0)], alive)
    assert states.msgs[-1].state_name == "Hold"
    t_lost = time.monotonic()
    drive(ros_node, pub, [(2.0, None, 0.0)], alive)          # nothing published for 2 s
    # The node's timeout is 0.5 s; its states reach the test up to a few 100 ms later on
    # a loaded machine (one said so 0.87 s after the last input).
    during = [(m, t) for m, t in zip(states.msgs, states.times) if t > t_lost + 1.0]
    assert during and all(m.state_name == "Hold" and m.input_timed_out for m, _ in during), [
        (m.state_name, m.input_timed_out, round(t - t_lost, 2)) for m, t in during]
    # The force does not rise while the input is missing (no squeeze, no slip increase).
    first = list(during[0][0].actuator_torque)
    assert all(list(m.actuator_torque) == first for m, _ in during)
    assert max(first) > 0
    share, n = gripped(contacts, t_lost, time.monotonic())     # not let go
    assert n > 50 and share >= 0.9, (share, n)
    xyz = xyz_at(poses, t_lost, time.monotonic())
    assert np.linalg.norm(xyz - xyz[0], axis=1).max() < 0.02
    # Input returns: an open signal opens.
    drive(ros_node, pub, [(0.3, "power", -0.6), (0.6, "power", 0.0)], alive)
    assert states.msgs[-1].state_name == "Neutral" and not states.msgs[-1].input_timed_out
    ctl.stop()
    out = ctl.output()
    # Each loss said once and its end once (on a loaded machine the test's own publishing
    # may pause past the timeout too: a loss of its own, said and ended the same way; and
    # the node may be stopped more than the timeout after the test's last input: a last
    # loss, said, that no input ends).
    lost = out.count("no sensing vector for 0.5 s")
    resumed = out.count("sensing vectors are back: resuming")
    unended = out.rfind("no sensing vector for 0.5 s") > out.rfind("sensing vectors are back")
    assert lost >= 1 and resumed >= 1 and resumed == lost - unended, out


@pytest.mark.faults
def test_no_closing_and_no_decisions_without_the_hands_joint_states(graph, ros_node):
    """The installed controller with the test as the hand: closing waits for the hand's
    joint states, and a hand that falls silent has its closing torque held."""
    import rclpy
    from myo_hand.msg import ActuatorCommand, ControllerState, SensingVector
    from sensor_msgs.msg import JointState

    from emg_hand_sim.hand.model import HandModel
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    states = Collector(ros_node, ControllerState, "/grasp_controller/state")
    cmds = Collector(ros_node, ActuatorCommand, "/hand/actuator_command")
    sv_pub = ros_node.create_publisher(SensingVector, "/sensing_vector", qos)
    js_pub = ros_node.create_publisher(JointState, "/joint_states", qos)
    ctl = graph.start("grasp_controller", params_files=[share("config", "grasp_controller.yaml")])
    wait_matched(ros_node, states.sub, procs=[ctl])
    wait_matched(ros_node, cmds.sub, procs=[ctl])
    wait_linked(ros_node, ctl, {"/sensing_vector": 1, "/joint_states": 1}, procs=[ctl])
    names = [j.name for j in HandModel().movable_joints]
    rest = [0.0] * len(names)

    def good_state():
        return JointState(name=names, position=rest, velocity=rest, effort=rest)

    bad_states = [JointState(name=names, position=rest[1:], velocity=rest, effort=rest),
                  JointState(name=names, position=[math.nan] + rest[1:], velocity=rest,
                             effort=rest),
                  JointState(name=names, position=[100.0] + rest[1:], velocity=rest,
                             effort=rest)]

    def run(seconds, hand, with_state, state=good_state):
        """Sensing vectors at 20 Hz; with_state: joint states (state()) at ~100 Hz."""
        end, next_sv = time.monotonic() + seconds, 0.0
        while time.monotonic() < end:
            if time.monotonic() >= next_sv:
                msg = SensingVector(grasp="lateral", hand=hand, decision="scripted",
                                    confidence=1.0)
                msg.header.stamp = ros_node.get_clock().now().to_msg()
                sv_pub.publish(msg)
                next_sv = time.monotonic() + 0.05
            if with_state:
                js_pub.publish(state())
            t_next = time.monotonic() + 0.01
            while time.monotonic() < t_next:
                rclpy.spin_once(ros_node, timeout_sec=0.002)
            assert ctl.alive(), ctl.output()

    def thumb(since):
        k = list(cmds.msgs[-1].actuator_names).index("thumb")
        return [m.actuator_torque[k] for m, t in zip(cmds.msgs, cmds.times) if t >= since]

    # Never heard the hand (only joint states it rejects: sizes that do not match, NaN, a
    # joint far outside its range): the close signal starts Closing, the thumb gets no
    # torque.
    run(0.5, 0.0, False)
    run(0.45, 0.6, True, state=lambda: bad_states[int(time.monotonic() * 100) % 3])
    run(0.7, 0.0, False)
    closing = [m for m in states.msgs if m.state_name == "Closing"]
    assert closing and all(m.hand_state_stale for m in closing)
    assert thumb(0.0) and max(thumb(0.0)) == 0.0
    # The hand is heard (at rest: nothing stops the thumb): its torque rises.
    t_heard = time.monotonic()
    run(1.0, 0.0, True)
    assert max(thumb(t_heard)) > 0.05
    assert not [m for m, t in zip(states.msgs, states.times)
                if t > t_heard + 0.3 and m.hand_state_stale]
    # The hand falls silent: after state_timeout (0.1 s) the torque is held.
    t_silent = time.monotonic()
    run(1.0, 0.0, False)
    held = thumb(t_silent + 0.4)
    assert held and len(set(held)) == 1 and held[0] > 0.05
    assert states.msgs[-1].state_name == "Closing" and states.msgs[-1].hand_state_stale
    run(0.3, 0.0, True)
    ctl.stop()
    out = ctl.output()
    assert out.count("no joint state from the hand for 0.1 s") == 1, out
    assert out.count("joint states from the hand are back") == 1, out
    assert "rejected joint state: positions do not match names" in out
    assert "rejected joint state: NaN or infinite value" in out
    assert "rejected joint state: wrist_rotation at 100 rad, outside its range" in out
