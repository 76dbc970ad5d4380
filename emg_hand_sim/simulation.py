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
from pathlib import Path

import numpy as np

from emg_hand_sim.bond_graph import hand_bond_graphs
from emg_hand_sim.contact import ContactParameters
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
        # Digits and their bond graphs.
        self.digits = hand_bond_graphs(self.model)
        self.flex_ids = {d: [self.joint_index[j] for j in bg.joints] for d, bg in self.digits.items()}
        self.driven = [j for j in self.model.preshape_joints()]
        self.segments = list(self.model.segments.values())
        self.seg_links = [self.link_index[s.name] for s in self.segments]
        self.seg_radii = np.array([s.radii for s in self.segments])
        self.seg_bound = self.seg_radii.max(axis=1)
        # The joint each segment turns about (its parent joint), for the contact's
        # effective mass; None for segments fixed to the palm.
        # For each segment: the movable joints between it and the palm, each with the
        # segment whose frame sits on that joint's axis (for the lever to a contact).
        parent_joint = {j.child: j for j in self.model.joints}
        seg_idx = {s_.name: k for k, s_ in enumerate(self.segments)}
        self.seg_chain = []
        for s_ in self.segments:
            chain, link = [], s_.name
            pivot = seg_idx.get(link)
            while link in parent_joint:
                j = parent_joint[link]
                if j.name in self.joint_index and not j.name.startswith("wrist"):
                    if link in seg_idx:
                        pivot = seg_idx[link]
                    chain.append((self.joint_names_index(j.name), pivot))
                link = j.parent
            self.seg_chain.append(chain)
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
        from emg_hand_sim.contact import EllipsoidPair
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
        self._pair_track = {pr: EllipsoidPair() for pr in self.self_pairs}
        self._pair_i = np.array([a for a, _ in self.self_pairs], dtype=int)
        self._pair_j = np.array([b for _, b in self.self_pairs], dtype=int)
        self._pair_active = np.zeros(len(self.self_pairs), dtype=bool)
        self._obj_track = {}
        self.contacts: list[ContactRecord] = []
        self.applied = np.zeros(len(self.joint_ids))
        self._jpos = dict(zip(self.joint_ids, range(len(self.joint_ids))))
        self._flex_pos = {d: [self._jpos[i] for i in self.flex_ids[d]] for d in self.digits}
        self._driven_pos = [self._jpos[self.joint_index[j]] for j in self.driven]
        self._steps = 0
        self._apparent_inertia = np.ones(len(self.joint_ids))
        # Bullet's degrees of freedom in joint-index order, as positions into ours.
        self._dof_order = np.argsort(self.joint_ids)
        # Joint axes in their child links' frames, for the contacts' joint torques.
        self._axis_local = np.array([p.getJointInfo(self.hand, i, physicsClientId=c)[13]
                                     for i in self.joint_ids], dtype=float)
        self._joint_frames = None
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
        for t in self._pair_track.values():
            t.u = None
        self._pair_active[:] = False
        self._obj_track = {}
        self.actuator_torque = {d: 0.0 for d in DIGITS}
        self.targets = {j: ("position", 0.0, 0.0) for j in self.driven}
        self.resets += 1

    # ------------------------------------------------------------------ step
    def step(self) -> bool:
        """One physics step; False if the state had to be reset."""
        p, c = self.p, self.client
        pos, vel, _ = self.joint_states()
        torques = np.zeros(len(self.joint_ids))
        jpos = self._jpos
        if self._steps % 5 == 0:
            self._update_apparent_inertia(pos)
        self._steps += 1
        h = self.dt
        # The paper's contact first: its forces on the phalanges enter the joints' balance.
        if self.cfg.contact_model == "ellipsoid":
            self._apply_contacts()
        else:
            self._read_bullet_contacts()
        other = self._gravity_torque + self._contact_torque if self.cfg.balance_external \
            else self._no_torque
        for d, bg in self.digits.items():
            ids = self._flex_pos[d]
            # The joints' C and R elements are stiff against the phalanges' small inertia:
            # integrate them implicitly (backward Euler per joint, with its apparent
            # inertia J and the torque G of gravity and the contacts held over the step):
            #   J (w+ - w) / h = T - D w+ + G,  T = r F - k (theta - theta0),  D = b + h k,
            # which Bullet's explicit step reproduces with the applied torque
            #   tau = (T - D w - a G) / (1 + a),  a = h D / J.
            # At rest (tau = -G) that is T = -G: the equilibria are the bond graph's own;
            # a only sets how fast they are reached. Without balance_external G is taken
            # as 0, and under load the tendon is weaker by 1 + a than the bond graph says
            # (README, the hand simulator's known limit). J / 4 (a with a factor 4): a
            # safety margin for the coupling between the joints, which G leaves out, and
            # for J's change between its updates (every 5 steps).
            damp = bg.b + h * bg.k
            explicit = (bg.r * bg.tendon_force(self.actuator_torque[d])
                        - bg.k * (pos[ids] - bg.theta0) - damp * vel[ids])
            a = 4.0 * h * damp / self._apparent_inertia[ids]
            torques[ids] = (explicit - a * other[ids]) / (1.0 + a)
        ids_t = list(self.joint_ids)
        p.setJointMotorControlArray(self.hand, ids_t, p.TORQUE_CONTROL, forces=list(torques),
                                    physicsClientId=c)
        self.applied = torques
        # Preshape and wrist joints: Bullet's motors (position or velocity).
        for j, (mode, q, w) in self.targets.items():
            ji = self.joint_index[j]
            k = jpos[ji]
            limit = self.cfg.wrist_max_torque if j.startswith("wrist") \
                else self.cfg.preshape_max_torque
            if mode == "position":
                speed = abs(w) if w else self.cfg.preshape_speed
                p.setJointMotorControl2(self.hand, ji, p.POSITION_CONTROL, targetPosition=q,
                                        maxVelocity=speed, force=limit, physicsClientId=c)
            else:
                jl = self.model.joint(j)
                w_eff = w if jl.lower < pos[k] < jl.upper or (pos[k] <= jl.lower and w > 0) \
                    or (pos[k] >= jl.upper and w < 0) else 0.0
                p.setJointMotorControl2(self.hand, ji, p.VELOCITY_CONTROL, targetVelocity=w_eff,
                                        force=limit, physicsClientId=c)
        p.stepSimulation(physicsClientId=c)
        self.time += self.dt
        pos, vel, _ = self.joint_states()
        obj_ok = True
        if self.object is not None:
            v, w = p.getBaseVelocity(self.object, physicsClientId=c)
            obj_ok = np.all(np.isfinite(v)) and np.linalg.norm(v) < 50 and np.linalg.norm(w) < 500
        reason = None
        if not np.all(np.isfinite(pos)) or not np.all(np.isfinite(vel)):
            reason = "non-finite joint state"
        elif np.any(np.abs(vel) >= self.cfg.max_speed):
            k = int(np.argmax(np.abs(vel)))
            reason = f"{self.joint_names[k]} at {vel[k]:.0f} rad/s"
        elif not obj_ok:
            reason = "the object's velocity exploded"
        if reason:
            self.last_reset_reason = reason
            self.reset()
            return False
        return True

    def joint_names_index(self, name):
        return [j.name for j in self.model.movable_joints].index(name)

    def _inv_mass_at(self, k: int, point: np.ndarray) -> float:
        """1 / effective mass [1/kg] of hand segment k at a contact point: the mobility
        the joints between it and the palm give the point, sum of lever^2 / J over them
        (J each joint's apparent inertia; 0 for segments fixed to the palm)."""
        inv = 0.0
        for jk, pivot in self.seg_chain[k]:
            lever2 = float(np.sum((point - self._frame_pos[pivot]) ** 2)) + 1e-8
            inv += lever2 / self._apparent_inertia[jk]
        return inv

    def _update_apparent_inertia(self, pos):
        """1 / (M^-1)_ii: the inertia each joint 'feels' with the others free; and the
        gravity torque on every joint at this pose."""
        q = [float(x) for x in pos[self._dof_order]]
        M = np.array(self.p.calculateMassMatrix(self.hand, q, physicsClientId=self.client))
        inv_diag = np.diag(np.linalg.inv(M))
        self._apparent_inertia = np.empty(len(pos))
        self._apparent_inertia[self._dof_order] = 1.0 / inv_diag
        if not self.cfg.balance_external:
            return
        # Gravity: axis_k . ((sum over the links beyond joint k of m_l c_l - M_k o_k) x g).
        st = self.p.getLinkStates(self.hand, self._all_links, physicsClientId=self.client)
        com = np.array([s_[0] for s_ in st])
        origin, axis = self._joint_axes([st[r] for r in self.joint_ids])
        moment = self._subtree @ (self._link_mass[:, None] * com) \
            - (self._subtree @ self._link_mass)[:, None] * origin
        g = np.array([0.0, 0.0, -self.cfg.gravity])
        self._gravity_torque = np.einsum("ki,ki->k", axis, np.cross(moment, g))

    def _link_frames(self):
        states = self.p.getLinkStates(self.hand, self.seg_links, computeLinkVelocity=1,
                                      physicsClientId=self.client)
        # Link frame (URDF frame) position/orientation: indices 4, 5; velocities 6, 7.
        pos = np.array([s[4] for s in states])
        quat = np.array([s[5] for s in states])
        lin = np.array([s[6] for s in states])      # of the centre of mass
        ang = np.array([s[7] for s in states])
        com = np.array([s[0] for s in states])
        R = _quats_to_matrices(quat)
        centres = pos + R[:, :, 2] * self.seg_radii[:, 2:3]
        self._frame_pos = pos
        return centres, R, lin, ang, com

    def _apply_contacts(self):
        p, c = self.p, self.client
        prm = self.cfg.contact
        self.contacts = []
        self._contact_torque = np.zeros(len(self.joint_ids))
        self._joint_frames = None
        centres, R, lin, ang, com = self._link_frames()
        if self.object is not None:
            opos, oquat = p.getBasePositionAndOrientation(self.object, physicsClientId=c)
            ov, ow = p.getBaseVelocity(self.object, physicsClientId=c)
            opos, ov, ow = np.array(opos), np.array(ov), np.array(ow)
            self._obj_pos = opos
            Ro = _quats_to_matrices(np.array([oquat]))[0]
            reach = np.linalg.norm(centres - opos, axis=1) - self.seg_bound
            near = np.flatnonzero(reach < np.linalg.norm(self.object_half) + 0.002)
            if near.size:
                if self.obj_spec.shape == "box":
                    geo = _ellipsoids_vs_box(centres[near], R[near], self.seg_radii[near],
                                             opos, Ro, self.object_half)
                else:
                    geo = []
                    from emg_hand_sim.contact import Ellipsoid, EllipsoidPair
                    sph = Ellipsoid(opos, Ro, np.full(3, self.object_half[0]))
                    for k in near:
                        tr = self._obj_track.setdefault(k, EllipsoidPair())
                        g = tr.solve(Ellipsoid(centres[k], R[k], self.seg_radii[k]), sph)
                        geo.append((g.delta, g.point_a, g.point_b, g.normal))
                for k, (delta, pa, pb, n) in zip(near, geo):
                    if delta >= 0:
                        continue
                    va = lin[k] + _cross(ang[k], pa - com[k])
                    vb = ov + _cross(ow, pb - opos)
                    self._apply_pair(k, None, pa, pb, n, delta, vb - va, prm, vb_body=self.object)
        # Self contact between digits: a vectorised lower bound of Δ along the line of
        # centres first (Δ >= |d| - sqrt(u M_i u) - sqrt(u M_j u)); the closest points
        # are solved (and then tracked) only for pairs that may be within 2 mm.
        if self.self_pairs:
            from emg_hand_sim.contact import Ellipsoid
            I, J = self._pair_i, self._pair_j
            d = centres[J] - centres[I]
            dn = np.linalg.norm(d, axis=1)
            u = d / dn[:, None]
            M = np.einsum("kij,kj,klj->kil", R, self.seg_radii ** 2, R)
            si = np.sqrt(np.einsum("pi,pij,pj->p", u, M[I], u))
            sj = np.sqrt(np.einsum("pi,pij,pj->p", u, M[J], u))
            lb = dn - si - sj
            for q in np.flatnonzero((lb < 0.002) | self._pair_active):
                i, j = int(I[q]), int(J[q])
                tr = self._pair_track[(i, j)]
                if lb[q] >= 0.002:
                    tr.u = None
                    self._pair_active[q] = False
                    continue
                self._pair_active[q] = True
                g = tr.solve(Ellipsoid(centres[i], R[i], self.seg_radii[i]),
                             Ellipsoid(centres[j], R[j], self.seg_radii[j]))
                if g.delta >= 0:
                    continue
                va = lin[i] + _cross(ang[i], g.point_a - com[i])
                vb = lin[j] + _cross(ang[j], g.point_b - com[j])
                self._apply_pair(i, j, g.point_a, g.point_b, g.normal, g.delta, vb - va, prm)

    def _apply_pair(self, i, j, pa, pb, n, delta, v_rel, prm, vb_body=None):
        from emg_hand_sim.contact import ContactGeometry, contact_force
        p, c = self.p, self.client
        fn, f = contact_force(ContactGeometry(delta, pa, pb, n), v_rel, prm)
        if fn <= 0:
            return
        # Stiff penalty springs on light phalanges: integrate the normal spring-damper
        # implicitly (backward Euler along the normal with the pair's effective mass m):
        # the force becomes F / (1 + h (c + h k) / m). Exact for one mass on a spring.
        inv_m = self._inv_mass_at(i, pa)
        if j is None:
            if self.obj_spec.mass > 0:
                # The object's translation and (conservatively) its rotation about its
                # least principal moment.
                rxn = _cross(pb - self._obj_pos, n)
                inv_m += 1.0 / self.obj_spec.mass + float(rxn @ rxn) / self._obj_inertia_min
        else:
            inv_m += self._inv_mass_at(j, pb)
        h = self.dt
        scale = 1.0 / (1.0 + h * (prm.damping + h * prm.stiffness) * inv_m)
        ft = f - fn * n
        fn = fn * scale
        # Friction: the regularised Coulomb law is a stiff damper at low slip speeds
        # (mu F_n / v_s); it may at most stop the tangential slip within the step.
        vt = v_rel - float(n @ v_rel) * n
        ft_max = float(np.linalg.norm(vt)) / (h * max(inv_m, 1e-9))
        ft_norm = float(np.linalg.norm(ft)) * scale
        if ft_norm > ft_max:
            ft = ft * (ft_max / max(ft_norm, 1e-300)) * scale
        else:
            ft = ft * scale
        f = fn * n + ft
        p.applyExternalForce(self.hand, self.seg_links[i], list(-f), list(pa), p.WORLD_FRAME,
                             physicsClientId=c)
        if self.cfg.balance_external:
            self._add_joint_torques(i, pa, -f)
            if j is not None:
                self._add_joint_torques(j, pb, f)
        if j is None:
            p.applyExternalForce(vb_body, -1, list(f), list(pb), p.WORLD_FRAME, physicsClientId=c)
            name_b = self.obj_spec.name
        else:
            p.applyExternalForce(self.hand, self.seg_links[j], list(f), list(pb), p.WORLD_FRAME,
                                 physicsClientId=c)
            name_b = self.segments[j].name
        self.contacts.append(ContactRecord(self.segments[i].name, name_b, pa, pb, n, float(delta),
                                           fn, f))

    def _joint_axes(self, states) -> tuple[np.ndarray, np.ndarray]:
        """World origin (K, 3) and axis (K, 3) of every joint from the link states of the
        joints' child links (joint k's frame is that of Bullet's link joint_ids[k])."""
        origin = np.array([s_[4] for s_ in states])
        R = _quats_to_matrices(np.array([s_[1] for s_ in states]))
        return origin, np.einsum("kij,kj->ki", R, self._axis_local)

    def _add_joint_torques(self, k: int, point: np.ndarray, force: np.ndarray) -> None:
        """Add the torques [N m] of ``force`` at ``point`` on segment k to the joints
        between it and the palm: axis . ((point - joint origin) x force)."""
        if self._joint_frames is None:
            self._joint_frames = self._joint_axes(
                self.p.getLinkStates(self.hand, self.joint_ids, physicsClientId=self.client))
        origin, axis = self._joint_frames
        for jk, _ in self.seg_chain[k]:
            self._contact_torque[jk] += float(axis[jk] @ _cross(point - origin[jk], force))

    def _read_bullet_contacts(self):
        self.contacts = []
        if self.object is None:
            return
        link_names = {v: k for k, v in self.link_index.items()}
        for cp in self.p.getContactPoints(self.hand, self.object, physicsClientId=self.client):
            n = -np.array(cp[7])                 # Bullet's normal is on B towards A
            fn = cp[9]
            f = fn * n
            self.contacts.append(ContactRecord(link_names.get(cp[3], "?"), self.obj_spec.name,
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


def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _quats_to_matrices(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    R = np.empty((q.shape[0], 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z)
    R[:, 0, 1] = 2 * (x * y - z * w)
    R[:, 0, 2] = 2 * (x * z + y * w)
    R[:, 1, 0] = 2 * (x * y + z * w)
    R[:, 1, 1] = 1 - 2 * (x * x + z * z)
    R[:, 1, 2] = 2 * (y * z - x * w)
    R[:, 2, 0] = 2 * (x * z - y * w)
    R[:, 2, 1] = 2 * (y * z + x * w)
    R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def _ellipsoids_vs_box(centres, R, radii, box_c, box_R, half):
    """Vectorised ellipsoid-box contact (see :func:`emg_hand_sim.contact.ellipsoid_box`):
    for each ellipsoid, the face with the largest signed distance."""
    normals = np.concatenate([box_R.T, -box_R.T])            # (6, 3): +x, +y, +z, -x, -y, -z
    offsets = normals @ box_c + np.concatenate([half, half])  # n.y = d
    # M_k = R_k diag(r^2) R_k^T; support point in direction -n: x = c - M n / sqrt(n M n).
    M = np.einsum("kij,kj,klj->kil", R, radii ** 2, R)
    Mn = np.einsum("kij,fj->kfi", M, normals)                 # (K, 6, 3)
    s = np.sqrt(np.einsum("kfi,fi->kf", Mn, normals))
    x = centres[:, None, :] - Mn / s[:, :, None]
    delta = np.einsum("kfi,fi->kf", x, normals) - offsets[None, :]
    best = np.argmax(delta, axis=1)
    out = []
    for k, f in enumerate(best):
        d = float(delta[k, f])
        pa = x[k, f]
        n = normals[f]
        out.append((d, pa, pa - d * n, -n))
    return out
