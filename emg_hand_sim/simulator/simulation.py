"""The hand on PyBullet: the Table I multibody, bond-graph actuation and the paper's
contact model (or Bullet's own contact, for comparison). Pure Python: no rclpy.

Each physics step (default 1 kHz):

1. the links' states, the mass matrix, gravity's and the velocities' (Coriolis and
   centrifugal) torques come from the joints' state through the compiled kinematics
   (:mod:`emg_hand_sim.simulator.kinematics`);
2. with ``contact_model="ellipsoid"``, the signed distance Δ of every hand ellipsoid to
   the object (analytic against the box's faces; tracked ellipsoid-ellipsoid for a
   sphere) and between the fingertips of different digits gives viscoelastic forces:
   on the hand as the joints' torques, on the object as one force and one torque;
   Bullet's collision between hand and object is off (the multibody has no collision
   shapes). With ``contact_model="bullet"``, Bullet's own contact acts instead (the
   ellipsoids' convex hulls);
3. the flexion joints get the torques of the digits' bond graphs and of the joints' end
   stops, the preshape and wrist joints those of servos that follow their position /
   velocity commands within the joints' ranges and torque limits, all integrated
   implicitly over the joints together with the multibody's mass matrix (the bond
   graphs' I elements; :mod:`emg_hand_sim.simulator.actuation`). That step gives the
   joints' velocities, and their positions follow (semi-implicit Euler, as Bullet
   integrates a multibody): under the paper's contact model the hand's state is the
   model's own. So is the object's while it is clear of the table: the model integrates
   it as a free rigid body under gravity, the contacts' wrench and an outside load
   (:mod:`~emg_hand_sim.simulator.object_body`), and Bullet is not stepped. Near the
   table Bullet steps the object (its contact with the table), with the contacts' force
   and torque on it (two calls). Bullet's world holds no hand: the hand's multibody
   lives in a client of its own, where its chain is read and its pictures are taken.
   With Bullet's contact, the joints' torques go to Bullet in one call and Bullet
   integrates the hand and the object; the hand carries no joint limits nor motors.

A non-finite or exploding state resets the simulation to its initial pose
(:attr:`HandSimulation.last_reset_reason` says why).
"""
from __future__ import annotations

import tempfile
from dataclasses import dataclass, field

import numpy as np

from emg_hand_sim.hand.bond_graph import TendonDesign, hand_bond_graphs
from emg_hand_sim.hand.model import DEFAULT_BREADTH, DEFAULT_LENGTH, DIGITS, HandModel
from emg_hand_sim.hand.urdf import write_urdf
from emg_hand_sim.simulator import contact_kernel as ck
from emg_hand_sim.simulator import scene
from emg_hand_sim.simulator.actuation import JointActuation
from emg_hand_sim.simulator.compiled_step import CompiledStep
from emg_hand_sim.simulator.contact_compiled import CompiledContacts
from emg_hand_sim.simulator.contact_solve import resolve_normal_forces
from emg_hand_sim.simulator.contact import ContactParameters
from emg_hand_sim.simulator.contact_model import (ContactRecord, ContactScene, TrackedNormals,
                                                  no_contacts, segment_chains,
                                                  self_contact_pairs)
from emg_hand_sim.simulator.dynamics import JointDynamics, runaway_joint
from emg_hand_sim.simulator.geometry import dot3
from emg_hand_sim.simulator.object_body import (BODY_SIZE, MAX_OBJECT_SPEED, MAX_OBJECT_SPIN,
                                                ObjectBody, free_flight)
from emg_hand_sim.simulator.scene import ObjectSpec

GRAVITY = 9.81                  # [m/s^2]
INERTIA_UPDATE_STEPS = 5        # the apparent inertia (for the contact model) every 5 steps
BACKENDS = ("compiled", "numpy")
CONTACT_MODELS = ("ellipsoid", "bullet")
CONTACT_NORMALS = ("per_contact", "solved")

