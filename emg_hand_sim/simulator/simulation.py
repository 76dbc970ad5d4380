"""The simulated hand: the Table I multibody, bond-graph actuation and the paper's contact
model (or Bullet's own contact, for comparison); commands in, one physics step at a time,
state out. Pure Python: no rclpy.

What PyBullet does: it loads the hand's URDF (the chain the model reads once,
:mod:`~emg_hand_sim.simulator.chain`), it is the reference the multibody tests compare
the model's kinematics and dynamics against, it steps the object near the table (its
contact with the table is Bullet's), it runs Bullet's own contact mode, and it renders.
What the project's code does: it integrates the hand, and the object while it is clear of
the table, in its own step (:mod:`~emg_hand_sim.simulator.step`: the stages in order).
Bullet's world then holds no hand; the hand's multibody lives in a client of its own,
never stepped, where its chain is read and its pictures are taken.

Each physics step (default 1 kHz) runs one of three step paths behind one interface:
:class:`~emg_hand_sim.simulator.step.CompiledStep` (the default: the model's step as one
compiled call), :class:`~emg_hand_sim.simulator.reference_step.ReferenceStep` (the contact
model's numpy reference, ``contact_backend="numpy"``) or
:class:`~emg_hand_sim.simulator.bullet_step.BulletContactStep` (``contact_model="bullet"``:
Bullet integrates the hand and the object under the model's torques). Near the table
Bullet steps the object, with the contacts' force and torque on it.

A non-finite or exploding state resets the simulation to its initial pose
(:attr:`HandSimulation.last_reset_reason` says why).
"""
from __future__ import annotations

import tempfile
import numpy as np

from emg_hand_sim.hand.bond_graph import hand_bond_graphs
from emg_hand_sim.hand.model import DIGITS, HandModel
from emg_hand_sim.hand.urdf import write_urdf
from emg_hand_sim.simulator import contact_kernel as ck
from emg_hand_sim.simulator import scene
from emg_hand_sim.simulator.actuation import JointActuation
from emg_hand_sim.simulator.bullet_step import BulletContactStep
from emg_hand_sim.simulator.chain import chain_data, chain_of, set_base
from emg_hand_sim.simulator.contact_compiled import CompiledContacts
from emg_hand_sim.simulator.contact_model import (TABLE_NAME, ContactRecord, TrackedNormals,
                                                  contact_records, hand_contact_scene,
                                                  no_contacts)
from emg_hand_sim.simulator.geometry import dot3, lowest_point, quat_from_matrix
from emg_hand_sim.simulator.maths import quat_to_matrix
from emg_hand_sim.simulator.object_body import (BODY_SIZE, MAX_OBJECT_SPEED, MAX_OBJECT_SPIN,
                                                ObjectBody)
from emg_hand_sim.simulator.reference_step import ReferenceStep
from emg_hand_sim.simulator.rigid_body_dynamics import joint_space_dynamics
from emg_hand_sim.simulator.scene import ObjectSpec
from emg_hand_sim.simulator.sim_config import GRAVITY, SimConfig
from emg_hand_sim.simulator.step import CompiledStep, StepRecords, StepSettings, runaway_joint

INERTIA_UPDATE_STEPS = 5        # the apparent inertia (for the contact model) every 5 steps

__all__ = ["ContactRecord", "HandSimulation", "ObjectSpec", "SimConfig", "GRAVITY"]


