"""The multibody's state and the joints' dynamic quantities the step needs.

Every link's state and the joints' mass matrix, gravity's and the velocities' torques
come from the compiled kinematics of the chain (:mod:`emg_hand_sim.simulator.kinematics`),
not from a Bullet call per link; the apparent inertia of each joint (the I element its
1-junction sees, with the other joints free), for the contact model; the check of a
joint state that cannot go on.
"""
from __future__ import annotations

import numpy as np

from emg_hand_sim.common import jit
from emg_hand_sim.common.jit import kernel
from emg_hand_sim.simulator import tree_ldl
from emg_hand_sim.simulator.kinematics import Kinematics, chain_of
from emg_hand_sim.simulator.tree_ldl import factor, inverse_diagonal, joint_parents

__all__ = ["JointDynamics", "apparent_inertia", "runaway_joint"]


class JointDynamics:
    """The links' states, and the joints' mass matrix M, gravity torque G, velocity
    (Coriolis and centrifugal) torque C and apparent inertia J, from the joints' positions
    and velocities."""

    def __init__(self, pb, client: int, body: int, joint_ids: list, gravity: float):
        self.joint_ids = joint_ids
        self.links = list(range(pb.getNumJoints(body, physicsClientId=client)))
        self.kinematics = Kinematics(chain_of(pb, client, body, joint_ids), gravity)
        chain = self.kinematics.chain
        self.joint_parent = joint_parents(chain.parent, chain.dof)
        self.mass_matrix = np.eye(len(joint_ids))
        self.apparent_inertia = np.ones(len(joint_ids))
        self.gravity_torque = np.zeros(len(joint_ids))
        self.velocity_torque = np.zeros(len(joint_ids))

    def update(self, pos, vel) -> np.ndarray:
        """Every link's state (:meth:`~emg_hand_sim.simulator.kinematics.Kinematics.
        link_rows`), M, G and C at joint positions ``pos`` and velocities ``vel``."""
        k = self.kinematics
        rows = k.update(pos, vel)
        self.mass_matrix, self.gravity_torque, self.velocity_torque = k.M, k.G, k.C
        return rows

    def update_apparent_inertia(self) -> None:
        """J_i = 1 / (M^-1)_ii, the inertia each joint 'feels' with the others free, at
        the pose of the last :meth:`update`."""
        apparent_inertia(self.mass_matrix, self.joint_parent, self.apparent_inertia)


@kernel
def apparent_inertia(mass_matrix, parent, out):
    """Write J_i = 1 / (M^-1)_ii into ``out``, M factored along the joints' tree
    ``parent`` (:mod:`~emg_hand_sim.simulator.tree_ldl`)."""
    factored = mass_matrix.copy()
    factor(factored, parent)
    inverse_diagonal(factored, parent, out, np.empty(out.size))
    for i in range(out.size):
        out[i] = 1.0 / out[i]


@kernel
def runaway_joint(pos, vel, max_speed) -> int:
    """The first joint whose state cannot go on: -2 for a non-finite position or
    velocity, else the position of the first joint at ``max_speed`` [rad/s] or faster,
    -1 for none."""
    for k in range(pos.size):
        if not (np.isfinite(pos[k]) and np.isfinite(vel[k])):
            return -2
    for k in range(vel.size):
        if not abs(vel[k]) < max_speed:
            return k
    return -1


jit.refresh_if_stale(apparent_inertia, jit, tree_ldl)