__all__ = ["ContactRecord", "HandSimulation", "ObjectSpec", "SimConfig", "GRAVITY"]


@dataclass
class SimConfig:
    """The simulator's settings."""

    physics_rate: float = 1000.0            # [Hz]
    contact_model: str = "ellipsoid"        # "ellipsoid" or "bullet"
    # The ellipsoid model's normal forces: "per_contact", each over its pair's own
    # effective mass, or "solved", all together with the joints' implicit step and the
    # object (contact_solve: a static load rests at F / k)
    contact_normal: str = "solved"
    contact: ContactParameters = field(default_factory=ContactParameters)
    gravity: float = GRAVITY                # [m/s^2]
    preshape_max_torque: float = 0.5        # [N m] of the position-controlled hand joints
    wrist_max_torque: float = 5.0           # [N m] of the wrist joints
    preshape_speed: float = 2.0             # [rad/s] default speed limit
    # [rad/s] beyond this the state "exploded" (Bullet clamps joint speeds at 100 rad/s)
    max_speed: float = 95.0
    hand_length: float = DEFAULT_LENGTH     # [m]
    hand_breadth: float = DEFAULT_BREADTH   # [m]
    tendon: TendonDesign = field(default_factory=TendonDesign)   # the digits' bond graphs
    self_contact: bool = True
    # "compiled": the contact model as machine code (contact_compiled, numba); "numpy":
    # the same computation vectorised in numpy, kept as its reference.
    contact_backend: str = "compiled"
    # [m] a table under the hand catches a dropped object (Bullet's contact; the hand
    # ignores it)
    table_height: float = -0.08

    def __post_init__(self):
        allowed = {"contact_model": CONTACT_MODELS, "contact_normal": CONTACT_NORMALS,
                   "contact_backend": BACKENDS}
        for name, choices in allowed.items():
            if getattr(self, name) not in choices:
                raise ValueError(f"{name} '{getattr(self, name)}': one of {list(choices)}")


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
        self.body = scene.load_hand(pb, hc, self.urdf, self.model)
        self.hand = self.body.body
        self.joint_names, self.joint_ids = self.body.joint_names, self.body.joint_ids
        self.link_index = self.body.link_index
        self.segments = list(self.model.segments.values())
        self.driven = list(self.model.preshape_joints())
        self.dynamics = JointDynamics(pb, hc, self.hand, self.joint_ids, cfg.gravity)
        self._initial_joints = np.array(
            [s[0] for s in pb.getJointStates(self.hand, self.joint_ids, physicsClientId=hc)])
        self.q, self.qd = self._initial_joints.copy(), np.zeros(len(self.joint_ids))
        self._tau_a = np.zeros(len(DIGITS))     # the actuators' torques, in DIGITS' order
        self._build_actuation()
        self.object = self.table = self._pictured_object = None
        if self.obj_spec is not None:
            in_world = self.body if self.bullet_contact else None
            self.object = scene.make_object(pb, c, in_world, self.obj_spec,
                                            cfg.contact.friction, self.bullet_contact)
            self.table = scene.make_table(pb, c, in_world, cfg.table_height)
            if not self.bullet_contact:     # the object and table in the hand's pictures
                self._pictured_object = scene.make_object(pb, hc, self.body, self.obj_spec,
                                                          cfg.contact.friction, False)
                scene.make_table(pb, hc, self.body, cfg.table_height)
        self.object_body = None
        self._build_contact_model()
        if self.object is not None and not self.bullet_contact:
            # The compiled contacts' packed object, which the one-call step integrates.
            obj = getattr(self.contact_backend, "obj", np.zeros(ck.OBJ_SIZE))
            self.object_body = ObjectBody(pb, c, self.object, obj, cfg.table_height,
                                          self.contact_scene.object_reach)
            self._state = None          # read again, through the object's body
        self.applied = np.zeros(len(self.joint_ids))
        self._contact_torque = np.zeros(len(self.joint_ids))
        self._torque = np.zeros(len(self.joint_ids))
        self._object_load = None
        self._steps = 0
        self.time = 0.0
        self.resets = 0
        self.last_reset_reason = ""
        self._initial_state = pb.saveState(physicsClientId=c)
        self._compiled_step = None
        if self.cfg.contact_model == "ellipsoid" and self.cfg.contact_backend == "compiled":
            self._compiled_step = CompiledStep(self)
            self._warm_compiled_step()

    def _build_actuation(self) -> None:
        position = self.body.position_of()
        self.digits = hand_bond_graphs(self.model, self.cfg.tendon)
        flex = {d: [position[self.body.joint_index[j]] for j in bg.joints]
                for d, bg in self.digits.items()}
        ranges = [[self.model.joint(j).lower, self.model.joint(j).upper]
                  for bg in self.digits.values() for j in bg.joints]
        servos = {j: (position[self.body.joint_index[j]], self.model.joint(j).lower,
                      self.model.joint(j).upper,
                      self.cfg.wrist_max_torque if j.startswith("wrist")
                      else self.cfg.preshape_max_torque) for j in self.driven}
        self.actuation = JointActuation(self.digits, flex, self.dt, *zip(*ranges), servos,
                                        self.cfg.preshape_speed, self.dynamics.joint_parent)
        assert self.actuation.digits == list(DIGITS)
        self.actuator_torque = {d: 0.0 for d in DIGITS}

    def _build_contact_model(self) -> None:
        pairs = self_contact_pairs(self.segments) if self.cfg.self_contact else []
        o = self.obj_spec
        obj = {} if o is None else dict(
            obj_shape=o.shape, obj_half=np.asarray(o.size, float), obj_mass=o.mass,
            obj_inertia_min=scene.object_min_inertia(self.pb, self.client, self.object, o.mass))
        cs = ContactScene(
            seg_links=[self.link_index[s.name] for s in self.segments],
            seg_radii=np.array([s.radii for s in self.segments]),
            seg_chain=segment_chains(self.model, self.segments, self.joint_names),
            pair_i=np.array([a for a, _ in pairs], dtype=np.int64),
            pair_j=np.array([b for _, b in pairs], dtype=np.int64),
            params=self.cfg.contact, dt=self.dt, **obj)
        self.contact_scene = cs
        self._seg_links = np.array(cs.seg_links, dtype=np.int64)
        self._wrench, self._no_centre = np.zeros(6), np.zeros(3)
        self.tracked = TrackedNormals.empty(len(self.segments), len(pairs))
        self._contact_rows, self._contacts = no_contacts(), []
        self.contact_backend = None
        if self.cfg.contact_model == "ellipsoid":
            self.contact_backend = make_backend(self.cfg.contact_backend, cs)
        self._packed = None
        if self.contact_backend is not None and self.cfg.contact_normal == "solved":
            # The scene packed for the contacts' solve (the compiled back-end's own arrays).
            self._packed = self.contact_backend \
                if isinstance(self.contact_backend, CompiledContacts) else CompiledContacts(cs)
        self._load_kernels()

    def _load_kernels(self) -> None:
        """Compile (or load from numba's cache) every kernel a step calls, now rather than
        in the first step: compiling the joints' step alone takes about 30 s here, which a
        node would spend deaf in its first step. Changes nothing the first step does not
        compute again."""
        pos, vel, _ = self._read_state()
        links = self.dynamics.update(pos, vel)
        self.dynamics.update_apparent_inertia()
        n = len(self.joint_ids)
        self.actuation.torques(self.actuator_torque, pos, vel, self.dynamics.mass_matrix,
                               np.zeros(n), np.zeros(n), np.zeros(n))
        runaway_joint(pos, vel, self.cfg.max_speed)
        rows = no_contacts()
        self.dynamics.kinematics.contact_wrenches(self._seg_links, rows[0], rows[1],
                                                  self._no_centre, np.zeros(n), np.zeros(6))
        if self.bullet_contact:
            self.dynamics.kinematics.add_force(-1, self._no_centre, self._no_centre,
                                               np.zeros(n))
        if self.contact_backend is not None:
            rows = self.contact_backend(links, self.object_state(),
                                        self.dynamics.apparent_inertia, self.tracked.copy())
            if self.cfg.contact_normal == "solved":
                self._resolve_normal_forces(links, self.object_state(), rows)

    def _warm_compiled_step(self) -> None:
        """Compile (or load) the one-call step now, and undo what the call changed."""
        self._read_state()          # the object's state, into the call's
        self._compiled_step(False, False)
        self.q[:], self.qd[:] = self._initial_joints, 0.0
        for buffer in (self._contact_torque, self._wrench, self._torque, self.applied):
            buffer[:] = 0.0
        self.tracked.forget()

    # ------------------------------------------------------------------ commands
    def set_actuator_torque(self, digit: str, torque: float) -> None:
        """The commanded torque [N m] of a digit's flexion actuator (its bond graph's MSe)."""
        if digit not in self.actuator_torque:
            raise KeyError(f"unknown actuator '{digit}'; actuators: {', '.join(DIGITS)}")
        self.actuator_torque[digit] = float(torque)
        self._tau_a[DIGITS.index(digit)] = float(torque)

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
        return pos.copy(), vel.copy(), self.applied.copy()

    def actuator_power(self) -> np.ndarray:
        """Each flexion actuator's mechanical power [W] now (by :data:`DIGITS`): its
        commanded torque times its speed, from the joints' velocities (under the paper's
        contact model, without a Bullet call)."""
        return self._tau_a * self.actuation.actuator_speeds(self._joint_velocities())

    def actuator_drive_power(self) -> float:
        """The flexion actuators' power [W] now, summed over those that drive their digits
        (:meth:`actuator_power` where it is positive), in one compiled call."""
        return self.actuation.drive_power(self._tau_a, self._joint_velocities())

    def _joint_velocities(self) -> np.ndarray:
        """The joints' velocities now: the model's own (under the paper's contact model,
        without a Bullet call), or Bullet's."""
        return self._read_state()[1] if self.bullet_contact else self.qd

    def set_joint_positions(self, positions: dict) -> None:
        """Put joints (name -> angle [rad]) where given, at rest (for a picture, or a
        test's initial pose)."""
        unknown = [j for j in positions if j not in self.body.joint_index]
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
            pos, vel, obj = self._read_state()
            self.pb.resetJointStatesMultiDof(self.hand, self.joint_ids,
                                             [[float(x)] for x in pos],
                                             physicsClientId=self.hand_client)
            if obj is not None:
                self.pb.resetBasePositionAndOrientation(self._pictured_object, obj[0], obj[1],
                                                        physicsClientId=self.hand_client)
        return self.hand_client

    def link_states(self) -> np.ndarray:
        """Every link's state now (:data:`~emg_hand_sim.simulator.kinematics.LINK_ROW`)."""
        pos, vel, _ = self._read_state()
        return self.dynamics.update(pos, vel)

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
        if self.bullet_contact:
            scene.release_motors(self.pb, self.client, self.body)
        self.tracked.forget()
        self.actuator_torque = {d: 0.0 for d in DIGITS}
        self._tau_a[:] = 0.0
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
        if body is not None:
            if body.in_bullet:
                self._read_state()          # the object's state from Bullet, into the call's
            free = body.begin_step()
        if self._compiled_step is not None:
            runaway, object_ok = self._model_step_compiled(free)
        else:
            runaway, object_ok = self._model_step(free)
        pb, c = self.pb, self.client
        if not free:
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

    def _model_step_compiled(self, object_free: bool) -> tuple[int, bool]:
        """The model's part of the step as one compiled call
        (:mod:`~emg_hand_sim.simulator.compiled_step`), the object integrated in it if
        ``object_free``, else its contacts' wrench out to Bullet (the object's state is
        the call's already); returns runaway_joint's verdict and the object's."""
        due = self._steps % INERTIA_UPDATE_STEPS == 0
        self._steps += 1
        n, runaway, object_ok = self._compiled_step(due, object_free)
        # The rows are copied from the kernel's buffers only when asked for (contacts).
        self._contact_rows, self._n_contacts, self._contacts = None, n, None
        if n and self.object is not None and not object_free:
            self._apply_wrench(self.object_state()[0])
        return runaway, object_ok

    def _model_step(self, object_free: bool) -> tuple[int, bool]:
        """The model's part of the step, kernel by kernel: the contact model's numpy
        reference path, or Bullet's contact (which then integrates the hand); returns
        runaway_joint's verdict (-1 where Bullet integrates) and the object's (True where
        Bullet integrates it)."""
        pos, vel, _ = self._read_state()
        links = self.dynamics.update(pos, vel)
        if self._steps % INERTIA_UPDATE_STEPS == 0:
            self.dynamics.update_apparent_inertia()
        self._steps += 1
        # The contacts first: their torques on the joints enter the joints' balance.
        self._contact_torque[:] = 0.0
        if self.contact_backend is not None:
            self._apply_contacts(links, to_bullet=not object_free)
        else:
            self._read_bullet_contacts()
        d = self.dynamics
        external = d.gravity_torque + self._contact_torque - d.velocity_torque
        dw = self.actuation.torques(self.actuator_torque, pos, vel, d.mass_matrix, external,
                                    self._torque, self.applied)
        if self.bullet_contact:
            self.pb.setJointMotorControlArray(self.hand, self.joint_ids,
                                              self.pb.TORQUE_CONTROL,
                                              forces=self._torque.tolist(),
                                              physicsClientId=self.client)
            return -1, True
        self.qd += dw
        self.q += self.dt * self.qd
        object_ok = True
        if object_free:
            object_ok = free_flight(self.object_body.obj, self._wrench, self.object_body.body,
                                    d.kinematics.gravity, self.dt, MAX_OBJECT_SPEED,
                                    MAX_OBJECT_SPIN)
        return runaway_joint(self.q, self.qd, self.cfg.max_speed), object_ok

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

    def _apply_contacts(self, links, to_bullet: bool) -> None:
        """The paper's contact model for one step: every hand ellipsoid against the
        object, and the fingertips of neighbouring digits against each other (with
        ``contact_normal: solved``, their normal forces solved together,
        :mod:`~emg_hand_sim.simulator.contact_solve`). Each
        contact's force on the hand goes to the joints as their torques (J^T F); on the
        object, all of them as one force at its centre and one torque (:attr:`_wrench`,
        sent to Bullet if ``to_bullet``)."""
        obj_state = self.object_state()
        rows = self.contact_backend(links, obj_state, self.dynamics.apparent_inertia,
                                    self.tracked)
        if len(rows[0]) and self.cfg.contact_normal == "solved":
            rows = self._resolve_normal_forces(links, obj_state, rows)
        self._contact_rows, self._contacts = rows, None
        self._wrench[:] = 0.0
        ij, vec, _ = rows
        if not len(ij):
            return
        centre = self._no_centre if obj_state is None else np.asarray(obj_state[0], float)
        # On every joint between a segment and the forearm, the wrist's included.
        self.dynamics.kinematics.contact_wrenches(self._seg_links, ij, vec, centre,
                                                  self._contact_torque, self._wrench)
        if obj_state is not None and to_bullet:
            self._apply_wrench(obj_state[0])

    def _resolve_normal_forces(self, links, obj_state, rows):
        """The contact rows with their normal forces solved together with the joints'
        implicit step without them (:func:`~emg_hand_sim.simulator.contact_solve.
        resolve_normal_forces`); those that push."""
        pos, vel, _ = self._read_state()
        d, a, packed = self.dynamics, self.actuation, self._packed
        free = d.gravity_torque - d.velocity_torque
        dw_free = a.torques(self.actuator_torque, pos, vel, d.mass_matrix, free,
                            np.zeros(pos.size), np.zeros(pos.size))
        if obj_state is not None:
            packed.set_object(obj_state)
        ij, vec, s = (np.ascontiguousarray(x) for x in rows)
        c, k = d.kinematics.chain, d.kinematics
        body = self.object_body.body if self.object_body else np.zeros(BODY_SIZE)
        n = resolve_normal_forces(c.parent, c.dof, c.axis, k.R, k.origin, links,
                                  packed.seg_links, packed.chain, d.apparent_inertia,
                                  packed.obj, body, k.gravity, packed.prm, a.system,
                                  d.joint_parent, a.servo_joints, a.held, dw_free, len(ij),
                                  ij, vec, s)
        return ij[:n], vec[:n], s[:n]

    def _apply_wrench(self, centre) -> None:
        """The contacts' force and torque on the object (:attr:`_wrench`) to Bullet, the
        force at the object's ``centre``."""
        w = self._wrench.tolist()
        if any(w):
            self.pb.applyExternalForce(self.object, -1, w[:3], centre,
                                       self.pb.WORLD_FRAME, physicsClientId=self.client)
            self.pb.applyExternalTorque(self.object, -1, w[3:], self.pb.WORLD_FRAME,
                                        physicsClientId=self.client)

    @property
    def contacts(self) -> list[ContactRecord]:
        """The contacts of the last step, hand segment (a) against the object or another
        segment (b); force on b [N]."""
        if self._contacts is None:
            if self._contact_rows is None:
                self._contact_rows = self.contact_backend.rows(self._n_contacts)
            ij, vec, sv = self._contact_rows
            self._contacts = [
                ContactRecord(self.segments[i].name,
                              self.obj_spec.name if j < 0 else self.segments[j].name,
                              pa, pb, n, float(delta), float(fn), f)
                for (i, j), (pa, pb, n, f), (delta, fn) in zip(ij.tolist(), vec, sv)]
        return self._contacts

    def _read_bullet_contacts(self) -> None:
        """Bullet's contacts of the last step, and their joint torques (for the joints'
        balance)."""
        self._contacts = []
        if self.object is None:
            return
        link_names = {v: k for k, v in self.link_index.items()}
        for cp in self.pb.getContactPoints(self.hand, self.object, physicsClientId=self.client):
            n = -np.array(cp[7])                 # Bullet's normal is on B towards A
            fn = cp[9]
            self._contacts.append(ContactRecord(link_names.get(cp[3], "?"), self.obj_spec.name,
                                                np.array(cp[5]), np.array(cp[6]), n, cp[8],
                                                fn, fn * n))
            if cp[3] >= 0:      # on the hand: the normal force and the two of friction
                on_hand = fn * np.array(cp[7]) + cp[10] * np.array(cp[11]) \
                    + cp[12] * np.array(cp[13])
                self.dynamics.kinematics.add_force(cp[3], cp[5], on_hand, self._contact_torque)

    def digit_contact_force(self) -> dict:
        """Total normal contact force [N] per digit (against the object and other digits)
        on the segments the digit moves (not the palm's)."""
        out = {d: 0.0 for d in DIGITS}
        for cr in self.contacts:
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


def make_backend(name: str, contact_scene: ContactScene):
    """The contact model's back-end ``name`` ('compiled' or 'numpy') for the scene."""
    if name == "compiled":
        return CompiledContacts(contact_scene)
    from emg_hand_sim.simulator.contact_numpy import NumpyContacts
    return NumpyContacts(contact_scene)
