"""The hand's multibody as the step's two records: :class:`ChainModel`, what never changes
during a run (the links read once from the multibody PyBullet loaded from the URDF), and
:class:`ChainData`, the joints' state and every quantity the step computes from it, each
in a buffer allocated once (MuJoCo's ``mjModel`` and ``mjData``, Pinocchio's ``Model`` and
``Data``). The base (the forearm the hand is mounted on) moves as the arm carries it: its
pose, velocity and acceleration in the world are part of the data, set before each step
(:func:`set_base`), and the dynamics take them as a moving base's (its acceleration and
velocity in the joints' equations). The step's stages take these records whole, inlined
into the step's one compiled call; the kernels they call take the arrays they read
(:mod:`~emg_hand_sim.simulator.step` says why).

The chain is read from Bullet by :func:`chain_of`: each link's parent, its joint's frame in
the parent's frame, axis and type, its mass, centre of mass and principal inertia (the
inertial frames are not rotated against the links' frames, as
:func:`emg_hand_sim.simulator.scene.load_hand` checks).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from emg_hand_sim.simulator.geometry import quats_to_matrices
from emg_hand_sim.simulator.tree_ldl import joint_parents

#: Values per link in :attr:`ChainData.rows`, as ``getLinkStates`` (with velocities)
#: gives them: centre of mass [0:3] and its orientation [3:7], the centre of mass in the
#: link frame [7:10] and its orientation [10:14], the link frame's origin [14:17] and
#: orientation [17:21], the centre of mass's linear velocity [21:24] and the link's
#: angular velocity [24:27].
LINK_ROW = 27


class ChainModel(NamedTuple):
    """The multibody's constants, its L links in Bullet's link order (a parent before its
    children)."""

    parent: np.ndarray        # (L,) parent link, -1: the base
    dof: np.ndarray           # (L,) the link's joint's position among the joints, -1: fixed
    joint_pos: np.ndarray     # (L, 3) joint frame origin in the parent's link frame [m]
    joint_rot: np.ndarray     # (L, 3, 3) joint frame rotation against the parent's
    axis: np.ndarray          # (L, 3) joint axis in the link's frame
    mass: np.ndarray          # (L,) [kg]
    com: np.ndarray           # (L, 3) centre of mass in the link's frame [m]
    inertia: np.ndarray       # (L, 3) principal moments about the centre of mass [kg m^2]
    mount_pos: np.ndarray     # (3,) the base's link frame in the world as loaded [m]
    mount_rot: np.ndarray     # (3, 3)
    base_com: np.ndarray      # (3,) the base's centre of mass in its link frame [m]
    gravity: np.ndarray       # (3,) [m/s^2] in the world frame
    joint_parent: np.ndarray  # (n,) each joint's nearest joint towards the base, -1: none


class ChainData(NamedTuple):
    """The joints' state and what the step computes from it, for n joints and L links."""

    q: np.ndarray             # (n,) joint positions [rad]
    qd: np.ndarray            # (n,) joint velocities [rad/s]
    R: np.ndarray             # (L, 3, 3) each link frame's rotation
    origin: np.ndarray        # (L, 3) each link frame's origin [m]
    w: np.ndarray             # (L, 3) each link's angular velocity [rad/s]
    v: np.ndarray             # (L, 3) each link frame origin's velocity [m/s]
    rows: np.ndarray          # (L, LINK_ROW) each link's state as getLinkStates gives it
    M: np.ndarray             # (n, n) the joints' mass matrix [kg m^2]
    G: np.ndarray             # (n,) gravity's generalised force [N m]
    C: np.ndarray             # (n,) the bias torques [N m]: the velocities' (Coriolis,
    #                           centrifugal) and the base's acceleration's
    J: np.ndarray             # (n,) each joint's apparent inertia 1 / (M^-1)_ii [kg m^2]
    base_pos: np.ndarray      # (3,) the base's link frame origin in the world [m]
    base_rot: np.ndarray      # (3, 3) its rotation
    base_v: np.ndarray        # (3,) its origin's velocity [m/s]
    base_w: np.ndarray        # (3,) its angular velocity [rad/s]
    base_a: np.ndarray        # (3,) its origin's acceleration [m/s^2]
    base_alpha: np.ndarray    # (3,) its angular acceleration [rad/s^2]