class HandSimulation:
    """The simulated hand: commands in, one physics step at a time, state out."""

    def __init__(self, config: SimConfig = SimConfig(), obj: ObjectSpec | None = ObjectSpec(),
                 urdf_dir=None):
        import pybullet
        self.pb = pybullet
        self.cfg = config
        self.model = HandModel(config.hand_length, config.hand_breadth)
        self.dt = 1.0 / config.physics_rate
        self._tmp = tempfile.TemporaryDirectory(prefix="myo_hand_urdf_")
        # Bullet's multibody without joint limits (the model's end stops hold the joints)
        # and, under the paper's contact model, without collision shapes: Bullet's limit
        # constraints cost most of its step.
        self.bullet_contact = config.contact_model == "bullet"
        self.urdf = write_urdf(self.model, urdf_dir or self._tmp.name, limits=False,
                               collision=self.bullet_contact)
        # The world Bullet steps; and the client that holds the hand's multibody: the same
        # under Bullet's contact, else one of its own that is never stepped.
        self.client = pybullet.connect(pybullet.DIRECT)
        self.hand_client = self.client if self.bullet_contact \
            else pybullet.connect(pybullet.DIRECT)
        self.obj_spec = obj
        self._build()

    # ------------------------------------------------------------------ set-up
    def _build(self) -> None:
        pb, c, hc, cfg = self.pb, self.client, self.hand_client, self.cfg
        self._state = None
        for client in {c, hc}:
            scene.start_world(pb, client, self.dt, cfg.gravity)
        self.bullet_hand = scene.load_hand(pb, hc, self.urdf, self.model)
        self.hand = self.bullet_hand.id
        self.joint_names, self.joint_ids = self.bullet_hand.joint_names, self.bullet_hand.joint_ids
        self.link_index = self.bullet_hand.link_index
        self.segments = list(self.model.segments.values())
        self._segment_rows = [self.link_index[s.name] for s in self.segments]
        self._segment_radii = np.array([s.radii for s in self.segments])
        self.driven = list(self.model.preshape_joints())
        self.chain = chain_of(pb, hc, self.hand, self.joint_ids, cfg.gravity)
        self.data = chain_data(self.chain)
        self._initial_joints = np.array(
            [s[0] for s in pb.getJointStates(self.hand, self.joint_ids, physicsClientId=hc)])
        self.q, self.qd = self.data.q, self.data.qd     # the joints' state, in place
        self.q[:] = self._initial_joints
        self._build_actuation()
        self.object = self.table = self._pictured_object = None
        if self.obj_spec is not None:
            self._build_object()
        self._build_contact_model()
        self.object_body = None
        if self.object is not None and not self.bullet_contact:
            self.object_body = ObjectBody(pb, c, self.object, self._contact_data.obj,
                                          cfg.table_height, self.contact_scene.object_reach,
                                          cfg.fixtures)
        self._object_load = None
        self._steps = 0
        self.time = 0.0
        self.resets = 0
        self.last_reset_reason = ""
        self._initial_state = pb.saveState(physicsClientId=c)
        self._path = self._step_path()
        self._warm_up()

    def _build_actuation(self) -> None:
        cfg = self.cfg
        self.digits = hand_bond_graphs(self.model, cfg.tendon)
        limits = {j: cfg.wrist_max_torque if j.startswith("wrist") else
                  cfg.preshape_max_torque for j in self.driven}
        self.actuation = JointActuation.of_hand(self.model, self.digits, self.joint_names,
                                                limits, self.dt, cfg.preshape_speed)
        assert self.actuation.digits == list(DIGITS)
        self.actuator_torque = {d: 0.0 for d in DIGITS}

    def _build_object(self) -> None:
        """The object, the table and its fixtures in Bullet's world (and in the hand's
        pictures: the hand passes through them there)."""
        pb, c, hc, cfg, spec = self.pb, self.client, self.hand_client, self.cfg, self.obj_spec
        in_world = self.bullet_hand if self.bullet_contact else None
        self.object, self.table = scene.make_world(pb, c, in_world, spec, cfg,
                                                   self.bullet_contact)
        if not self.bullet_contact:
            self._pictured_object = scene.make_world(pb, hc, self.bullet_hand, spec, cfg,
                                                     False)[0]

    def _build_contact_model(self) -> None:
        o = self.obj_spec
        obj = {} if o is None else dict(
            obj_shape=o.shape, obj_half=np.asarray(o.size, float), obj_mass=o.mass,
            obj_inertia_min=scene.object_min_inertia(self.pb, self.client, self.object, o.mass),
            table=scene.table_top(self.cfg.table_height))
        cs = hand_contact_scene(self.model, self.link_index, self.joint_names,
                                self.cfg.self_contact, self.cfg.contact, self.dt, obj)
        self.contact_scene = cs
        self.tracked = TrackedNormals.empty(len(cs.seg_links), len(cs.pair_i))
        self.compiled_contacts = None
        obj_packed, rows = np.zeros(ck.OBJ_SIZE), ck.ContactRows(*no_contacts())
        if not self.bullet_contact and self.cfg.contact_backend == "compiled":
            self.compiled_contacts = CompiledContacts(cs)
            obj_packed, rows = self.compiled_contacts.obj, self.compiled_contacts.rows
        n = len(self.joint_ids)
        self._contact_data = ck.ContactData(obj_packed, self.tracked, rows, np.zeros(n),
                                            np.zeros(6))

    def _step_path(self):
        """The step path this configuration takes (module docstring)."""
        cfg = self.cfg
        records = StepRecords(
            self.chain, self.data,
            None if self.compiled_contacts is None else self.compiled_contacts.model,
            self._contact_data, self.actuation.model, self.actuation.data,
            self.object_body.dynamics if self.object_body else np.zeros(BODY_SIZE),
            StepSettings(self.dt, cfg.max_speed, MAX_OBJECT_SPEED, MAX_OBJECT_SPIN,
                         cfg.contact_normal == "solved"))
        if self.bullet_contact:
            names = ({v: k for k, v in self.link_index.items()},
                     self.obj_spec.name if self.obj_spec else "")
            return BulletContactStep(records, self.pb, self.client, self.bullet_hand,
                                     self.object, names)
        if self.compiled_contacts is None:
            return ReferenceStep(records, self.contact_scene, self.object_state)
        return CompiledStep(records)

    def _warm_up(self) -> None:
        """Compile (or load from numba's cache) every kernel a step calls, now rather than
        in the first step (compiling the joints' step alone takes about 30 s here, which
        a node would spend deaf in its first step): one step of the model, undone."""
        self._read_state()
        self._path.warm_up()
        self.q[:], self.qd[:] = self._initial_joints, 0.0
        cd, ad = self._contact_data, self.actuation.data
        for buffer in (cd.torque, cd.wrench, ad.torque, ad.effort):
            buffer[:] = 0.0
        self.tracked.forget()
        self._n_contacts, self._contacts = 0, []
        self._state = None

    # ------------------------------------------------------------------ commands
    def set_actuator_torque(self, digit: str, torque: float) -> None:
        """The commanded torque [N m] of a digit's flexion actuator (its bond graph's MSe)."""
        if digit not in self.actuator_torque:
            raise KeyError(f"unknown actuator '{digit}'; actuators: {', '.join(DIGITS)}")
        self.actuator_torque[digit] = float(torque)
        self.actuation.set_actuator_torque(digit, float(torque))

    def set_joint_target(self, joint: str, mode: str, position: float = 0.0,
                         velocity: float = 0.0) -> None:
        """A position [rad] (at most ``velocity`` [rad/s]) or velocity target of a driven
        joint."""
        if joint not in self.driven:
            raise KeyError(f"'{joint}' is not a directly driven joint; driven: "
                           f"{', '.join(self.driven)}")
        self.actuation.set_target(joint, mode, float(position), float(velocity))

    # ------------------------------------------------------------------ state
    def _read_state(self):
        """(the joints' positions, velocities, the object's state) now, read from Bullet
        once after each step (and after a reset): the joints' from the hand's multibody
        only where Bullet integrates it."""
        if self._state is None:
            pb, c = self.pb, self.client
            if self.bullet_contact:
                st = pb.getJointStates(self.hand, self.joint_ids, physicsClientId=c)
                self.q[:], self.qd[:] = [s[0] for s in st], [s[1] for s in st]
            obj, body = None, self.object_body
            if body is not None:
                obj = body.read_bullet() if body.in_bullet else body.state()
            elif self.object is not None:
                obj = scene.object_state(pb, c, self.object)
            self._state = (self.q, self.qd, obj)
        return self._state

    def joint_states(self):
        """(position [rad], velocity [rad/s], effort [N m]) of every joint: the effort of a
        flexion joint is its bond-graph torque, of a driven joint its servo's torque."""
        pos, vel, _ = self._read_state()
        return pos.copy(), vel.copy(), self.actuation.data.effort.copy()

    def actuator_power(self) -> np.ndarray:
        """Each flexion actuator's mechanical power [W] now (by :data:`DIGITS`): its
        commanded torque times its speed, from the joints' velocities (under the paper's
        contact model, without a Bullet call)."""
        return self.actuation.data.tau_a * self.actuation.actuator_speeds(
            self._joint_velocities())

    def actuator_drive_power(self) -> float:
        """The flexion actuators' power [W] now, summed over those that drive their digits
        (:meth:`actuator_power` where it is positive), in one compiled call."""
        return self.actuation.drive_power(self._joint_velocities())

    def _joint_velocities(self) -> np.ndarray:
        """The joints' velocities now: the model's own (under the paper's contact model,
        without a Bullet call), or Bullet's."""
        return self._read_state()[1] if self.bullet_contact else self.qd

    def set_joint_positions(self, positions: dict) -> None:
        """Put joints (name -> angle [rad]) where given, at rest (for a picture, or a
        test's initial pose)."""
        unknown = [j for j in positions if j not in self.bullet_hand.joint_index]
        if unknown:
            raise ValueError(f"unknown joint(s) {unknown}; joints: {', '.join(self.joint_names)}")
        pos, vel, _ = self._read_state()
        q, qd = pos.copy(), vel.copy()
        for name, angle in positions.items():
            k = self.joint_names.index(name)
            q[k], qd[k] = float(angle), 0.0
            if self.bullet_contact:
                self.pb.resetJointState(self.hand, self.joint_ids[k], q[k],
                                        physicsClientId=self.client)
        self.q[:], self.qd[:], self._state = q, qd, None

    def set_object_pose(self, position, orientation=(0.0, 0.0, 0.0, 1.0)) -> None:
        """Put the object at ``position`` [m] and ``orientation`` (x, y, z, w), at rest."""
        self.pb.resetBasePositionAndOrientation(self.object, list(position), list(orientation),
                                                physicsClientId=self.client)
        self._object_to_bullet()

    def set_base(self, position, orientation, velocity=(0.0, 0.0, 0.0),
                 angular_velocity=(0.0, 0.0, 0.0), acceleration=(0.0, 0.0, 0.0),
                 angular_acceleration=(0.0, 0.0, 0.0)) -> None:
        """The forearm's (the hand's base's) state in the world for the next step, as the
        arm carries it: its link frame's origin ``position`` [m] and ``orientation`` (x, y,
        z, w), the origin's velocity [m/s] and acceleration [m/s^2], its angular velocity
        [rad/s] and acceleration [rad/s^2], all in the world frame. The hand's dynamics
        take them as a moving base's; under Bullet's contact the base stays mounted."""
        if self.bullet_contact:
            raise ValueError("the base moves under the paper's contact model only "
                             "(contact_model: bullet keeps it where it was loaded)")
        rot = np.empty((3, 3))
        quat_to_matrix(np.asarray(orientation, float), rot)
        set_base(self.data, position, rot, velocity, angular_velocity, acceleration,
                 angular_acceleration)
        self._state = None

    def base_pose(self):
        """The forearm's link frame in the world: position [m], orientation (x, y, z, w)."""
        return self.data.base_pos.copy(), quat_from_matrix(self.data.base_rot)

    def set_object_load(self, force) -> None:
        """A constant force [N] (world frame) on the object's centre from the next step on,
        a load from outside the hand (a pull); None: none."""
        self._object_load = None if force is None else [float(x) for x in force]
        if self.object_body is not None:
            self.object_body.set_load(self._object_load)

    def picture_client(self) -> int:
        """The Bullet client whose scene shows the simulation's state now (the hand's
        multibody and the object posed as the model has them), for a camera."""
        if not self.bullet_contact:
            pos, _, obj = self._read_state()
            scene.pose_picture(self.pb, self.hand_client, self.bullet_hand, self.chain,
                               self.data, pos, self._pictured_object, obj)
        return self.hand_client

    def link_states(self) -> np.ndarray:
        """Every link's state now (:data:`~emg_hand_sim.simulator.chain.LINK_ROW`)."""
        self._read_state()
        joint_space_dynamics(self.chain, self.data)
        return self.data.rows

    def lowest_point(self) -> float:
        """The height [m] of the hand's lowest point now, its segments' ellipsoids'
        (:func:`~emg_hand_sim.simulator.geometry.lowest_point`)."""
        return lowest_point(self.link_states()[self._segment_rows], self._segment_radii)

    def object_state(self):
        """The object's position, orientation, velocity, angular velocity; None without
        one."""
        return self._read_state()[2]

    def object_pose(self):
        """The object's position [m] and orientation (x, y, z, w); (None, None) without one."""
        if self.object is None:
            return None, None
        pos, orn, _, _ = self.object_state()
        return np.array(pos), np.array(orn)

    def reset(self) -> None:
        """Back to the initial pose, every command cleared."""
        self.pb.restoreState(self._initial_state, physicsClientId=self.client)
        self._object_to_bullet()
        self.q[:], self.qd[:] = self._initial_joints, 0.0
        set_base(self.data, self.chain.mount_pos, self.chain.mount_rot)
        if self.bullet_contact:
            scene.release_motors(self.pb, self.client, self.bullet_hand)
        self.tracked.forget()
        self.actuator_torque = {d: 0.0 for d in DIGITS}
        self.actuation.reset()
        self.resets += 1

    def _object_to_bullet(self) -> None:
        """Bullet holds the object's state now (it was set there): the model reads it."""
        self._state = None
        if self.object_body is not None:
            self.object_body.in_bullet = True

    # ------------------------------------------------------------------ step
    def step(self) -> bool:
        """One physics step; False if the state had to be reset."""
        free, body = False, self.object_body
        if self.bullet_contact or (body is not None and body.in_bullet):
            self._read_state()      # what Bullet integrated (the joints, the object), read
        if body is not None:
            free = body.begin_step()
        due = self._steps % INERTIA_UPDATE_STEPS == 0
        self._steps += 1
        self._n_contacts, runaway, object_ok = self._path(due, free)
        self._contacts = None           # the rows are read only when asked for (contacts)
        pb, c = self.pb, self.client
        if not free:
            if self.object is not None and not self.bullet_contact:
                self._apply_wrench(self.object_state()[0])
            if self._object_load is not None and self.object is not None:
                pb.applyExternalForce(self.object, -1, self._object_load,
                                      self.object_state()[0], pb.WORLD_FRAME,
                                      physicsClientId=c)
            pb.stepSimulation(physicsClientId=c)
        self._state = None
        self.time += self.dt
        reason = self._exploded(runaway, object_ok if free else None)
        if reason:
            self.last_reset_reason = reason
            self.reset()
            return False
        return True

    def _exploded(self, k: int, object_ok: bool | None) -> str | None:
        """Why the state after a step cannot go on (non-finite, too fast: ``k`` is
        runaway_joint's verdict on the joints, ``object_ok`` the model's on the object it
        integrated, None where Bullet did), or None."""
        vel = self.qd
        if self.bullet_contact:
            _, vel, _ = self._read_state()
            k = runaway_joint(self.q, vel, self.cfg.max_speed)
        if k == -2:
            return "non-finite joint state"
        if k >= 0:
            return f"{self.joint_names[k]} at {vel[k]:.0f} rad/s"
        if object_ok is False:
            return "the object's velocity exploded"
        if object_ok is None and self.object is not None:
            obj = self._read_state()[2]
            v, w = obj[2], obj[3]
            # False for a non-finite velocity, too.
            if not (dot3(v, v) < MAX_OBJECT_SPEED ** 2 and dot3(w, w) < MAX_OBJECT_SPIN ** 2):
                return "the object's velocity exploded"
        return None

    def _apply_wrench(self, centre) -> None:
        """The contacts' force and torque on the object (the contact data's wrench) to
        Bullet, the force at the object's ``centre``."""
        w = self._contact_data.wrench.tolist()
        if any(w):
            self.pb.applyExternalForce(self.object, -1, w[:3], centre,
                                       self.pb.WORLD_FRAME, physicsClientId=self.client)
            self.pb.applyExternalTorque(self.object, -1, w[3:], self.pb.WORLD_FRAME,
                                        physicsClientId=self.client)

    @property
    def contacts(self) -> list[ContactRecord]:
        """The contacts of the last step, hand segment (a) against the object, the table
        or another segment (b); force on b [N]."""
        if self._contacts is None:
            if self.bullet_contact:
                self._contacts = self._path.records_now
            else:
                self._contacts = contact_records(
                    self._path.rows(self._n_contacts), [s.name for s in self.segments],
                    self.obj_spec.name if self.obj_spec else "")
        return self._contacts

    def digit_contact_force(self) -> dict:
        """Total normal contact force [N] per digit (against the object and other digits,
        not the table) on the segments the digit moves (not the palm's)."""
        out = {d: 0.0 for d in DIGITS}
        for cr in self.contacts:
            if cr.body_b == TABLE_NAME:
                continue
            for name in (cr.body_a, cr.body_b):
                d = self.model.digit_moving(name)
                if d is not None:
                    out[d] += cr.normal_force
        return out

    def close(self) -> None:
        """Disconnect from Bullet and remove the written URDF."""
        for client in {self.client, self.hand_client}:
            try:
                self.pb.disconnect(physicsClientId=client)
            except Exception:      # already disconnected
                pass
        self._tmp.cleanup()
