"""The contacts' normal forces over one step, solved for all contacts together with the
joints' implicit step and the object: machine code (numba), no rclpy.

The paper's law ``F = max(0, -k Δ - c dΔ/dt)`` is integrated by backward Euler: at the
end of the step ``F = -k Δ - D v'`` (``D = c + h k``, ``v'`` the normal velocity then,
``Δ + h v'`` the penetration). The normal velocities at the end of the step are the
ones without the contacts' normal forces, ``v_free`` (the joints' implicit step without
them, and the object under gravity and its load), plus what the forces add:
``v' = v_free + A F``, with the contact-space mobility ``A = h G S^-1 G^T`` through the
joints (``S`` the joints' factored implicit system, ``G`` each contact's lever on the
joints, the servos that hold their joints left out) and, for contacts on the object,
``h (n_a . n_b / m + (r_a x n_a) . I^-1 (r_b x n_b))``. So

    (1 + D A) F = -k Δ - D v_free,    F >= 0,

solved by an active set (a contact that would pull lets go). A static load F then rests
at the penetration F / k. Friction (an addition to the paper) follows from the new
normal force, at most stopping the slip within the step
(:mod:`~emg_hand_sim.simulator.contact_kernel`).
"""
from __future__ import annotations

import numpy as np

from emg_hand_sim.common import jit
from emg_hand_sim.common.jit import kernel
from emg_hand_sim.simulator import contact_kernel as ck
from emg_hand_sim.simulator import kinematics, tree_ldl
from emg_hand_sim.simulator.kinematics import add_generalised_force
from emg_hand_sim.simulator.object_body import BODY_INERTIA, BODY_LOAD, BODY_MASS


@kernel
def _lever(parent, dof, axis, R, origin, seg_links, ij, row, s_joints, held, g):
    """A contact's lever on the joints into ``g`` (zeroed first): the joints' torques of
    a unit normal pair, +n on b at its point and -n on a at its; 0 on held servos."""
    g[:] = 0.0
    minus = -row[2]
    add_generalised_force(parent, dof, axis, R, origin, seg_links[ij[0]], row[0], minus, g)
    if ij[1] >= 0:
        add_generalised_force(parent, dof, axis, R, origin, seg_links[ij[1]], row[1], row[2],
                              g)
    for s in range(s_joints.size):
        if held[s] != 0.0:
            g[s_joints[s]] = 0.0


@kernel
def _arm_cross_normal(obj, vec, q, u):
    """(r x n) of contact q into u, r its point on the object less the object's centre."""
    r0 = vec[q, 1, 0] - obj[ck.OBJ_POS]
    r1 = vec[q, 1, 1] - obj[ck.OBJ_POS + 1]
    r2 = vec[q, 1, 2] - obj[ck.OBJ_POS + 2]
    n = vec[q, 2]
    u[0], u[1], u[2] = r1 * n[2] - r2 * n[1], r2 * n[0] - r0 * n[2], r0 * n[1] - r1 * n[0]


@kernel
def _object_mobility(obj, body, Ro, ij, vec, a, b):
    """1/m n_a . n_b + (r_a x n_a) . I^-1 (r_b x n_b) of two contacts on the object (0
    unless both are on it and it has a mass)."""
    m = body[BODY_MASS]
    if m <= 0.0 or ij[a, 1] >= 0 or ij[b, 1] >= 0:
        return 0.0
    ua, ub = np.empty(3), np.empty(3)
    _arm_cross_normal(obj, vec, a, ua)
    _arm_cross_normal(obj, vec, b, ub)
    total = 0.0
    for p in range(3):              # I^-1 = Ro diag(1 / I) Ro^T
        pa = Ro[0, p] * ua[0] + Ro[1, p] * ua[1] + Ro[2, p] * ua[2]
        pb = Ro[0, p] * ub[0] + Ro[1, p] * ub[1] + Ro[2, p] * ub[2]
        total += pa * pb / body[BODY_INERTIA + p]
    na, nb = vec[a, 2], vec[b, 2]
    return total + (na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2]) / m


@kernel
def _object_free_change(obj, body, gravity, h, ij, vec, a):
    """The change of contact a's normal velocity over the step from the object's gravity
    and load alone (0 unless a is on an object with a mass)."""
    m = body[BODY_MASS]
    if m <= 0.0 or ij[a, 1] >= 0:
        return 0.0
    n = vec[a, 2]
    total = 0.0
    for p in range(3):
        total += n[p] * (gravity[p] + body[BODY_LOAD + p] / m)
    return h * total


