"""Node ``hand_sim``: the biomechanical hand on PyBullet (core: emg_hand_sim.simulator.simulation).

Steps the physics at ``physics_rate``; applies ``hand/actuator_command`` through the
digits' bond graphs (flexion actuators) and the servos (preshape and wrist joints);
publishes ``joint_states`` (sensor_msgs/JointState, every joint: position [rad],
velocity [rad/s], effort [N m]), ``hand/contacts`` (myo_hand/Contacts) and
``object/pose`` and ``hand/base_pose`` (geometry_msgs/PoseStamped, the object and the
forearm in the world frame) at ``publish_rate``, and ``/clock`` (simulated time) at
``clock_rate``, so that the other nodes can run on simulated time (``use_sim_time``). The
forearm follows the poses of ``arm/base_pose`` (the arm carrying the hand, a stream of
stamped poses such as ``task_player`` publishes; core: emg_hand_sim.arm.base_follower),
and stays mounted until one comes. ``real_time_factor``
1 follows the wall clock, 0 runs as fast as it can. A non-finite or exploding state is
caught: the node says so, resets to the initial pose and keeps serving.
"""
from __future__ import annotations

import time

from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from emg_hand_sim.arm.base_follower import BaseFollower, pose_fault
from emg_hand_sim.common import qos
from emg_hand_sim.common.freshness import on_another_clock
from emg_hand_sim.common.declare import declare_validated
from emg_hand_sim.common.links import linked_subscription
from emg_hand_sim.common.messages import world_pose
from emg_hand_sim.common.ratelimit import warner
from emg_hand_sim.common.startup import main_for
from emg_hand_sim.common.params import Param, ParameterError
from emg_hand_sim.common.paths import output_path
from emg_hand_sim.common.stamps import header_sec, sec_to_stamp
from emg_hand_sim.simulator.commands import JOINT_MODES, CommandLimits, command_fault
from emg_hand_sim.simulator.pacing import WAKE_PERIOD, Pacing
from emg_hand_sim.simulator.contact import ContactParameters
from emg_hand_sim.simulator.sim_config import CONTACT_MODELS, CONTACT_NORMALS, SimConfig
from emg_hand_sim.simulator.simulation import HandSimulation, ObjectSpec
from myo_hand.msg import ActuatorCommand, Contact, Contacts

_O = ObjectSpec()
_C = ContactParameters()
_S = SimConfig()
_L = CommandLimits()

PARAMS = [
    Param("physics_rate", _S.physics_rate, "Hz", "physics steps per simulated second", low=100.0,
          high=20000.0),
    Param("publish_rate", 100.0, "Hz", "joint states, contacts and object pose", low=1.0,
          high=1000.0),
    Param("real_time_factor", 1.0, "1", "simulated seconds per wall second (0: as fast as "
          "possible)", low=0.0, high=100.0),
    Param("contact_model", "ellipsoid", "", "the paper's contact model or Bullet's own",
          choices=CONTACT_MODELS),
    Param("contact_normal", "solved", "", "the paper's contact model's normal forces: "
          "each over its pair's own effective mass, or all solved together with the joints' "
          "step (a static load at F / k)", choices=CONTACT_NORMALS),
    Param("object_shape", _O.shape, "", "test object", choices=("box", "sphere", "none")),
    Param("object_size", list(_O.size), "m", "box half extents (x, y, z) or [radius]",
          low=0.001, high=0.2, min_len=1, max_len=3),
    Param("object_mass", _O.mass, "kg", "object mass (0: fixed in place)", low=0.0, high=5.0),
    Param("object_position", list(_O.position), "m", "object's initial centre (world)",
          low=-1.0, high=1.0, min_len=3, max_len=3),
    Param("hand_length", _S.hand_length, "m", "hand length (Table I scaling)", low=0.1, high=0.3),
    Param("hand_breadth", _S.hand_breadth, "m", "hand breadth (Table I scaling)", low=0.05,
          high=0.15),
    Param("contact_stiffness", _C.stiffness, "N/m", "viscoelastic contact spring k",
          low=1.0, high=1e6),
    Param("contact_damping", _C.damping, "N s/m", "viscoelastic contact damper c",
          low=0.0, high=1e4),
    Param("friction", _C.friction, "1", "Coulomb friction coefficient", low=0.0, high=3.0),
    Param("gravity", _S.gravity, "m/s^2", "gravity (along -z)", low=0.0, high=100.0),
    Param("publish_clock", True, "", "publish /clock (simulated time)"),
    Param("clock_rate", 200.0, "Hz", "/clock messages per simulated second (at most "
          "physics_rate)", low=1.0, high=100000.0),
    Param("urdf_dir", "", "", "also write the hand's URDF here (for RViz / Foxglove; "
          "relative: inside the working folder)"),
    Param("max_actuator_torque", _L.max_actuator_torque, "N m", "commanded actuator torques "
          "beyond [0, this] are rejected", low=0.001, high=100.0),
    Param("max_joint_speed", _L.max_joint_speed, "rad/s", "commanded joint speeds beyond this "
          "are rejected", low=0.01, high=95.0),
    Param("base_follow_frequency", 2.0, "Hz", "the forearm follows arm/base_pose as a "
          "critically damped system of this natural frequency", low=0.1, high=50.0),
]

