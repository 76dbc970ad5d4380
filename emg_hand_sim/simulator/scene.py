"""The simulator's world on PyBullet: the hand's multibody, the test object, the table.

The hand is loaded at its mount on the forearm, palm up: the hand's z axis (towards the
fingertips) is the world's +x, the palmar normal the world's +z, the thumb towards +y (the
arm carries the forearm from there, ``HandSimulation.set_base``). The test object
(a box, or a sphere) starts just above the fingers and falls onto them; a table under
the hand catches a dropped object (Bullet's contact; the hand's contact with the table is
the paper's ellipsoid-plane law, in the model), and fixtures on it (a test's walls) are
fixed boxes the object meets in Bullet.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from emg_hand_sim.hand.model import HandModel
from emg_hand_sim.simulator.geometry import quat_from_matrix

HAND_ROTATION = np.array([[0.0, 0.0, 1.0],    # columns: hand x, y, z in world coordinates
                          [1.0, 0.0, 0.0],
                          [0.0, 1.0, 0.0]])
SOLVER_ITERATIONS = 20
TABLE_HALF = (0.3, 0.3, 0.01)                 # [m] half extents of the table
TABLE_CENTRE = (0.1, 0.0)                      # [m] the table's centre in x and y
OBJECT_COLOUR = (0.3, 0.5, 0.9, 1.0)
TABLE_COLOUR = (0.75, 0.75, 0.7, 1.0)


@dataclass
class ObjectSpec:
    """The test object: its shape, size, mass and initial pose."""

    shape: str = "box"                      # "box" or "sphere"
    size: tuple = (0.02, 0.025, 0.015)      # [m] box half extents, or (radius,) for a sphere
    mass: float = 0.05                      # [kg]
    position: tuple = (0.065, 0.0, 0.028)   # [m] initial centre, world: on the palm
    name: str = "object"


@dataclass
class BulletHand:
    """The hand's multibody in Bullet and how its joints and links are numbered."""

    id: int                    # its Bullet body id
    joint_index: dict          # joint name -> Bullet joint index
    link_index: dict           # link name -> Bullet link index (forearm: -1)
    joint_names: list          # the movable joints, in the hand model's order
    joint_ids: list            # their Bullet indices


def start_world(pb, client: int, dt: float, gravity: float) -> None:
    """An empty world at time step ``dt`` [s] under ``gravity`` [m/s^2] along -z."""
    pb.resetSimulation(physicsClientId=client)
    pb.setTimeStep(dt, physicsClientId=client)
    pb.setGravity(0, 0, -gravity, physicsClientId=client)
    pb.setPhysicsEngineParameter(numSolverIterations=SOLVER_ITERATIONS, physicsClientId=client)


