"""The multibody's state and the joints' dynamic quantities the step needs.

Every link's state from one Bullet call; each joint's world axis; the apparent inertia
of each joint (the I element its 1-junction sees, with the other joints free) and the
gravity torque on it at the current pose.
"""
from __future__ import annotations

from itertools import chain

import numpy as np

from emg_hand_sim.simulator.geometry import cross_rows, quats_to_matrices

LINK_ROW = 27      # values per link in link_states' rows


def link_states(pb, client: int, body: int, links: list) -> np.ndarray:
    """Every link's state from one Bullet call, a row of 27 per link: centre of mass
    [0:3], its orientation [3:7], the link (URDF) frame's origin [14:17] and orientation
    [17:21], linear [21:24] and angular [24:27] velocity.

    The rotations are taken from [3:7]: the inertial frames are not rotated against the
    URDF frames (urdf.py writes rpy 0), and Bullet derives [17:21] from them with errors
    of ~1e-7 (its quaternions are off unit length by that), [3:7] to 1e-16."""
    st = pb.getLinkStates(body, links, computeLinkVelocity=1, physicsClientId=client)
    return np.fromiter(chain.from_iterable(chain.from_iterable(st)), float,
                       count=LINK_ROW * len(st)).reshape(len(st), LINK_ROW)


def joint_axes(links, joint_ids, axis_local, R_links=None) -> tuple[np.ndarray, np.ndarray]:
    """World origin (K, 3) and axis (K, 3) of every joint from the link states: joint k's
    frame is the URDF frame of Bullet's link joint_ids[k], its child link; the rotation
    matrices of all links, ``R_links``, are computed here if not given."""
    rows = links[joint_ids]
    R = quats_to_matrices(rows[:, 3:7]) if R_links is None else R_links[joint_ids]
    return rows[:, 14:17], np.einsum("kij,kj->ki", R, axis_local)


class JointDynamics:
    """The joints' apparent inertia J and gravity torque G, updated from the pose."""

    def __init__(self, pb, client: int, body: int, joint_ids: list, gravity: float):
        self.pb, self.client, self.body = pb, client, body
        self.joint_ids = joint_ids
        n_links = pb.getNumJoints(body, physicsClientId=client)
        self.links = list(range(n_links))
        self.link_mass = np.array([pb.getDynamicsInfo(body, i, physicsClientId=client)[0]
                                   for i in self.links])
        self.axis_local = np.array([pb.getJointInfo(body, i, physicsClientId=client)[13]
                                    for i in joint_ids], dtype=float)
        parent = [pb.getJointInfo(body, i, physicsClientId=client)[16] for i in self.links]
        self.subtree = self._subtrees(parent)
        # Bullet's degrees of freedom in joint-index order, as positions into ours.
        self.dof_order = np.argsort(joint_ids)
        self.gravity = np.array([0.0, 0.0, -gravity])
        self.apparent_inertia = np.ones(len(joint_ids))
        self.gravity_torque = np.zeros(len(joint_ids))

    def _subtrees(self, parent: list) -> np.ndarray:
        """(K, L): 1 where link l lies beyond joint k."""
        subtree = np.zeros((len(self.joint_ids), len(self.links)))
        for k, ji in enumerate(self.joint_ids):
            for li in self.links:
                a = li
                while a >= 0 and a != ji:
                    a = parent[a]
                subtree[k, li] = a == ji
        return subtree

    def update_inertia(self, pos) -> None:
        """J_i = 1 / (M^-1)_ii: the inertia each joint 'feels' with the others free."""
        q = [float(x) for x in pos[self.dof_order]]
        n = len(q)
        M = np.fromiter(chain.from_iterable(
            self.pb.calculateMassMatrix(self.body, q, physicsClientId=self.client)), float,
            count=n * n).reshape(n, n)
        inv_diag = np.diag(np.linalg.inv(M))
        self.apparent_inertia = np.empty(len(pos))
        self.apparent_inertia[self.dof_order] = 1.0 / inv_diag

    def update_gravity(self, links) -> None:
        """G_k = axis_k . ((sum over the links beyond joint k of m_l c_l - M_k o_k) x g)."""
        com = links[:, 0:3]
        origin, axis = joint_axes(links, self.joint_ids, self.axis_local)
        moment = self.subtree @ (self.link_mass[:, None] * com) \
            - (self.subtree @ self.link_mass)[:, None] * origin
        self.gravity_torque = np.einsum("ki,ki->k", axis, cross_rows(moment, self.gravity))
