"""Node ``grasp_controller``: the paper's Fig. 3 state machine between the sensing vector
and the hand (core: grasp_controller.controller).

Subscribes to ``sensing_vector`` (myo_hand/SensingVector), ``joint_states``
(sensor_msgs/JointState), ``hand/contacts`` (myo_hand/Contacts), ``object/pose`` and
``hand/base_pose`` (geometry_msgs/PoseStamped: the object's speed is judged against the
forearm, each object pose paired with the forearm's of the same stamp; core:
grasp_controller.feedback); publishes ``hand/actuator_command`` (myo_hand/ActuatorCommand)
at ``rate`` and at once on every accepted sensing vector, and ``grasp_controller/state``
(myo_hand/ControllerState) on every change and at ``state_rate``. Runs on the node's clock
(simulated time with ``use_sim_time``).
Invalid input (unknown grasp, H out of [-1, 1], NaN, joint states whose sizes, names or
values are wrong, contact forces outside [0, 1000] N, object poses with NaN) is rejected
with a rate-limited warning and changes nothing; a rejected joint state does not count as
hearing from the hand. A sensing vector whose EMG window ended more than ``stale_after``
before it arrives (a stalled node's backlog; emg_hand_sim.common.freshness) is not acted
on: the controller holds as it does without input, says so (rate-limited) and sets
``input_stale`` in its state until a fresh one comes.
Its grip survives a restart of its process: it saves what it holds to ``resume_file`` and a
new controller resumes from it (grasp_controller.resume); while the hand has not yet
confirmed a resumed Hold, it commands nothing (the hand keeps its last command).
"""
from __future__ import annotations

import math
import os
import time
from itertools import chain

from geometry_msgs.msg import PoseStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState

from emg_hand_sim.arm.base_follower import pose_fault
from emg_hand_sim.common import qos
from emg_hand_sim.common.clock import ClockWatch
from emg_hand_sim.common.freshness import STALE_AFTER, Freshness
from emg_hand_sim.common.declare import declare_validated
from emg_hand_sim.common.links import linked_subscription
from emg_hand_sim.common.ratelimit import warner
from emg_hand_sim.common.startup import main_for
from emg_hand_sim.common.params import Param, ParameterError
from emg_hand_sim.common.paths import config_path, output_path
from emg_hand_sim.common.stamps import header_sec
from emg_hand_sim.hand.model import DIGITS, HandModel
from grasp_controller.controller import ControllerParams, GraspController, Inputs
from grasp_controller.feedback import (
    ForearmFrame, ObjectSpeed, contacts_fault, digit_object_forces, joint_state_fault)
from grasp_controller.grasps import GraspLibraryError, load_grasps
from grasp_controller.inputs import InputWatch, sensing_fault
from grasp_controller.resume import GripKeeper, ResumeFileError, default_path
from grasp_controller.state_machine import State
from myo_hand.msg import ActuatorCommand, Contacts, ControllerState, SensingVector

_P = ControllerParams()