MODE_NAMES = dict(zip((ActuatorCommand.MODE_POSITION, ActuatorCommand.MODE_VELOCITY),
                      JOINT_MODES))


class HandSimNode(Node):
    def __init__(self):
        super().__init__("hand_sim")
        params = declare_validated(self, PARAMS)
        self.params = params
        shape = params["object_shape"]
        if shape == "box" and len(params["object_size"]) != 3:
            raise ParameterError("parameter 'object_size' needs 3 half extents for a box")
        obj = None if shape == "none" else ObjectSpec(
            shape, tuple(params["object_size"]), params["object_mass"],
            tuple(params["object_position"]))
        contact = ContactParameters(params["contact_stiffness"], params["contact_damping"],
                                    params["friction"], _C.slip_velocity)
        cfg = SimConfig(physics_rate=params["physics_rate"], contact_model=params["contact_model"],
                        contact_normal=params["contact_normal"], contact=contact,
                        gravity=params["gravity"],
                        hand_length=params["hand_length"], hand_breadth=params["hand_breadth"])
        urdf_dir = output_path(params["urdf_dir"], "urdf_dir") if params["urdf_dir"] else None
        try:
            self.sim = HandSimulation(cfg, obj, urdf_dir=urdf_dir)
        except OSError as exc:
            raise ParameterError(f"parameter 'urdf_dir' = '{urdf_dir}': cannot write the "
                                 f"URDF: {exc.strerror or exc}") from None
        self.limits = CommandLimits(params["max_actuator_torque"], params["max_joint_speed"])
        self.joint_ranges = {j: (self.sim.model.joint(j).lower, self.sim.model.joint(j).upper)
                             for j in self.sim.driven}
        self.warn = warner(self)
        self.js_pub = self.create_publisher(JointState, "joint_states", qos.CONTROL)
        self.contact_pub = self.create_publisher(Contacts, "hand/contacts", qos.CONTROL)
        self.pose_pub = self.create_publisher(PoseStamped, "object/pose", qos.CONTROL)
        self.base_pub = self.create_publisher(PoseStamped, "hand/base_pose", qos.CONTROL)
        self.follower = None           # until the first pose of the arm
        self.base_sub = linked_subscription(self, PoseStamped, "arm/base_pose",
                                            self.on_base_pose, qos.LATEST)
        self.clock_pub = (self.create_publisher(Clock, "/clock", qos.CLOCK)
                          if params["publish_clock"] else None)
        self._clock_msg = Clock()
        self._other_clock_said = False
        self.rejected = 0              # actuator commands, in all
        self.sub = linked_subscription(self, ActuatorCommand, "hand/actuator_command",
                                       self.on_command, qos.LATEST)
        rate = params["physics_rate"]
        self.pacing = Pacing(params["real_time_factor"], self.sim.dt,
                             max(1, int(round(rate / params["publish_rate"]))),
                             max(1, int(round(rate / params["clock_rate"]))))
        self.timer = self.create_timer(WAKE_PERIOD, self.on_timer)
        self.get_logger().info(
            f"hand: {len(self.sim.joint_names)} joints ({len(self.sim.model.hand_joints)} of the "
            f"hand + wrist), contact model '{params['contact_model']}', object {shape}, physics "
            f"{params['physics_rate']:g} Hz, real-time factor {params['real_time_factor']:g}; "
            f"URDF {self.sim.urdf}")

    def on_command(self, msg: ActuatorCommand) -> None:
        modes = [MODE_NAMES.get(m, "") for m in msg.joint_modes]
        fault = command_fault(self.sim.actuator_torque, self.joint_ranges, self.limits,
                              msg.actuator_names, msg.actuator_torque, msg.joint_names, modes,
                              msg.joint_positions, msg.joint_velocities)
        if fault is not None:
            self.rejected += 1
            self.warn.warn(fault[0], f"rejected actuator command: {fault[1]}")
            return
        self._say_other_clock(header_sec(msg.header))
        for a, t in zip(msg.actuator_names, msg.actuator_torque):
            self.sim.set_actuator_torque(a, t)
        for j, m, q, w in zip(msg.joint_names, msg.joint_modes, msg.joint_positions,
                              msg.joint_velocities):
            self.sim.set_joint_target(j, MODE_NAMES[m], q, w)

    def on_base_pose(self, msg: PoseStamped) -> None:
        p, o = msg.pose.position, msg.pose.orientation
        position, orientation = (p.x, p.y, p.z), (o.x, o.y, o.z, o.w)
        fault = pose_fault(position, orientation)
        if fault is None and msg.header.frame_id not in ("", "world"):
            fault = "frame", f"frame '{msg.header.frame_id}', not the world's"
        if fault is None and self.sim.bullet_contact:
            fault = "bullet", "the forearm moves under the paper's contact model only"
        if fault is not None:
            self.warn.warn(f"base {fault[0]}", f"rejected base pose: {fault[1]}")
            return
        if self.follower is None:
            self.follower = BaseFollower(self.sim.base_pose(),
                                         self.params["base_follow_frequency"])
        self.follower.command(position, orientation, header_sec(msg.header) or None)

    def _say_other_clock(self, stamp: float) -> None:
        """Say once, at WARN, that the commands are stamped on another clock than the
        simulated time this node publishes (a controller started without use_sim_time);
        they are carried out all the same."""
        if not self._other_clock_said and self.clock_pub is not None \
                and on_another_clock(stamp, self.sim.time):
            self._other_clock_said = True
            self.get_logger().warning(
                f"actuator commands stamped {stamp - self.sim.time:+.0f} s from the simulated "
                f"time this node publishes on /clock: their sender is on another clock; "
                f"start it with use_sim_time:=true")

    def on_timer(self) -> None:
        for _ in range(self.pacing.steps_due(time.monotonic(), self.sim.time)):
            if self.follower is not None:
                self.sim.set_base(*self.follower.step(self.sim.dt))
            if not self.sim.step():
                self.warn.warn("reset", f"the simulation's state became non-finite or "
                               f"exploded ({self.sim.last_reset_reason}): reset to the "
                               f"initial pose")
            clock_due, state_due = self.pacing.count_step()
            if clock_due and self.clock_pub is not None:
                self._clock_msg.clock = sec_to_stamp(self.sim.time, type(self._clock_msg.clock))
                self.clock_pub.publish(self._clock_msg)
            if state_due:
                self.publish()

    def publish(self) -> None:
        stamp = sec_to_stamp(self.sim.time, JointState().header.stamp.__class__)
        pos, vel, eff = self.sim.joint_states()
        js = JointState()
        js.header.stamp = stamp
        js.name = self.sim.joint_names
        js.position, js.velocity, js.effort = pos.tolist(), vel.tolist(), eff.tolist()
        self.js_pub.publish(js)
        cs = Contacts()
        cs.header.stamp = stamp
        cs.header.frame_id = "world"
        for c in self.sim.contacts:
            m = Contact()
            m.body_a, m.body_b = c.body_a, c.body_b
            m.position_a.x, m.position_a.y, m.position_a.z = map(float, c.point_a)
            m.position_b.x, m.position_b.y, m.position_b.z = map(float, c.point_b)
            m.normal.x, m.normal.y, m.normal.z = map(float, c.normal)
            m.delta = float(c.delta)
            m.normal_force = float(c.normal_force)
            m.force.x, m.force.y, m.force.z = map(float, c.force)
            cs.contacts.append(m)
        self.contact_pub.publish(cs)
        opos, oquat = self.sim.object_pose()
        if opos is not None:
            self.pose_pub.publish(world_pose(stamp, opos, oquat))
        self.base_pub.publish(world_pose(stamp, *self.sim.base_pose()))

    def close(self) -> None:
        self.get_logger().info(f"rejected {self.rejected} actuator commands")
        self.sim.close()


def main() -> None:
    main_for(HandSimNode)


if __name__ == "__main__":
    main()
