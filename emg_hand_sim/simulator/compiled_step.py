"""The model's part of a simulator step under the paper's contact model, as one compiled
call: what :meth:`HandSimulation.step <emg_hand_sim.simulator.simulation.HandSimulation.
step>` otherwise does in five calls with Python between them.

From the joints' state and the object's: the links' states, M, G and C
(:func:`~emg_hand_sim.simulator.kinematics.state_kernel`), every fifth step the joints'
apparent inertia, the contacts and their forces
(:func:`~emg_hand_sim.simulator.contact_kernel.find_contacts`; with ``contact_normal:
solved``, the joints' step without them and their normal forces solved together,
:func:`~emg_hand_sim.simulator.contact_solve.resolve_normal_forces`), their torques on the
joints and wrench on the object
(:func:`~emg_hand_sim.simulator.kinematics.contact_wrenches`), the joints' implicit step
(:func:`~emg_hand_sim.simulator.actuation.joint_step`), the joints' new state
(semi-implicit Euler) and its check (:func:`~emg_hand_sim.simulator.dynamics.
runaway_joint`), and the object's new state while the model integrates it
(:func:`~emg_hand_sim.simulator.object_body.free_flight`). The same kernels, called one
by one, are the step of the contact model's numpy reference path and of Bullet's
contact; the tests hold the two to each other.
"""
from __future__ import annotations

import numpy as np

from emg_hand_sim.common import jit
from emg_hand_sim.common.jit import kernel
from emg_hand_sim.hand import bond_graph
from emg_hand_sim.simulator import actuation, dynamics, kinematics, object_body, tree_ldl
from emg_hand_sim.simulator import contact_kernel as ck
from emg_hand_sim.simulator import contact_solve
from emg_hand_sim.simulator.actuation import joint_step
from emg_hand_sim.simulator.contact_solve import resolve_normal_forces
from emg_hand_sim.simulator.dynamics import apparent_inertia, runaway_joint
from emg_hand_sim.simulator.kinematics import contact_wrenches, state_kernel
from emg_hand_sim.simulator.object_body import (BODY_SIZE, MAX_OBJECT_SPEED, MAX_OBJECT_SPIN,
                                                free_flight)


class CompiledStep:
    """The arguments of :func:`hand_step` for one simulation, gathered once: arrays the
    simulation and its parts change in place."""

    def __init__(self, sim):
        c, k = sim.dynamics.kinematics.chain, sim.dynamics.kinematics
        a, cc, tr = sim.actuation, sim.contact_backend, sim.tracked
        cs = cc.scene
        self.contact_torque = sim._contact_torque
        body = sim.object_body.body if sim.object_body else np.zeros(BODY_SIZE)
        self.args = (
            c.parent, c.dof, c.joint_pos, c.joint_rot, c.axis, c.mass, c.com, c.inertia,
            c.base_pos, c.base_rot, k.gravity, k.R, k.origin, k.w, k.v, k.rows, k.M, k.G, k.C,
            sim.dynamics.joint_parent, sim.dynamics.apparent_inertia,
            cc.seg_links, cs.seg_radii, cs.seg_bound, cc.obj, *tr.arrays()[:2], cs.pair_i,
            cs.pair_j, cs.pair_bound, *tr.arrays()[2:], cc.chain, cc.prm, cc.search, cc.ij,
            cc.vec, cc.s, sim._contact_torque, sim._wrench,
            a.joints, a.digit, a.r, a.k, a.theta0, a.damping, a.r_actuator, a.lower,
            a.upper, a.stop, a.servo_joints, a.servo_mode, a.servo_target, a.servo_speed,
            a.servo_range, a.servo_limit, sim.dt, sim._tau_a, sim._torque, sim.applied,
            a.system, a.held, sim.q, sim.qd, sim.cfg.max_speed, body, MAX_OBJECT_SPEED,
            MAX_OBJECT_SPIN, sim.cfg.contact_normal == "solved")
        # The arrays are the simulation's own for its life, so their types never change.
        self._call = jit.bound(hand_step, (False, False, *self.args))

    def __call__(self, inertia_due: bool, object_free: bool) -> tuple[int, int, bool]:
        """One step, the object integrated too if ``object_free``: (the number of
        contacts, :func:`runaway_joint`'s verdict on the new joint state, whether the
        object's new state is within bounds)."""
        return self._call(bool(inertia_due), bool(object_free), *self.args)