def chain_of(pb, client: int, body: int, joint_ids, gravity: float) -> ChainModel:
    """The chain of a fixed-base multibody loaded in Bullet under ``gravity`` [m/s^2]
    (along -z); ``joint_ids``: the Bullet joint index of each joint position."""
    n = pb.getNumJoints(body, physicsClientId=client)
    dof_of = {j: k for k, j in enumerate(joint_ids)}
    base_com = np.array(pb.getDynamicsInfo(body, -1, physicsClientId=client)[3])
    com = np.array([pb.getDynamicsInfo(body, i, physicsClientId=client)[3] for i in range(n)])
    rows = []
    for i in range(n):
        info = pb.getJointInfo(body, i, physicsClientId=client)
        parent = info[16]
        # Bullet gives the joint frame in the parent's inertial frame; the link frame lies
        # at minus the centre of mass from it (unrotated).
        # Its orientation there comes inverted (checked against getLinkStates).
        parent_com = base_com if parent < 0 else com[parent]
        rows.append((parent, dof_of.get(i, -1), np.array(info[14]) + parent_com,
                     _matrix(info[15]).T, np.array(info[13], float)))
    dyn = [pb.getDynamicsInfo(body, i, physicsClientId=client) for i in range(n)]
    pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    base_rot = _matrix(orn)
    link_parent = np.array([r[0] for r in rows], dtype=np.int64)
    dof = np.array([r[1] for r in rows], dtype=np.int64)
    return ChainModel(
        parent=link_parent, dof=dof,
        joint_pos=np.array([r[2] for r in rows]), joint_rot=np.array([r[3] for r in rows]),
        axis=np.array([r[4] for r in rows]), mass=np.array([d[0] for d in dyn]),
        com=com, inertia=np.array([d[2] for d in dyn]),
        # The base's link frame: Bullet reports the base's inertial frame.
        mount_pos=np.array(pos) - base_rot @ base_com, mount_rot=base_rot, base_com=base_com,
        gravity=np.array([0.0, 0.0, -gravity]), joint_parent=joint_parents(link_parent, dof))


def chain_data(chain: ChainModel) -> ChainData:
    """A chain's data record, every buffer allocated: the joints at rest at zero, M the
    identity, J ones, the base at rest where it was loaded."""
    n_links, n_dof = chain.parent.size, int(chain.dof.max()) + 1
    return ChainData(
        q=np.zeros(n_dof), qd=np.zeros(n_dof), R=np.zeros((n_links, 3, 3)),
        origin=np.zeros((n_links, 3)), w=np.zeros((n_links, 3)), v=np.zeros((n_links, 3)),
        rows=np.zeros((n_links, LINK_ROW)), M=np.eye(n_dof), G=np.zeros(n_dof),
        C=np.zeros(n_dof), J=np.ones(n_dof), base_pos=chain.mount_pos.copy(),
        base_rot=chain.mount_rot.copy(), base_v=np.zeros(3), base_w=np.zeros(3),
        base_a=np.zeros(3), base_alpha=np.zeros(3))


def set_base(data: ChainData, pos, rot, v=(0.0, 0.0, 0.0), w=(0.0, 0.0, 0.0),
             a=(0.0, 0.0, 0.0), alpha=(0.0, 0.0, 0.0)) -> None:
    """The base's state in ``data``, in place: its link frame's origin ``pos`` [m] and
    rotation ``rot`` (3x3) in the world, the origin's velocity ``v`` [m/s] and
    acceleration ``a`` [m/s^2], its angular velocity ``w`` [rad/s] and acceleration
    ``alpha`` [rad/s^2]."""
    data.base_pos[:], data.base_rot[:] = pos, rot
    data.base_v[:], data.base_w[:] = v, w
    data.base_a[:], data.base_alpha[:] = a, alpha


def _matrix(quaternion) -> np.ndarray:
    """The rotation matrix of one quaternion (x, y, z, w)."""
    return quats_to_matrices(np.array([quaternion], float))[0]