PARAMS = [
    Param("grasp_file", "", "", "grasp library (relative: the package's config/); empty: "
          "config/grasps.yaml"),
    Param("rate", 100.0, "Hz", "actuator command rate", low=1.0, high=1000.0),
    Param("state_rate", 2.0, "Hz", "controller state also published at this rate", low=0.1,
          high=100.0),
    Param("threshold", _P.threshold, "1", "|H| below which there is no signal", low=0.0,
          high=0.9),
    Param("closing_speed", _P.closing_speed, "rad/s", "summed flexion speed of a closing "
          "digit", low=0.01, high=20.0),
    Param("closing_gain", _P.closing_gain, "N m/rad", "integral gain of the closing speed loop",
          low=0.0, high=100.0),
    Param("max_torque", _P.max_torque, "N m", "actuator torque never exceeded", low=0.001,
          high=5.0),
    Param("flexed_torque", _P.flexed_torque, "N m", "torque of digits held flexed in a "
          "preshape (at most max_torque)", low=0.0, high=5.0),
    Param("flexing_rate", _P.flexing_rate, "N m/s", "how fast the torque of digits held "
          "flexed rises to flexed_torque", low=0.001, high=100.0),
    Param("preshape_speed", _P.preshape_speed, "rad/s", "speed of the preshape joints",
          low=0.01, high=20.0),
    Param("contact_force", _P.contact_force, "N", "contact force above which a digit touches",
          low=0.0, high=100.0),
    Param("slip_speed", _P.slip_speed, "m/s", "object speed taken as slip while holding",
          low=0.0, high=10.0),
    Param("slip_gain", _P.slip_gain, "N m/s", "hold torque increase rate while slipping",
          low=0.0, high=10.0),
    Param("max_wrist_speed", _P.max_wrist_speed, "rad/s", "wrist speed at |signal| = 1",
          low=0.0, high=10.0),
    Param("stale_after", STALE_AFTER, "s", "a sensing vector whose EMG window ended longer "
          "ago than this is not acted on (a stalled node's backlog)", low=0.01, high=10.0),
    Param("input_timeout", _P.input_timeout, "s", "no sensing vector this long: no new "
          "motion, grip kept", low=0.01, high=60.0),
    Param("state_timeout", _P.state_timeout, "s", "no joint state from the hand this long: "
          "closing torques held, no contact decided, wrist stopped", low=0.01, high=60.0),
    Param("clock_timeout", 0.5, "s", "the node's clock still this long (steady time): said, "
          "and the hand's state reported stale", low=0.05, high=60.0),
    Param("resume_file", "", "", "where the grip is saved for a restarted controller "
          "(relative: inside the working folder; never a file it did not write); empty: "
          "$ROS_HOME/myo_hand/<node>.domain<ROS_DOMAIN_ID>.resume.json"),
    Param("resume_timeout", 30.0, "s", "a saved grip older than this (wall clock) is not "
          "resumed; 0: never saved nor resumed", low=0.0, high=3600.0),
]

CLOCK_WATCH_PERIOD = 0.1      # [s] of steady time


