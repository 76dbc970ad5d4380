"""The hand on PyBullet: the Table I multibody, bond-graph actuation and the paper's
contact model (or Bullet's own contact, for comparison). Pure Python: no rclpy.

The hand is fixed at the forearm, palm up: the hand's z axis (towards the fingertips) is
the world's +x, the palmar normal the world's +z, the thumb towards +y. The test object
(a box, or a sphere) starts just above the fingers and falls onto them.

Each physics step (default 1 kHz):

1. the flexion joints of each digit get the torques of the digit's bond graph for the
   commanded actuator torque (:mod:`emg_hand_sim.bond_graph`);
2. the preshape and wrist joints follow their position / velocity commands (Bullet's
   joint motors, with a torque limit);
3. with ``contact_model="ellipsoid"``, the signed distance Δ of every hand ellipsoid to
   the object (analytic against the box's faces; tracked ellipsoid-ellipsoid for a
   sphere) and between the fingertips of different digits gives viscoelastic forces,
   applied to both bodies at the contact points; Bullet's collision between hand and
   object is off. With ``contact_model="bullet"``, Bullet's own contact acts instead
   (the ellipsoids' convex hulls);
4. Bullet integrates the multibody (the bond graphs' I elements).

A non-finite or exploding state resets the simulation to its initial pose.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import chain
from pathlib import Path

import numpy as np

from emg_hand_sim.bond_graph import hand_bond_graphs
from emg_hand_sim.contact import (Box, ContactParameters, Ellipsoid, EllipsoidPair,
                                  ellipsoids_box, viscoelastic_force)
from emg_hand_sim.hand_model import DIGITS, HandModel
from emg_hand_sim.urdf import write_urdf

HAND_ROTATION = np.array([[0.0, 0.0, 1.0],    # columns: hand x, y, z in world coordinates
                          [1.0, 0.0, 0.0],
                          [0.0, 1.0, 0.0]])


def _quat_from_matrix(R):
    from scipy.spatial.transform import Rotation
    return Rotation.from_matrix(R).as_quat()   # x, y, z, w (PyBullet's order)


@dataclass
class ObjectSpec:
    shape: str = "box"                      # "box" or "sphere"
    size: tuple = (0.02, 0.025, 0.015)      # [m] box half extents, or (radius,) for a sphere
    mass: float = 0.05                      # [kg]
    position: tuple = (0.065, 0.0, 0.028)   # [m] initial centre, world: on the palm
    name: str = "object"


@dataclass
class ContactRecord:
    body_a: str
    body_b: str
    point_a: np.ndarray
    point_b: np.ndarray
    normal: np.ndarray
    delta: float
    normal_force: float
    force: np.ndarray


@dataclass
class SimConfig:
    physics_rate: float = 1000.0            # [Hz]
    contact_model: str = "ellipsoid"        # "ellipsoid" or "bullet"
    contact: ContactParameters = field(default_factory=ContactParameters)
    gravity: float = 9.81                   # [m/s^2]
    preshape_max_torque: float = 0.5        # [N m] of the position-controlled hand joints
    wrist_max_torque: float = 5.0           # [N m] of the wrist joints
    preshape_speed: float = 2.0             # [rad/s] default speed limit
    max_speed: float = 95.0                 # [rad/s] beyond this the state "exploded"
                                            # (Bullet clamps joint speeds at 100 rad/s)
    hand_length: float = 0.182
    hand_breadth: float = 0.081
    self_contact: bool = True
    # "compiled": the contact model as machine code (emg_hand_sim.contact_kernel, numba);
    # "numpy": the same computation vectorised in numpy, kept as its reference.
    contact_backend: str = "compiled"
    # Let the joints' implicit integration hold gravity's and the contacts' torques over
    # the step, so that the equilibria under load are the bond graph's own. Without it
    # (False) the implicit scaling weakens the tendon against gravity and contact by
    # 1 + 4 h D / J (about 7 at an index MCP, 200 at its DIP): kept only to compare.
    balance_external: bool = True
    table_height: float = -0.08             # [m] a table under the hand catches a dropped
                                            # object (Bullet's contact; the hand ignores it)


class HandSimulation:
    def __init__(self, config: SimConfig = SimConfig(), obj: ObjectSpec | None = ObjectSpec(),
                 urdf_dir=None):
        import pybullet as p
        import tempfile
        self.p = p
        self.cfg = config
        self.model = HandModel(config.hand_length, config.hand_breadth)
        self.dt = 1.0 / config.physics_rate
        self._tmp = tempfile.TemporaryDirectory(prefix="myo_hand_urdf_")
        self.urdf = write_urdf(self.model, urdf_dir or self._tmp.name)
        self.client = p.connect(p.DIRECT)
        self.obj_spec = obj
        self._build()

    # ------------------------------------------------------------------ set-up
    def _build(self):
        p, c = self.p, self.client
        p.resetSimulation(physicsClientId=c)
        p.setTimeStep(self.dt, physicsClientId=c)
        p.setGravity(0, 0, -self.cfg.gravity, physicsClientId=c)
        p.setPhysicsEngineParameter(numSolverIterations=20, physicsClientId=c)
        self.hand = p.loadURDF(str(self.urdf), basePosition=[0, 0, 0],
                               baseOrientation=_quat_from_matrix(HAND_ROTATION),
                               useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE,
                               physicsClientId=c)
        n = p.getNumJoints(self.hand, physicsClientId=c)
        self.joint_index, self.link_index = {}, {"forearm": -1}
        for i in range(n):
            info = p.getJointInfo(self.hand, i, physicsClientId=c)
            self.link_index[info[12].decode()] = i
            if info[2] == p.JOINT_REVOLUTE:
                self.joint_index[info[1].decode()] = i
        self.joint_names = [j.name for j in self.model.movable_joints]
        self.joint_ids = [self.joint_index[j] for j in self.joint_names]
        # Torque control everywhere: switch off Bullet's default velocity motors.
        p.setJointMotorControlArray(self.hand, self.joint_ids, p.VELOCITY_CONTROL,
                                    forces=[0.0] * len(self.joint_ids), physicsClientId=c)
        for i in range(-1, n):
            p.changeDynamics(self.hand, i, linearDamping=0.0, angularDamping=0.0,
                             jointDamping=0.0, physicsClientId=c)
            # The links' rotations are read from their inertial frames (_link_states):
            # those must not be rotated against the URDF frames.
            orn = p.getDynamicsInfo(self.hand, i, physicsClientId=c)[4]
            if max(abs(a - b) for a, b in zip(orn, (0.0, 0.0, 0.0, 1.0))) > 1e-12:
                raise ValueError(f"link {i}: inertial frame rotated against its URDF frame")
        # Digits and their bond graphs.
        self.digits = hand_bond_graphs(self.model)
        self.flex_ids = {d: [self.joint_index[j] for j in bg.joints] for d, bg in self.digits.items()}
        self.driven = [j for j in self.model.preshape_joints()]
        self.segments = list(self.model.segments.values())
        self.seg_links = [self.link_index[s.name] for s in self.segments]
        self.seg_radii = np.array([s.radii for s in self.segments])
        self.seg_bound = self.seg_radii.max(axis=1)
        self._seg_r2 = self.seg_radii ** 2
        # The joint each segment turns about (its parent joint), for the contact's
        # effective mass; None for segments fixed to the palm.
        # For each segment: the movable joints between it and the palm, each with the
        # segment whose frame sits on that joint's axis (for the lever to a contact).
        parent_joint = {j.child: j for j in self.model.joints}
        seg_idx = {s_.name: k for k, s_ in enumerate(self.segments)}
        self.seg_chain = []
        for s_ in self.segments:
            joints, link = [], s_.name
            pivot = seg_idx.get(link)
            while link in parent_joint:
                j = parent_joint[link]
                if j.name in self.joint_index and not j.name.startswith("wrist"):
                    if link in seg_idx:
                        pivot = seg_idx[link]
                    joints.append((self.joint_names_index(j.name), pivot))
                link = j.parent
            self.seg_chain.append(joints)
        self.actuator_torque = {d: 0.0 for d in DIGITS}
        # Directly driven joints hold their initial (zero) angle until commanded.
        self.targets = {j: ("position", 0.0, 0.0) for j in self.driven}
        self.object = None
        self.table = None
        if self.obj_spec is not None:
            self._make_object()
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.3, 0.3, 0.01],
                                         physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.3, 0.3, 0.01],
                                      rgbaColor=[0.75, 0.75, 0.7, 1], physicsClientId=c)
            self.table = p.createMultiBody(0.0, col, vis, basePosition=[
                0.1, 0.0, self.cfg.table_height - 0.01], physicsClientId=c)
            for i in range(-1, p.getNumJoints(self.hand, physicsClientId=c)):
                p.setCollisionFilterPair(self.hand, self.table, i, -1, 0, physicsClientId=c)
        # Self contact: tip and middle phalanges of neighbouring digits, and thumb vs index.
        pairs = []
        names = [s.name for s in self.segments]
        def idx(n):
            return names.index(n)
        for a, b in [("thumb", "index"), ("index", "middle"), ("middle", "ring"),
                     ("ring", "little")]:
            for sa in ("distal", "proximal") if a == "thumb" else ("distal", "intermediate"):
                for sb in ("distal", "intermediate"):
                    pairs.append((idx(f"{a}_{sa}"), idx(f"{b}_{sb}")))
        self.self_pairs = pairs if self.cfg.self_contact else []
        self._pair_i = np.array([a for a, _ in self.self_pairs], dtype=np.int64)
        self._pair_j = np.array([b for _, b in self.self_pairs], dtype=np.int64)
        self._pair_bound = self.seg_bound[self._pair_i] + self.seg_bound[self._pair_j]
        # The tracked closest-point normals: per digit pair, and per segment against a
        # sphere (has: a previous solution to start from); a pair is active while it is
        # within reach of the solver.
        self._pair_u = np.zeros((len(self.self_pairs), 3))
        self._pair_has = np.zeros(len(self.self_pairs), dtype=bool)
        self._pair_active = np.zeros(len(self.self_pairs), dtype=bool)
        self._obj_u = np.zeros((len(self.segments), 3))
        self._obj_has = np.zeros(len(self.segments), dtype=bool)
        self._contact_rows, self._contacts = _no_contacts(), []
        self.applied = np.zeros(len(self.joint_ids))
        self._jpos = dict(zip(self.joint_ids, range(len(self.joint_ids))))
        self._flex_pos = {d: [self._jpos[i] for i in self.flex_ids[d]] for d in self.digits}
        self._driven_pos = [self._jpos[self.joint_index[j]] for j in self.driven]
        self._driven_range = {j: (self.model.joint(j).lower, self.model.joint(j).upper)
                              for j in self.driven}
        self._motor_sent = {}       # the motor setting last sent, per driven joint
        bgs = list(self.digits.values())
        self._flex_all = np.concatenate([self._flex_pos[d] for d in self.digits]).astype(int)
        self._flex_digit = np.concatenate([np.full(len(bg.joints), m)
                                           for m, bg in enumerate(bgs)])
        self._flex_r = np.concatenate([bg.r for bg in bgs])
        self._flex_k = np.concatenate([bg.k for bg in bgs])
        self._flex_theta0 = np.concatenate([bg.theta0 for bg in bgs])
        self._flex_damp = np.concatenate([bg.b + self.dt * bg.k for bg in bgs])
        self._flex_ra = np.concatenate([np.full(len(bg.joints), bg.r_actuator) for bg in bgs])
        self._steps = 0
        self._apparent_inertia = np.ones(len(self.joint_ids))
        # Bullet's degrees of freedom in joint-index order, as positions into ours.
        self._dof_order = np.argsort(self.joint_ids)
        # Joint axes in their child links' frames, for the contacts' joint torques.
        self._axis_local = np.array([p.getJointInfo(self.hand, i, physicsClientId=c)[13]
                                     for i in self.joint_ids], dtype=float)
        # For gravity: every link's mass, and which links lie beyond each joint.
        n_links = p.getNumJoints(self.hand, physicsClientId=c)
        self._all_links = list(range(n_links))
        self._link_mass = np.array([p.getDynamicsInfo(self.hand, i, physicsClientId=c)[0]
                                    for i in self._all_links])
        parent = [p.getJointInfo(self.hand, i, physicsClientId=c)[16] for i in self._all_links]
        self._subtree = np.zeros((len(self.joint_ids), n_links))
        for k, ji in enumerate(self.joint_ids):
            for li in self._all_links:
                a = li
                while a >= 0 and a != ji:
                    a = parent[a]
                self._subtree[k, li] = a == ji
        self._gravity_torque = np.zeros(len(self.joint_ids))
        self._contact_torque = np.zeros(len(self.joint_ids))
        self._no_torque = np.zeros(len(self.joint_ids))
        if self.cfg.contact_backend not in ("compiled", "numpy"):
            raise ValueError(f"contact_backend '{self.cfg.contact_backend}': "
                             "'compiled' or 'numpy'")
        if self.cfg.contact_backend == "compiled" and self.cfg.contact_model == "ellipsoid":
            self._build_kernel_inputs()
        self.time = 0.0
        self.resets = 0
        self.last_reset_reason = ""
        self._initial_state = p.saveState(physicsClientId=c)

    def _make_object(self):
        p, c = self.p, self.client
        o = self.obj_spec
        if o.shape == "box":
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(o.size), physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=list(o.size),
                                      rgbaColor=[0.3, 0.5, 0.9, 1], physicsClientId=c)
        elif o.shape == "sphere":
            col = p.createCollisionShape(p.GEOM_SPHERE, radius=o.size[0], physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_SPHERE, radius=o.size[0],
                                      rgbaColor=[0.3, 0.5, 0.9, 1], physicsClientId=c)
        else:
            raise ValueError(f"unknown object shape '{o.shape}' (box, sphere)")
        self.object = p.createMultiBody(o.mass, col, vis, basePosition=list(o.position),
                                        physicsClientId=c)
        p.changeDynamics(self.object, -1, linearDamping=0.0, angularDamping=0.0,
                         lateralFriction=self.cfg.contact.friction, physicsClientId=c)
        if self.cfg.contact_model == "ellipsoid":
            for i in range(-1, p.getNumJoints(self.hand, physicsClientId=c)):
                p.setCollisionFilterPair(self.hand, self.object, i, -1, 0, physicsClientId=c)
        else:
            for i in range(-1, p.getNumJoints(self.hand, physicsClientId=c)):
                p.changeDynamics(self.hand, i, lateralFriction=self.cfg.contact.friction,
                                 physicsClientId=c)
        self.object_half = np.asarray(o.size, float)
        # Segments whose centre lies farther than this plus their largest radius from the
        # object's centre cannot touch it.
        self._object_reach = float(np.linalg.norm(self.object_half)) + 0.002
        inertia = p.getDynamicsInfo(self.object, -1, physicsClientId=c)[2]
        self._obj_inertia_min = max(1e-12, min(inertia)) if o.mass > 0 else 1.0

    # ------------------------------------------------------------------ commands
    def set_actuator_torque(self, digit: str, torque: float) -> None:
        if digit not in self.actuator_torque:
            raise KeyError(f"unknown actuator '{digit}'; actuators: {', '.join(DIGITS)}")
        self.actuator_torque[digit] = float(torque)

    def set_joint_target(self, joint: str, mode: str, position: float = 0.0,
                         velocity: float = 0.0) -> None:
        if joint not in self.driven:
            raise KeyError(f"'{joint}' is not a directly driven joint; driven: "
                           f"{', '.join(self.driven)}")
        self.targets[joint] = (mode, float(position), float(velocity))

    # ------------------------------------------------------------------ state
    def joint_states(self):
        """(position [rad], velocity [rad/s], effort [N m]) of every joint: the effort of a
        flexion joint is its bond-graph torque, of a driven joint its motor's torque."""
        st = self.p.getJointStates(self.hand, self.joint_ids, physicsClientId=self.client)
        pos = np.array([s[0] for s in st])
        vel = np.array([s[1] for s in st])
        eff = self.applied.copy()
        for k in self._driven_pos:
            eff[k] = st[k][3]
        return pos, vel, eff

    def _positions_velocities(self):
        """Joint positions [rad] and velocities [rad/s], for the step."""
        st = self.p.getJointStates(self.hand, self.joint_ids, physicsClientId=self.client)
        return np.array([s[0] for s in st]), np.array([s[1] for s in st])

    def object_pose(self):
        if self.object is None:
            return None, None
        pos, orn = self.p.getBasePositionAndOrientation(self.object, physicsClientId=self.client)
        return np.array(pos), np.array(orn)

    def reset(self) -> None:
        self.p.restoreState(self._initial_state, physicsClientId=self.client)
        p = self.p
        p.setJointMotorControlArray(self.hand, self.joint_ids, p.VELOCITY_CONTROL,
                                    forces=[0.0] * len(self.joint_ids), physicsClientId=self.client)
        self._pair_has[:] = False
        self._pair_active[:] = False
        self._obj_has[:] = False
        self.actuator_torque = {d: 0.0 for d in DIGITS}
        self.targets = {j: ("position", 0.0, 0.0) for j in self.driven}
        self._motor_sent = {}       # the motors were switched off above
        self.resets += 1

    # ------------------------------------------------------------------ step
    def step(self) -> bool:
        """One physics step; False if the state had to be reset."""
        p, c = self.p, self.client
        pos, vel = self._positions_velocities()
        torques = np.zeros(len(self.joint_ids))
        jpos = self._jpos
        links = None
        if self._steps % 5 == 0:
            links = self._link_states()
            self._update_apparent_inertia(pos, links)
        self._steps += 1
        h = self.dt
        # The paper's contact first: its forces on the phalanges enter the joints' balance.
        if self.cfg.contact_model == "ellipsoid":
            self._apply_contacts(self._link_states() if links is None else links)
        else:
            self._read_bullet_contacts()
        other = self._gravity_torque + self._contact_torque if self.cfg.balance_external \
            else self._no_torque
        # The joints' C and R elements are stiff against the phalanges' small inertia:
        # integrate them implicitly (backward Euler per joint, with its apparent inertia J
        # and the torque G of gravity and the contacts held over the step):
        #   J (w+ - w) / h = T - D w+ + G,  T = r F - k (theta - theta0),  D = b + h k,
        # which Bullet's explicit step reproduces with the applied torque
        #   tau = (T - D w - a G) / (1 + a),  a = h D / J.
        # At rest (tau = -G) that is T = -G: the equilibria are the bond graph's own; a
        # only sets how fast they are reached. Without balance_external G is taken as 0,
        # and under load the tendon is weaker by 1 + a than the bond graph says. J / 4 (a
        # with a factor 4): a safety margin for the coupling between the joints, which G
        # leaves out, and for J's change between its updates (every 5 steps).
        # All digits at once: row m of the flexion arrays is joint _flex_all[m] of digit
        # _flex_digit[m] (the per-digit bond graphs' constants side by side).
        ids = self._flex_all
        tau_a = np.array([self.actuator_torque[d] for d in self.digits])
        tendon = tau_a[self._flex_digit] / self._flex_ra          # the tendon forces F
        explicit = self._flex_r * tendon - self._flex_k * (pos[ids] - self._flex_theta0) \
            - self._flex_damp * vel[ids]
        a = 4.0 * h * self._flex_damp / self._apparent_inertia[ids]
        torques[ids] = (explicit - a * other[ids]) / (1.0 + a)
        p.setJointMotorControlArray(self.hand, self.joint_ids, p.TORQUE_CONTROL,
                                    forces=torques.tolist(), physicsClientId=c)
        self.applied = torques
        # Preshape and wrist joints: Bullet's motors (position or velocity). A motor keeps
        # its setting, so it is sent only when it changes.
        for j, (mode, q, w) in self.targets.items():
            if mode == "position":
                motor = (mode, q, abs(w) if w else self.cfg.preshape_speed)
            else:
                k = jpos[self.joint_index[j]]
                lo, hi = self._driven_range[j]
                w_eff = w if lo < pos[k] < hi or (pos[k] <= lo and w > 0) \
                    or (pos[k] >= hi and w < 0) else 0.0
                motor = (mode, 0.0, w_eff)
            if self._motor_sent.get(j) == motor:
                continue
            self._motor_sent[j] = motor
            ji = self.joint_index[j]
            limit = self.cfg.wrist_max_torque if j.startswith("wrist") \
                else self.cfg.preshape_max_torque
            if mode == "position":
                p.setJointMotorControl2(self.hand, ji, p.POSITION_CONTROL, targetPosition=q,
                                        maxVelocity=motor[2], force=limit, physicsClientId=c)
            else:
                p.setJointMotorControl2(self.hand, ji, p.VELOCITY_CONTROL,
                                        targetVelocity=motor[2], force=limit,
                                        physicsClientId=c)
        p.stepSimulation(physicsClientId=c)
        self.time += self.dt
        pos, vel = self._positions_velocities()
        reason = None
        if not np.isfinite(pos).all() or not np.isfinite(vel).all():
            reason = "non-finite joint state"
        elif not (np.abs(vel) < self.cfg.max_speed).all():
            k = int(np.argmax(np.abs(vel)))
            reason = f"{self.joint_names[k]} at {vel[k]:.0f} rad/s"
        elif self.object is not None:
            v, w = p.getBaseVelocity(self.object, physicsClientId=c)
            # False for a non-finite velocity, too.
            if not (_dot3(v, v) < 50.0 ** 2 and _dot3(w, w) < 500.0 ** 2):
                reason = "the object's velocity exploded"
        if reason:
            self.last_reset_reason = reason
            self.reset()
            return False
        return True

    def joint_names_index(self, name):
        return [j.name for j in self.model.movable_joints].index(name)

    def _link_states(self) -> np.ndarray:
        """Every link's state from one Bullet call, a row of 27 per link: centre of mass
        [0:3], its orientation [3:7], the link (URDF) frame's origin [14:17] and
        orientation [17:21], linear [21:24] and angular [24:27] velocity.

        The rotations are taken from [3:7]: the inertial frames are not rotated against
        the URDF frames (urdf.py writes rpy 0), and Bullet derives [17:21] from them with
        errors of ~1e-7 (its quaternions are off unit length by that), [3:7] to 1e-16."""
        st = self.p.getLinkStates(self.hand, self._all_links, computeLinkVelocity=1,
                                  physicsClientId=self.client)
        return np.fromiter(chain.from_iterable(chain.from_iterable(st)), float,
                           count=27 * len(st)).reshape(len(st), 27)

    def _update_apparent_inertia(self, pos, links):
        """1 / (M^-1)_ii: the inertia each joint 'feels' with the others free; and the
        gravity torque on every joint at this pose."""
        q = [float(x) for x in pos[self._dof_order]]
        n = len(q)
        M = np.fromiter(chain.from_iterable(
            self.p.calculateMassMatrix(self.hand, q, physicsClientId=self.client)), float,
            count=n * n).reshape(n, n)
        inv_diag = np.diag(np.linalg.inv(M))
        self._apparent_inertia = np.empty(len(pos))
        self._apparent_inertia[self._dof_order] = 1.0 / inv_diag
        if not self.cfg.balance_external:
            return
        # Gravity: axis_k . ((sum over the links beyond joint k of m_l c_l - M_k o_k) x g).
        com = links[:, 0:3]
        origin, axis = self._joint_axes(links)
        moment = self._subtree @ (self._link_mass[:, None] * com) \
            - (self._subtree @ self._link_mass)[:, None] * origin
        g = np.array([0.0, 0.0, -self.cfg.gravity])
        self._gravity_torque = np.einsum("ki,ki->k", axis, _cross_rows(moment, g))

    def _joint_axes(self, links, R_links=None) -> tuple[np.ndarray, np.ndarray]:
        """World origin (K, 3) and axis (K, 3) of every joint from the link states: joint
        k's frame is the URDF frame of Bullet's link joint_ids[k], its child link; the
        rotation matrices of all links, ``R_links``, are computed here if not given."""
        rows = links[self.joint_ids]
        R = _quats_to_matrices(rows[:, 3:7]) if R_links is None else R_links[self.joint_ids]
        return rows[:, 14:17], np.einsum("kij,kj->ki", R, self._axis_local)

    def _apply_contacts(self, links):
        """The paper's contact model for one step: every hand ellipsoid against the
        object, and the fingertips of neighbouring digits against each other; each
        contact's force applied to both bodies at its points."""
        if self.cfg.contact_backend == "compiled":
            rows, torque = self._contacts_compiled(links)
        else:
            rows, torque = self._contacts_numpy(links)
        self._contact_rows, self._contacts, self._contact_torque = rows, None, torque
        ij, vec, _ = rows
        if not len(ij):
            return
        p, c, hand, obj, seg_links = self.p, self.client, self.hand, self.object, self.seg_links
        for (i, j), (pa, pb, _, f) in zip(ij.tolist(), vec.tolist()):
            p.applyExternalForce(hand, seg_links[i], (-f[0], -f[1], -f[2]), pa, p.WORLD_FRAME,
                                 physicsClientId=c)
            if j < 0:
                p.applyExternalForce(obj, -1, f, pb, p.WORLD_FRAME, physicsClientId=c)
            else:
                p.applyExternalForce(hand, seg_links[j], f, pb, p.WORLD_FRAME,
                                     physicsClientId=c)

    # The compiled path: emg_hand_sim.contact_kernel on arrays set up once.
    def _build_kernel_inputs(self):
        from emg_hand_sim import contact_kernel as ck
        from emg_hand_sim.contact import _SEARCH
        self._kernel = ck
        S, P = len(self.segments), len(self.self_pairs)
        depth = max([len(ch) for ch in self.seg_chain] + [1])
        self._k_chain = np.full((S, depth, 2), -1, dtype=np.int64)
        for s_, ch in enumerate(self.seg_chain):
            for m, (jk, piv) in enumerate(ch):
                self._k_chain[s_, m] = (jk, piv)
        self._k_seg_links = np.array(self.seg_links, dtype=np.int64)
        self._k_joint_ids = np.array(self.joint_ids, dtype=np.int64)
        prm, solver = self.cfg.contact, EllipsoidPair()   # the solver's defaults
        self._k_prm = np.zeros(ck.PRM_SIZE)
        self._k_prm[[ck.PRM_STIFFNESS, ck.PRM_DAMPING, ck.PRM_FRICTION, ck.PRM_SLIP,
                     ck.PRM_H, ck.PRM_BALANCE, ck.PRM_TOL, ck.PRM_MAX_ITER]] = (
            prm.stiffness, prm.damping, prm.friction, prm.slip_velocity, self.dt,
            float(self.cfg.balance_external), solver.tol, solver.max_iter)
        self._k_obj = np.zeros(ck.OBJ_SIZE)
        if self.object is not None:
            o = self.obj_spec
            self._k_obj[ck.OBJ_PRESENT] = 1.0
            self._k_obj[ck.OBJ_SHAPE] = ck.SHAPE_BOX if o.shape == "box" else ck.SHAPE_SPHERE
            self._k_obj[ck.OBJ_HALF:ck.OBJ_HALF + 3] = np.resize(self.object_half, 3)
            self._k_obj[ck.OBJ_REACH] = self._object_reach
            self._k_obj[ck.OBJ_MASS] = o.mass
            self._k_obj[ck.OBJ_INERTIA_MIN] = self._obj_inertia_min
        self._k_search = np.ascontiguousarray(_SEARCH)
        rows = S + P          # at most one contact per segment with the object, per pair
        self._k_ij = np.zeros((rows, 2), dtype=np.int64)
        self._k_vec = np.zeros((rows, 4, 3))
        self._k_s = np.zeros((rows, 2))
        # Compile (or load from numba's cache) now rather than in the first step.
        self._contacts_compiled(self._link_states(), dry=True)

    def _contacts_compiled(self, links, dry=False):
        """The contact rows and the contacts' joint torques from the kernel; ``dry``: on
        copies of the tracked normals, which stay as they were."""
        ck, o = self._kernel, self._k_obj
        if self.object is not None:
            p, c = self.p, self.client
            opos, oquat = p.getBasePositionAndOrientation(self.object, physicsClientId=c)
            ov, ow = p.getBaseVelocity(self.object, physicsClientId=c)
            o[ck.OBJ_POS:ck.OBJ_ANG + 3] = opos + oquat + ov + ow
        state = (self._obj_u, self._obj_has, self._pair_active, self._pair_u, self._pair_has)
        if dry:             # leave the tracked state as it was
            state = tuple(x.copy() for x in state)
        obj_u, obj_has, active, pair_u, pair_has = state
        torque = np.zeros(len(self.joint_ids))
        n = ck.find_contacts(links, self._k_seg_links, self.seg_radii, self.seg_bound, o,
                             obj_u, obj_has, self._pair_i, self._pair_j, self._pair_bound,
                             active, pair_u, pair_has, self._apparent_inertia,
                             self._k_chain, self._k_joint_ids, self._axis_local, self._k_prm,
                             self._k_search, self._k_ij, self._k_vec, self._k_s, torque)
        return (self._k_ij[:n].copy(), self._k_vec[:n].copy(), self._k_s[:n].copy()), torque

    # The reference path: the same model vectorised in numpy (contact.py's functions).
    def _contacts_numpy(self, links):
        """Finding the contacts is vectorised over the segments; the few contacts found are
        then worked out one by one on plain floats (numpy's per-call cost would
        dominate). Returns the contact rows and the contacts' joint torques."""
        p, c = self.p, self.client
        seg = links[self.seg_links]
        R_links = _quats_to_matrices(links[:, 3:7])      # every link's rotation
        R = R_links[self.seg_links]
        centres = seg[:, 14:17] + R[:, :, 2] * self.seg_radii[:, 2:3]
        M = (R * self._seg_r2[:, None, :]) @ R.transpose(0, 2, 1)     # R diag(r^2) R^T
        found = []      # (segment a, segment b or -1 for the object, pa, pb, n, Δ)
        obj_state = None
        if self.object is not None:
            opos, oquat = p.getBasePositionAndOrientation(self.object, physicsClientId=c)
            ov, ow = p.getBaseVelocity(self.object, physicsClientId=c)
            obj_state = (opos, ov, ow)
            reach = np.linalg.norm(centres - opos, axis=1) - self.seg_bound
            near = np.flatnonzero(reach < self._object_reach)
            if near.size:
                Ro = np.array(p.getMatrixFromQuaternion(oquat)).reshape(3, 3)
                if self.obj_spec.shape == "box":
                    delta, pa, pb, n = ellipsoids_box(centres[near], M[near],
                                                      Box(opos, Ro, self.object_half))
                    for q in np.flatnonzero(delta < 0):
                        found.append((int(near[q]), -1, pa[q].tolist(), pb[q].tolist(),
                                      n[q].tolist(), float(delta[q])))
                else:
                    sph = Ellipsoid(np.array(opos), Ro, np.full(3, self.object_half[0]))
                    for k in near:
                        g = self._tracked(self._obj_u, self._obj_has, k,
                                          Ellipsoid(centres[k], R[k], self.seg_radii[k]), sph)
                        if g.delta < 0:
                            found.append((int(k), -1, g.point_a.tolist(), g.point_b.tolist(),
                                          g.normal.tolist(), float(g.delta)))
        # Self contact between digits: a vectorised lower bound of Δ along the line of
        # centres first (Δ >= |d| - sqrt(u M_i u) - sqrt(u M_j u)); the closest points
        # are solved (and then tracked) only for pairs that may be within 2 mm.
        if self.self_pairs:
            I, J = self._pair_i, self._pair_j
            d = centres[J] - centres[I]
            dn = np.sqrt(np.einsum("pi,pi->p", d, d))
            # Pairs whose bounding spheres are more than 2 mm apart are out of reach (their
            # lower bound below is larger still); the bound is computed for the others.
            lb = dn - self._pair_bound
            maybe = np.flatnonzero(lb < 0.002)
            if maybe.size:
                u = d[maybe] / dn[maybe, None]
                lb[maybe] = dn[maybe] \
                    - np.sqrt(np.einsum("pi,pij,pj->p", u, M[I[maybe]], u)) \
                    - np.sqrt(np.einsum("pi,pij,pj->p", u, M[J[maybe]], u))
            for q in np.flatnonzero((lb < 0.002) | self._pair_active):
                i, j = int(I[q]), int(J[q])
                if lb[q] >= 0.002:
                    self._pair_has[q] = False
                    self._pair_active[q] = False
                    continue
                self._pair_active[q] = True
                g = self._tracked(self._pair_u, self._pair_has, q,
                                  Ellipsoid(centres[i], R[i], self.seg_radii[i]),
                                  Ellipsoid(centres[j], R[j], self.seg_radii[j]))
                if g.delta < 0:
                    found.append((i, j, g.point_a.tolist(), g.point_b.tolist(),
                                  g.normal.tolist(), float(g.delta)))
        if not found:
            return _no_contacts(), np.zeros(len(self.joint_ids))
        return self._contact_forces_numpy(found, seg, obj_state, links, R_links)

    @staticmethod
    def _tracked(us, has, k, ei, ej):
        """EllipsoidPair.solve from the tracked normal us[k] (if has[k]), stored back."""
        tr = EllipsoidPair()
        tr.u = us[k].copy() if has[k] else None
        g = tr.solve(ei, ej)
        us[k], has[k] = tr.u, True
        return g

    def _contact_forces_numpy(self, found, seg, obj_state, links, R_links):
        """The viscoelastic force of each contact (:func:`contact.viscoelastic_force`) and
        the contacts' torques on the joints."""
        prm, h = self.cfg.contact, self.dt
        frame, com = seg[:, 14:17].tolist(), seg[:, 0:3].tolist()
        lin, ang = seg[:, 21:24].tolist(), seg[:, 24:27].tolist()
        J = self._apparent_inertia.tolist()
        torque = [0.0] * len(self.joint_ids)
        # The contacts' torques on the joints, for the joints' implicit integration: only
        # if some contact is on a segment that a joint moves (not the palm's alone).
        balance = self.cfg.balance_external and any(
            self.seg_chain[i] or (j >= 0 and self.seg_chain[j]) for i, j, *_ in found)
        if balance:
            origin, axis = (x.tolist() for x in self._joint_axes(links, R_links))
        rows = []
        for i, j, pa, pb, n, delta in found:
            va = _add3(lin[i], _cross3(ang[i], _sub3(pa, com[i])))
            if j < 0:
                opos, ov, ow = obj_state
                vb = _add3(ov, _cross3(ow, _sub3(pb, opos)))
            else:
                vb = _add3(lin[j], _cross3(ang[j], _sub3(pb, com[j])))
            v_rel = _sub3(vb, va)
            fn, ft = viscoelastic_force(delta, n, v_rel, prm)
            if fn <= 0:
                continue
            # Stiff penalty springs on light phalanges: integrate the normal spring-damper
            # implicitly (backward Euler along the normal with the pair's effective mass
            # m): the force becomes F / (1 + h (c + h k) / m). Exact for one mass on a
            # spring. 1 / m: the mobility the joints between each segment and the palm
            # give its contact point, sum of lever^2 / J over them (J each joint's
            # apparent inertia; 0 for segments fixed to the palm).
            inv_m = sum((_dot3(_sub3(pa, frame[piv]), _sub3(pa, frame[piv])) + 1e-8) / J[jk]
                        for jk, piv in self.seg_chain[i])
            if j >= 0:
                inv_m += sum((_dot3(_sub3(pb, frame[piv]), _sub3(pb, frame[piv])) + 1e-8)
                             / J[jk] for jk, piv in self.seg_chain[j])
            elif self.obj_spec.mass > 0:
                # The object's translation and (conservatively) its rotation about its
                # least principal moment.
                rxn = _cross3(_sub3(pb, obj_state[0]), n)
                inv_m += 1.0 / self.obj_spec.mass + _dot3(rxn, rxn) / self._obj_inertia_min
            scale = 1.0 / (1.0 + h * (prm.damping + h * prm.stiffness) * inv_m)
            fn *= scale
            # Friction: the regularised Coulomb law is a stiff damper at low slip speeds
            # (mu F_n / v_s); it may at most stop the tangential slip within the step.
            v_n = _dot3(n, v_rel)
            vt = (v_rel[0] - v_n * n[0], v_rel[1] - v_n * n[1], v_rel[2] - v_n * n[2])
            slip = math.sqrt(_dot3(vt, vt))
            ft_max = slip / (h * max(inv_m, 1e-9))
            ft_norm = math.sqrt(_dot3(ft, ft)) * scale
            ft_scale = scale * (ft_max / ft_norm if ft_norm > ft_max else 1.0)
            f = (fn * n[0] + ft_scale * ft[0], fn * n[1] + ft_scale * ft[1],
                 fn * n[2] + ft_scale * ft[2])                   # on b; -f on segment a
            minus_f = (-f[0], -f[1], -f[2])
            if balance:
                # The contact's torques on the joints between each segment and the palm:
                # axis . ((point - joint origin) x force).
                for jk, _ in self.seg_chain[i]:
                    torque[jk] += _dot3(axis[jk], _cross3(_sub3(pa, origin[jk]), minus_f))
                if j >= 0:
                    for jk, _ in self.seg_chain[j]:
                        torque[jk] += _dot3(axis[jk], _cross3(_sub3(pb, origin[jk]), f))
            rows.append((i, j, pa, pb, n, f, delta, fn))
        if not rows:
            return _no_contacts(), np.array(torque)
        ij = np.array([r[:2] for r in rows], dtype=np.int64)
        vec = np.array([r[2:6] for r in rows], dtype=float)
        sv = np.array([r[6:] for r in rows], dtype=float)
        return (ij, vec, sv), np.array(torque)

    @property
    def contacts(self) -> list[ContactRecord]:
        """The contacts of the last step, hand segment (a) against the object or another
        segment (b); force on b [N]."""
        if self._contacts is None:
            ij, vec, sv = self._contact_rows
            self._contacts = [
                ContactRecord(self.segments[i].name,
                              self.obj_spec.name if j < 0 else self.segments[j].name,
                              pa, pb, n, float(delta), float(fn), f)
                for (i, j), (pa, pb, n, f), (delta, fn) in zip(ij.tolist(), vec, sv)]
        return self._contacts

    def _read_bullet_contacts(self):
        self._contacts = []
        if self.object is None:
            return
        link_names = {v: k for k, v in self.link_index.items()}
        for cp in self.p.getContactPoints(self.hand, self.object, physicsClientId=self.client):
            n = -np.array(cp[7])                 # Bullet's normal is on B towards A
            fn = cp[9]
            f = fn * n
            self._contacts.append(ContactRecord(link_names.get(cp[3], "?"), self.obj_spec.name,
                                               np.array(cp[5]), np.array(cp[6]), n, cp[8], fn, f))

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

    def close(self):
        try:
            self.p.disconnect(physicsClientId=self.client)
        except Exception:
            pass
        self._tmp.cleanup()

    # ------------------------------------------------------------------ pictures
    def render(self, path, width: int = 640, height: int = 480, target=(0.1, 0.0, 0.0),
               distance: float = 0.35, yaw: float = 50.0, pitch: float = -35.0) -> Path:
        """An offscreen PNG from PyBullet's CPU renderer (TinyRenderer: no display, no GPU)."""
        p = self.p
        view = p.computeViewMatrixFromYawPitchRoll(target, distance, yaw, pitch, 0, 2,
                                                   physicsClientId=self.client)
        proj = p.computeProjectionMatrixFOV(45, width / height, 0.01, 5.0,
                                            physicsClientId=self.client)
        _, _, rgba, _, _ = p.getCameraImage(width, height, view, proj,
                                            renderer=p.ER_TINY_RENDERER,
                                            physicsClientId=self.client)
        img = np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3]
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        plt.imsave(path, img)
        return path