@kernel
def hand_step(inertia_due, object_free, parent, dof, joint_pos, joint_rot, axis, mass, com,
              inertia, base_pos, base_rot, gravity, R, origin, w, v, rows, M, G, C,
              joint_parent, J, seg_links, seg_radii, seg_bound, obj, obj_u, obj_has, pair_i,
              pair_j, pair_bound, pair_active, pair_u, pair_has, chain, prm, search, ij, vec, s,
              contact_torque, wrench, joints, digit, r, k, theta0, damping, r_actuator,
              lower, upper, stop, s_joints, s_mode, s_target, s_speed, s_range, s_limit, h,
              tau_a, torque, effort, system, held, q, qd, max_speed, body, max_object_speed,
              max_object_spin, solve_normals):
    """The step's model work (module docstring), in place: the links' states and M, G, C
    in their buffers (the rows without their orientation columns), the contact rows in
    ``ij``/``vec``/``s``, their torques in ``contact_torque`` and wrench on the object in
    ``wrench``, the joints' torques in ``torque`` and efforts in ``effort``, the new joint
    state in ``q`` and ``qd``; with ``object_free``, the object's new state in ``obj``
    (:func:`~emg_hand_sim.simulator.object_body.free_flight`).
    Returns (the number of contacts, runaway_joint of the new state, whether the object's
    new state is within bounds)."""
    state_kernel(parent, dof, joint_pos, joint_rot, axis, mass, com, inertia, base_pos,
                 base_rot, gravity, q, qd, R, origin, w, v, rows, M, G, C, False)
    if inertia_due:
        apparent_inertia(M, joint_parent, J)
    n = ck.find_contacts_in_frames(rows, R, seg_links, seg_radii, seg_bound, obj, obj_u,
                                   obj_has, pair_i, pair_j, pair_bound, pair_active, pair_u,
                                   pair_has, J, chain, prm, search, ij, vec, s)
    if n > 0 and solve_normals:     # the joints' step without the contacts, then theirs
        dw_free = joint_step(joints, digit, r, k, theta0, damping, r_actuator, lower, upper,
                             stop, s_joints, s_mode, s_target, s_speed, s_range, s_limit, h,
                             tau_a, q, qd, M, joint_parent, G - C, torque, effort, system,
                             held)
        n = resolve_normal_forces(parent, dof, axis, R, origin, rows, seg_links, chain, J,
                                  obj, body, gravity, prm, system, joint_parent, s_joints,
                                  held, dw_free, n, ij, vec, s)
    contact_torque[:] = 0.0
    contact_wrenches(parent, dof, axis, R, origin, seg_links, ij[:n], vec[:n],
                     obj[ck.OBJ_POS:ck.OBJ_POS + 3], contact_torque, wrench)
    external = G + contact_torque - C
    dw = joint_step(joints, digit, r, k, theta0, damping, r_actuator, lower, upper, stop,
                    s_joints, s_mode, s_target, s_speed, s_range, s_limit, h, tau_a, q, qd,
                    M, joint_parent, external, torque, effort, system, held)
    for a in range(q.size):
        qd[a] += dw[a]
        q[a] += h * qd[a]
    object_ok = True
    if object_free:
        object_ok = free_flight(obj, wrench, body, gravity, h, max_object_speed,
                                max_object_spin)
    return n, runaway_joint(q, qd, max_speed), object_ok


jit.refresh_if_stale(hand_step, jit, bond_graph, actuation, ck, contact_solve, dynamics,
                     kinematics, object_body, tree_ldl)