@kernel
def _active_set_solve(A, d, rhs, F):
    """F >= 0 of ``(1 + d A) F = rhs`` over the contacts that push, into ``F``: a contact
    whose force would be negative lets go, one left out whose force would be positive
    pushes again."""
    n = rhs.size
    active = rhs > 0.0
    for _ in range(2 * n + 1):
        idx = np.flatnonzero(active)
        F[:] = 0.0
        if idx.size:
            K = np.empty((idx.size, idx.size))
            for p in range(idx.size):
                for q in range(idx.size):
                    K[p, q] = d * A[idx[p], idx[q]] + (1.0 if p == q else 0.0)
            sol = np.linalg.solve(K, rhs[idx])
            for p in range(idx.size):
                F[idx[p]] = sol[p]
        changed = False
        for a in range(n):
            if active[a] and F[a] < 0.0:
                active[a], changed = False, True
            elif not active[a]:
                push = rhs[a]
                for b in range(n):
                    push -= d * A[a, b] * F[b]
                if push > 0.0:
                    active[a], changed = True, True
        if not changed:
            break
    for a in range(n):
        F[a] = max(F[a], 0.0)


@kernel
def _friction(links, seg_links, chain, J, obj, prm, ij, vec, a, v, fn):
    """Contact a's force on b with the normal force ``fn`` and its friction
    (:func:`~emg_hand_sim.simulator.contact_kernel.force_on_b`; ``v`` the velocity of b's
    point relative to a's), into ``vec[a, 3]``."""
    i, j = ij[a, 0], ij[a, 1]
    inv_m = ck._pair_mobility(links, seg_links, chain, J, obj, i, j, vec[a, 0], vec[a, 1],
                              vec[a, 2])
    ck.force_on_b(v, vec[a, 2], fn, inv_m, prm, vec[a, 3])


@kernel
def resolve_normal_forces(parent, dof, axis, R, origin, links, seg_links, chain, J, obj,
                          body, gravity, prm, system, joint_parent, s_joints, held, dw_free,
                          n, ij, vec, s):
    """The normal forces of the first ``n`` contact rows (``ij``/``vec``/``s``, as
    :func:`~emg_hand_sim.simulator.contact_kernel.find_contacts` leaves them) solved
    together (module docstring), their friction from them; the rows of the contacts that
    push moved to the front. ``system``/``held``: the joints' implicit step without the
    contacts (:func:`~emg_hand_sim.simulator.actuation.joint_step`), whose velocity change
    is ``dw_free``. Returns the number of contacts that push."""
    if n == 0:
        return 0
    h, k = prm[ck.PRM_H], prm[ck.PRM_STIFFNESS]
    d = prm[ck.PRM_DAMPING] + h * k
    g, x = np.empty((n, dw_free.size)), np.empty((n, dw_free.size))
    rhs, vel = np.empty(n), np.empty((n, 3))
    for a in range(n):
        _lever(parent, dof, axis, R, origin, seg_links, ij[a], vec[a], s_joints, held, g[a])
        x[a] = g[a]
        tree_ldl.solve_factored(system, joint_parent, x[a])
        v = vel[a]
        ck._relative_velocity(links, seg_links, obj, ij[a, 0], ij[a, 1], vec[a, 0],
                              vec[a, 1], v)
        v_free = vec[a, 2, 0] * v[0] + vec[a, 2, 1] * v[1] + vec[a, 2, 2] * v[2] \
            + np.dot(g[a], dw_free) + _object_free_change(obj, body, gravity, h, ij, vec, a)
        rhs[a] = -k * s[a, 0] - d * v_free
    Ro = np.empty((3, 3))
    ck.quat_to_matrix(obj[ck.OBJ_QUAT:ck.OBJ_QUAT + 4], Ro)
    A = np.empty((n, n))
    for a in range(n):
        for b in range(n):
            A[a, b] = h * (np.dot(g[a], x[b]) + _object_mobility(obj, body, Ro, ij, vec, a, b))
    F = np.empty(n)
    _active_set_solve(A, d, rhs, F)
    count = 0
    for a in range(n):
        if F[a] <= 0.0:
            continue
        ij[count, :] = ij[a, :]
        vec[count, :, :] = vec[a, :, :]
        s[count, 0], s[count, 1] = s[a, 0], F[a]
        _friction(links, seg_links, chain, J, obj, prm, ij, vec, count, vel[a], F[a])
        count += 1
    return count


jit.refresh_if_stale(resolve_normal_forces, jit, ck, kinematics, tree_ldl)