def _no_contacts():
    """No contact rows: (segment, other body) (0, 2); points on a and b, normal, force on
    b (0, 4, 3); Δ and normal force (0, 2)."""
    return np.zeros((0, 2), dtype=np.int64), np.zeros((0, 4, 3)), np.zeros((0, 2))


def _sub3(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _add3(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross3(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _cross_rows(a, b):
    """Row-wise cross product of arrays of 3-vectors (..., 3)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


# Rotation matrices from unit quaternions (x, y, z, w), entry by entry:
# R_rc = c0 + c1 (q_a q_b + sign q_c q_d), e.g. R_00 = 1 - 2 (y y + z z), R_01 = 2 (x y - z w).
_X, _Y, _Z, _W = range(4)
_QUAT_TERMS = [  # (c0, c1, a, b, sign, c, d) for R_00, R_01, ..., R_22
    (1, -2, _Y, _Y, 1, _Z, _Z), (0, 2, _X, _Y, -1, _Z, _W), (0, 2, _X, _Z, 1, _Y, _W),
    (0, 2, _X, _Y, 1, _Z, _W), (1, -2, _X, _X, 1, _Z, _Z), (0, 2, _Y, _Z, -1, _X, _W),
    (0, 2, _X, _Z, -1, _Y, _W), (0, 2, _Y, _Z, 1, _X, _W), (1, -2, _X, _X, 1, _Y, _Y)]
_Q_C0, _Q_C1, _Q_A, _Q_B, _Q_SIGN, _Q_C, _Q_D = (np.array(col) for col in zip(*_QUAT_TERMS))
_Q_AB = 4 * _Q_A + _Q_B
_Q_CD = 4 * _Q_C + _Q_D


def _quats_to_matrices(q: np.ndarray) -> np.ndarray:
    """(K, 3, 3) rotation matrices of K unit quaternions (K, 4), PyBullet's x, y, z, w."""
    prod = (q[:, :, None] * q[:, None, :]).reshape(len(q), 16)    # q_a q_b
    R = _Q_C0 + _Q_C1 * (prod[:, _Q_AB] + _Q_SIGN * prod[:, _Q_CD])
    return R.reshape(len(q), 3, 3)