class GraspControllerNode(Node):
    def __init__(self):
        super().__init__("grasp_controller")
        params = declare_validated(self, PARAMS)
        self.hand_model = HandModel()
        path = config_path(params["grasp_file"], "grasps.yaml")
        try:
            grasps = load_grasps(path, self.hand_model, params["max_torque"])
        except GraspLibraryError as exc:
            raise ParameterError(f"parameter 'grasp_file': {exc}") from exc
        control = ControllerParams(**{k: params[k] for k in ControllerParams.__dataclass_fields__
                                      if k in params})
        self.ctrl = GraspController(grasps, control)
        self.warn = warner(self)
        self.latest = None
        self.freshness = Freshness(params["stale_after"])
        self.sensing_time = None
        self.state_time = None
        self.joint_pos, self.joint_vel = {}, {}
        self.digit_force = {}
        self.object_speed = None
        self.speed = ObjectSpeed()
        self.forearm_frame = ForearmFrame()
        self.cmd_pub = self.create_publisher(ActuatorCommand, "hand/actuator_command",
                                             qos.CONTROL)
        self.state_pub = self.create_publisher(ControllerState, "grasp_controller/state",
                                               qos.CONTROL)
        linked_subscription(self, SensingVector, "sensing_vector", self.on_sensing,
                            qos.STREAM_IN, silent_after=qos.STREAM_SILENCE)
        linked_subscription(self, JointState, "joint_states", self.on_joints, qos.LATEST)
        linked_subscription(self, Contacts, "hand/contacts", self.on_contacts, qos.LATEST)
        linked_subscription(self, PoseStamped, "object/pose", self.on_pose, qos.LATEST)
        linked_subscription(self, PoseStamped, "hand/base_pose", self.on_forearm, qos.LATEST)
        self.timer = self.create_timer(1.0 / params["rate"], self.on_timer)
        self.state_timer = self.create_timer(1.0 / params["state_rate"], self.on_state_timer)
        # A watchdog on the steady clock: the timers above stop with simulated time.
        self.clock_watch = ClockWatch(params["clock_timeout"])
        self.watchdog = self.create_timer(CLOCK_WATCH_PERIOD, self.on_watchdog,
                                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._restarts_said = 0
        self.last_cmd = None
        self.watch = InputWatch(control)
        resume_path = output_path(params["resume_file"], "resume_file") \
            if params["resume_file"] else \
            default_path(self.get_fully_qualified_name(), os.environ.get("ROS_DOMAIN_ID", ""))
        try:
            self.grip = GripKeeper(resume_path, params["resume_timeout"])
        except ResumeFileError as exc:
            raise ParameterError(f"parameter 'resume_file': {exc}") from None
        self.get_logger().info(f"grasps {', '.join(grasps)} from {path}")

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_sensing(self, msg: SensingVector) -> None:
        fault = sensing_fault((msg.hand, msg.wrist_rotation, msg.wrist_flexion), msg.grasp,
                              self.ctrl.grasps)
        if fault is not None:
            self.warn.warn(*fault)
            return
        if not self._fresh(msg):
            return
        self.latest = msg
        self.sensing_time = self.now()
        # React at once, not at the next tick: a new sensing vector reaches the actuators
        # after its own processing only (the timer keeps the commands going in between).
        self.on_timer()

    def _fresh(self, msg: SensingVector) -> bool:
        """Whether the sensing vector's EMG is recent enough to act on; said when not
        (rate-limited; a vector on another clock once)."""
        fresh = self.freshness.take(header_sec(msg.header), self.now(), "sensing vector",
                                    self.warn.warn)
        if self.freshness.changed:
            self.publish_state()
        return fresh

    def on_joints(self, msg: JointState) -> None:
        if len(msg.position) != len(msg.name):
            self.warn.warn("js", "rejected joint state: positions do not match names")
            return
        if not all(math.isfinite(v) for v in chain(msg.position, msg.velocity)):
            self.warn.warn("js-nan", "rejected joint state: NaN or infinite value")
            return
        fault = joint_state_fault(self.hand_model, msg.name, msg.position)
        if fault is not None:
            self.warn.warn("js-range", f"rejected joint state: {fault}")
            return
        self.joint_pos = dict(zip(msg.name, msg.position))
        if len(msg.velocity) == len(msg.name):
            self.joint_vel = dict(zip(msg.name, msg.velocity))
        self.state_time = self.now()

    def on_contacts(self, msg: Contacts) -> None:
        fault = contacts_fault([c.normal_force for c in msg.contacts])
        if fault is not None:
            self.warn.warn("contacts", f"rejected contacts: {fault}")
            return
        self.digit_force = digit_object_forces(
            self.hand_model, ((c.body_a, c.body_b, c.normal_force) for c in msg.contacts))

    def on_pose(self, msg: PoseStamped) -> None:
        p = msg.pose.position
        t, position = header_sec(msg.header), (p.x, p.y, p.z)
        if not (math.isfinite(t) and all(math.isfinite(x) for x in position)):
            self.warn.warn("pose", "rejected object pose: NaN or infinite position")
            return
        self._object_speed(self.forearm_frame.object(t, position))

    def on_forearm(self, msg: PoseStamped) -> None:
        p, o = msg.pose.position, msg.pose.orientation
        t, position, orientation = header_sec(msg.header), (p.x, p.y, p.z), (o.x, o.y, o.z, o.w)
        fault = pose_fault(position, orientation)
        if fault is None and not math.isfinite(t):
            fault = "finite", "NaN or infinite stamp"
        if fault is not None:
            self.warn.warn(f"forearm {fault[0]}", f"rejected forearm pose: {fault[1]}")
            return
        if not self.forearm_frame.seen_forearm:
            self.speed = ObjectSpeed()      # from now on against the forearm: anew
        self._object_speed(self.forearm_frame.forearm(t, position, orientation))

    def _object_speed(self, paired) -> None:
        """The object's speed against the forearm, from a paired position (or None)."""
        if paired is not None:
            self.object_speed = self.speed.update(*paired)

    def on_timer(self) -> None:
        t = self.now()
        if t <= 0.0:
            return          # simulated time before the first /clock: nothing to act on
        if self.grip.to_resume:
            self._say(self.grip.resume(self.ctrl, t, time.time()))
        cmd = self.ctrl.update(Inputs.of(t, self.latest, self.sensing_time, self.state_time,
                                         self.joint_pos, self.joint_vel, self.digit_force,
                                         self.object_speed))
        if self.ctrl.clock_restarts != self._restarts_said:
            self._restarts_said = self.ctrl.clock_restarts
            self.get_logger().warning(
                f"the clock went back to {t:.3f} s (its source restarted): the controller "
                f"restarts in Neutral without torque; input and the hand's state count once "
                f"they come again")
        self._say_changes(cmd)
        self.last_cmd = cmd
        self._say_resume()
        if self.ctrl.resume_status != "pending":
            self._publish_command(cmd)
        if cmd.changed:
            self.get_logger().info(f"{State(self.ctrl.sm.previous).title} -> "
                                   f"{cmd.state.title} (grasp {self.ctrl.sm.grasp or '-'})")
            self.on_state_timer()

    def _publish_command(self, cmd) -> None:
        out = ActuatorCommand()
        out.header.stamp = self.get_clock().now().to_msg()
        out.actuator_names = list(DIGITS)
        out.actuator_torque = [float(cmd.actuator_torque[d]) for d in DIGITS]
        out.joint_names = [j[0] for j in cmd.joints]
        out.joint_modes = [ActuatorCommand.MODE_POSITION if j[1] == "position"
                           else ActuatorCommand.MODE_VELOCITY for j in cmd.joints]
        out.joint_positions = [float(j[2]) for j in cmd.joints]
        out.joint_velocities = [float(j[3]) for j in cmd.joints]
        self.cmd_pub.publish(out)

    def _say(self, said) -> None:
        """Log a (warning, line) pair of the core's, if there is a line."""
        if said is not None and said[1]:
            warning, line = said
            (self.get_logger().warning if warning else self.get_logger().info)(line)

    def _say_resume(self) -> None:
        """Say what became of a resumed Hold, its state published with each change."""
        said = self.grip.status_line(self.ctrl.resume_status, self.ctrl.params.loss_time)
        if said is not None:
            self.publish_state()
            self._say(said)

    def on_watchdog(self) -> None:
        """Say when the node's clock has stopped (simulated time whose source is gone) and
        when it runs again; while it is stopped, the controller's state says the hand's
        state is stale."""
        change = self.clock_watch.update(self.now(), time.monotonic())
        if change == "stopped":
            self.warn.warn("clock", f"no time has passed on the node's clock for "
                           f"{self.clock_watch.timeout:g} s: the controller waits with it")
            self.publish_state()
        elif change == "running":
            self.get_logger().info("the node's clock runs again")

    def _say_changes(self, cmd) -> None:
        """Say when the sensing vectors or the hand's joint states stop coming (once they
        have come: rate-limited, in case they come and go), and when they come back after
        that was said (grasp_controller.inputs.InputWatch)."""
        for key, edge, line in self.watch.changes(
                {"input": cmd.timed_out, "state": cmd.state_stale},
                {"input": self.sensing_time is not None, "state": self.state_time is not None}):
            if edge == "back":
                self.get_logger().info(line)
            elif self.warn.warn(key, line):
                self.watch.said_lost(key)

    def on_state_timer(self) -> None:
        """The state at ``state_rate`` and on every change, and the grip saved with it."""
        self.publish_state()
        self._save_grip()

    def publish_state(self) -> None:
        cmd = self.last_cmd
        m = ControllerState()
        m.header.stamp = self.get_clock().now().to_msg()
        sm = self.ctrl.sm
        m.state = int(sm.state)
        m.state_name = State(sm.state).title
        m.previous_state = int(sm.previous)
        m.grasp = sm.grasp
        m.time_in_state = max(0.0, self.now() - sm.entered_at)
        m.hand_input = float(self.ctrl.hand_input)
        m.actuator_names = list(DIGITS)
        m.actuator_torque = [float(self.ctrl.torque[d]) for d in DIGITS]
        m.digits_in_contact = cmd.in_contact if cmd else []
        m.input_timed_out = bool(cmd.timed_out) if cmd else True
        m.input_stale = self.freshness.stale
        m.hand_state_stale = bool(cmd.state_stale) if cmd and not self.clock_watch.stopped \
            else True
        self.state_pub.publish(m)

    def _save_grip(self) -> None:
        """Save what the controller holds for a successor (grasp_controller.resume)."""
        fault = self.grip.save(self.ctrl, self.now(), time.time())
        if fault is not None:
            self.warn.warn("resume", fault)


def main() -> None:
    main_for(GraspControllerNode)


if __name__ == "__main__":
    main()