def load_hand(pb, client: int, urdf, model: HandModel) -> BulletHand:
    """The hand's URDF as a fixed multibody, torque-controlled, without damping."""
    hand = pb.loadURDF(str(urdf), basePosition=[0, 0, 0],
                       baseOrientation=quat_from_matrix(HAND_ROTATION), useFixedBase=True,
                       flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
    joint_index, link_index = {}, {"forearm": -1}
    for i in range(pb.getNumJoints(hand, physicsClientId=client)):
        info = pb.getJointInfo(hand, i, physicsClientId=client)
        link_index[info[12].decode()] = i
        if info[2] == pb.JOINT_REVOLUTE:
            joint_index[info[1].decode()] = i
    names = [j.name for j in model.movable_joints]
    bullet_hand = BulletHand(hand, joint_index, link_index, names,
                             [joint_index[j] for j in names])
    release_motors(pb, client, bullet_hand)
    for i in range(-1, pb.getNumJoints(hand, physicsClientId=client)):
        pb.changeDynamics(hand, i, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0,
                          physicsClientId=client)
        # The links' rotations are read from their inertial frames (link states): those
        # must not be rotated against the URDF frames.
        orn = pb.getDynamicsInfo(hand, i, physicsClientId=client)[4]
        if max(abs(a - b) for a, b in zip(orn, (0.0, 0.0, 0.0, 1.0))) > 1e-12:
            raise ValueError(f"link {i}: inertial frame rotated against its URDF frame")
    return bullet_hand


def release_motors(pb, client: int, hand: BulletHand) -> None:
    """Torque control everywhere: switch off Bullet's default velocity motors."""
    pb.setJointMotorControlArray(hand.id, hand.joint_ids, pb.VELOCITY_CONTROL,
                                 forces=[0.0] * len(hand.joint_ids), physicsClientId=client)


def _hand_links(pb, client: int, hand: BulletHand | None):
    """The hand's links (the base as -1); none where the world holds no hand."""
    if hand is None:
        return range(0)
    return range(-1, pb.getNumJoints(hand.id, physicsClientId=client))


def make_object(pb, client: int, hand: BulletHand | None, spec: ObjectSpec, friction: float,
                bullet_contact: bool) -> int:
    """The test object; with ``bullet_contact`` False the hand (if in this world) does not
    collide with it in Bullet (the paper's contact model acts instead)."""
    if spec.shape == "box":
        shape = dict(shapeType=pb.GEOM_BOX, halfExtents=list(spec.size))
    elif spec.shape == "sphere":
        shape = dict(shapeType=pb.GEOM_SPHERE, radius=spec.size[0])
    else:
        raise ValueError(f"unknown object shape '{spec.shape}' (box, sphere)")
    col = pb.createCollisionShape(physicsClientId=client, **shape)
    vis = pb.createVisualShape(rgbaColor=list(OBJECT_COLOUR), physicsClientId=client, **shape)
    obj = pb.createMultiBody(spec.mass, col, vis, basePosition=list(spec.position),
                             physicsClientId=client)
    pb.changeDynamics(obj, -1, linearDamping=0.0, angularDamping=0.0,
                      lateralFriction=friction, physicsClientId=client)
    for i in _hand_links(pb, client, hand):
        if bullet_contact:
            pb.changeDynamics(hand.id, i, lateralFriction=friction, physicsClientId=client)
        else:
            pb.setCollisionFilterPair(hand.id, obj, i, -1, 0, physicsClientId=client)
    return obj


def object_state(pb, client: int, obj: int) -> tuple:
    """The object's position, orientation (x, y, z, w), velocity and angular velocity in
    Bullet's world."""
    return (*pb.getBasePositionAndOrientation(obj, physicsClientId=client),
            *pb.getBaseVelocity(obj, physicsClientId=client))


def object_min_inertia(pb, client: int, obj: int, mass: float) -> float:
    """The object's least principal moment of inertia [kg m^2] (1 for a massless one)."""
    inertia = pb.getDynamicsInfo(obj, -1, physicsClientId=client)[2]
    return max(1e-12, min(inertia)) if mass > 0 else 1.0


def table_top(height: float) -> tuple:
    """The table's top as the contact model takes it: its height [m] and its edges (x
    min, x max, y min, y max) [m]."""
    (x, y), (hx, hy, _) = TABLE_CENTRE, TABLE_HALF
    return (float(height), x - hx, x + hx, y - hy, y + hy)


def make_world(pb, client: int, hand: BulletHand | None, spec: ObjectSpec, cfg,
               bullet_contact: bool) -> tuple[int, int]:
    """The object, the table at ``cfg.table_height`` and ``cfg.fixtures`` (a
    :class:`~emg_hand_sim.simulator.sim_config.SimConfig`) in ``client``'s world; the
    object's and the table's body ids."""
    obj = make_object(pb, client, hand, spec, cfg.contact.friction, bullet_contact)
    table = make_table(pb, client, hand, cfg.table_height)
    for centre, half in cfg.fixtures:
        make_fixture(pb, client, hand, centre, half)
    return obj, table


def pose_picture(pb, client: int, hand: BulletHand, chain, data, q, pictured_object,
                 obj) -> None:
    """Pose the hand's multibody in its own ``client`` as the model has it: the base where
    the chain's ``data`` puts it, the joints at ``q``, and the object (its state ``obj``,
    if any) as ``pictured_object``."""
    pb.resetBasePositionAndOrientation(hand.id, data.base_pos + data.base_rot @ chain.base_com,
                                       quat_from_matrix(data.base_rot), physicsClientId=client)
    pb.resetJointStatesMultiDof(hand.id, hand.joint_ids, [[float(x)] for x in q],
                                physicsClientId=client)
    if obj is not None:
        pb.resetBasePositionAndOrientation(pictured_object, obj[0], obj[1],
                                           physicsClientId=client)


def make_fixture(pb, client: int, hand: BulletHand | None, centre, half) -> int:
    """A fixed box on the table (a wall, a partition) at ``centre`` with ``half`` extents
    [m], which the hand (if in this world) passes through."""
    col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=list(half), physicsClientId=client)
    vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=list(half),
                               rgbaColor=list(TABLE_COLOUR), physicsClientId=client)
    box = pb.createMultiBody(0.0, col, vis, basePosition=list(centre), physicsClientId=client)
    for i in _hand_links(pb, client, hand):
        pb.setCollisionFilterPair(hand.id, box, i, -1, 0, physicsClientId=client)
    return box


def make_table(pb, client: int, hand: BulletHand | None, height: float) -> int:
    """A table whose top lies at ``height`` [m], which the hand (if in this world) passes
    through (the hand's contact with the table is the model's)."""
    col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=list(TABLE_HALF),
                                  physicsClientId=client)
    vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=list(TABLE_HALF),
                               rgbaColor=list(TABLE_COLOUR), physicsClientId=client)
    table = pb.createMultiBody(0.0, col, vis, basePosition=[*TABLE_CENTRE, height - TABLE_HALF[2]],
                               physicsClientId=client)
    for i in _hand_links(pb, client, hand):
        pb.setCollisionFilterPair(hand.id, table, i, -1, 0, physicsClientId=client)
    return table
