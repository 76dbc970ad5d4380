"""The multibody's state and the joints' dynamic quantities the step needs.

Every link's state and the joints' mass matrix and gravity torques come from the
compiled kinematics of the chain (:mod:`emg_hand_sim.simulator.kinematics`), not from a
Bullet call per link; each joint's world axis; the apparent inertia of each joint (the
I element its 1-junction sees, with the other joints free), for the contact model.
"""
from __future__ import annotations

import numpy as np

from emg_hand_sim.simulator.geometry import quats_to_matrices
from emg_hand_sim.simulator.kinematics import Kinematics, chain_of

__all__ = ["JointDynamics", "joint_axes"]


def joint_axes(links, joint_ids, axis_local, R_links=None) -> tuple[np.ndarray, np.ndarray]:
    """World origin (K, 3) and axis (K, 3) of every joint from the link states: joint k's
    frame is the URDF frame of Bullet's link joint_ids[k], its child link; the rotation
    matrices of all links, ``R_links``, are computed here if not given."""
    rows = links[joint_ids]
    R = quats_to_matrices(rows[:, 3:7]) if R_links is None else R_links[joint_ids]
    return rows[:, 14:17], np.einsum("kij,kj->ki", R, axis_local)


class JointDynamics:
    """The links' states, and the joints' mass matrix M, gravity torque G, velocity
    (Coriolis and centrifugal) torque C and apparent inertia J, from the joints' positions
    and velocities."""

    def __init__(self, pb, client: int, body: int, joint_ids: list, gravity: float):
        self.joint_ids = joint_ids
        self.links = list(range(pb.getNumJoints(body, physicsClientId=client)))
        self.axis_local = np.array([pb.getJointInfo(body, i, physicsClientId=client)[13]
                                    for i in joint_ids], dtype=float)
        self.kinematics = Kinematics(chain_of(pb, client, body, joint_ids), gravity)
        self.mass_matrix = np.eye(len(joint_ids))
        self.apparent_inertia = np.ones(len(joint_ids))
        self.gravity_torque = np.zeros(len(joint_ids))
        self.velocity_torque = np.zeros(len(joint_ids))

    def update(self, pos, vel) -> np.ndarray:
        """Every link's state (:meth:`~emg_hand_sim.simulator.kinematics.Kinematics.
        link_rows`), M, G and C at joint positions ``pos`` and velocities ``vel``."""
        rows = self.kinematics.link_rows(pos, vel)
        self.mass_matrix, self.gravity_torque = self.kinematics.mass_matrix_and_gravity()
        self.velocity_torque = self.kinematics.velocity_torque(vel)
        return rows

    def update_apparent_inertia(self) -> None:
        """J_i = 1 / (M^-1)_ii, the inertia each joint 'feels' with the others free, at
        the pose of the last :meth:`update`."""
        self.apparent_inertia = 1.0 / np.diag(np.linalg.inv(self.mass_matrix))
