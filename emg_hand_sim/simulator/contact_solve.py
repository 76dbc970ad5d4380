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
from emg_hand_sim.common.jit import inline_kernel, kernel
from emg_hand_sim.simulator import contact_kernel as ck
from emg_hand_sim.simulator import contact_model, maths, rigid_body_dynamics, tree_ldl
from emg_hand_sim.simulator.contact_model import OBJECT
from emg_hand_sim.simulator.maths import quat_to_matrix
from emg_hand_sim.simulator.rigid_body_dynamics import add_scaled_generalised_force, lever_tree
from emg_hand_sim.simulator.object_body import BODY_INERTIA, BODY_LOAD, BODY_MASS


@kernel
def _lever(tree, seg_links, ij, row, s_joints, held, g):
    """A contact's lever on the joints into ``g`` (zeroed first): the joints' torques of
    a unit normal pair, +n on b at its point and -n on a at its; 0 on held servos.
    ``tree``: the chain's :func:`~emg_hand_sim.simulator.rigid_body_dynamics.lever_tree`."""
    g[:] = 0.0
    add_scaled_generalised_force(tree, seg_links[ij[0]], row[0], row[2], -1.0, g)
    if ij[1] >= 0:
        add_scaled_generalised_force(tree, seg_links[ij[1]], row[1], row[2], 1.0, g)
    for s in range(s_joints.size):
        if held[s] != 0.0:
            g[s_joints[s]] = 0.0


@kernel
def _object_arms(obj, dynamics, ij, vec, n, on, w):
    """Which of the first ``n`` contacts are on the object (``on``; none unless it has a
    mass) and, for each, ``w = diag(I)^-1/2 Ro^T (r x n)`` (r its point less the object's
    centre, Ro the object's orientation), so that ``w_a . w_b = (r_a x n_a) . I^-1 (r_b
    x n_b)``, the rotational share of two contacts' mobility through the object."""
    Ro = np.empty((3, 3))
    quat_to_matrix(obj[ck.OBJ_QUAT:ck.OBJ_QUAT + 4], Ro)
    for a in range(n):
        on[a] = dynamics[BODY_MASS] > 0.0 and ij[a, 1] == OBJECT
        if not on[a]:
            continue
        r0 = vec[a, 1, 0] - obj[ck.OBJ_POS]
        r1 = vec[a, 1, 1] - obj[ck.OBJ_POS + 1]
        r2 = vec[a, 1, 2] - obj[ck.OBJ_POS + 2]
        nv = vec[a, 2]
        u0, u1, u2 = r1 * nv[2] - r2 * nv[1], r2 * nv[0] - r0 * nv[2], r0 * nv[1] - r1 * nv[0]
        for p in range(3):
            w[a, p] = (Ro[0, p] * u0 + Ro[1, p] * u1 + Ro[2, p] * u2) \
                / np.sqrt(dynamics[BODY_INERTIA + p])


@kernel
def _mobility_matrix(g, x, vec, dynamics, on, w, h, A):
    """The contact-space mobility ``A`` (n, n) over the step (module docstring): through
    the joints, ``h g_a . x_b`` (``x_b = S^-1 g_b``), and for two contacts on the object,
    ``h (n_a . n_b / m + w_a . w_b)`` (:func:`_object_arms`); symmetric, so each pair is
    computed once."""
    n = A.shape[0]
    for a in range(n):
        for b in range(a, n):
            value = np.dot(g[a], x[b])
            if on[a] and on[b]:
                na, nb = vec[a, 2], vec[b, 2]
                value += (na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2]) / dynamics[BODY_MASS] \
                    + w[a, 0] * w[b, 0] + w[a, 1] * w[b, 1] + w[a, 2] * w[b, 2]
            A[a, b] = A[b, a] = h * value


@kernel
def _object_free_change(obj, dynamics, gravity, h, ij, vec, a):
    """The change of contact a's normal velocity over the step from the object's gravity
    and load alone (0 unless a is on an object with a mass)."""
    m = dynamics[BODY_MASS]
    if m <= 0.0 or ij[a, 1] != OBJECT:
        return 0.0
    n = vec[a, 2]
    total = 0.0
    for p in range(3):
        total += n[p] * (gravity[p] + dynamics[BODY_LOAD + p] / m)
    return h * total


@kernel
def _solve_active(A, d, rhs, active, K, idx, F):
    """``F`` of ``(1 + d A) F = rhs`` over the ``active`` contacts, 0 for the others: the
    system is symmetric positive definite (A is a mobility), solved by its Cholesky
    factor in place in ``K``."""
    m = 0
    for a in range(rhs.size):
        F[a] = 0.0
        if active[a]:
            idx[m] = a
            m += 1
    for p in range(m):                       # K = L L^T, L in the lower triangle
        for q in range(p + 1):
            total = d * A[idx[p], idx[q]] + (1.0 if p == q else 0.0)
            for r in range(q):
                total -= K[p, r] * K[q, r]
            K[p, q] = np.sqrt(total) if p == q else total / K[q, q]
    for p in range(m):                       # L y = rhs
        total = rhs[idx[p]]
        for r in range(p):
            total -= K[p, r] * F[idx[r]]
        F[idx[p]] = total / K[p, p]
    for p in range(m - 1, -1, -1):           # L^T F = y
        total = F[idx[p]]
        for r in range(p + 1, m):
            total -= K[r, p] * F[idx[r]]
        F[idx[p]] = total / K[p, p]


@kernel
def _active_set_solve(A, d, rhs, F):
    """F >= 0 of ``(1 + d A) F = rhs`` over the contacts that push, into ``F``: a contact
    whose force would be negative lets go, one left out whose force would be positive
    pushes again."""
    n = rhs.size
    active = rhs > 0.0
    K, idx = np.empty((n, n)), np.empty(n, dtype=np.int64)
    for _ in range(2 * n + 1):
        _solve_active(A, d, rhs, active, K, idx, F)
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
def _friction(links, model, J, obj, ij, vec, a, v, fn):
    """Contact a's force on b with the normal force ``fn`` and its friction
    (:func:`~emg_hand_sim.simulator.contact_kernel.force_on_b`; ``v`` the velocity of b's
    point relative to a's), into ``vec[a, 3]``; ``model``: the contact model's
    :func:`~emg_hand_sim.simulator.contact_kernel.force_model`."""
    (segments, prm), i, j = model, ij[a, 0], ij[a, 1]
    inv_m = ck.pair_mobility(links, segments, J, obj, i, j, vec[a, 0], vec[a, 1], vec[a, 2])
    ck.force_on_b(v, vec[a, 2], fn, inv_m, prm, vec[a, 3])


@inline_kernel
def resolve_normal_forces(chain, data, cm, obj, dynamics, s_joints, ad, dw_free, n, rows):
    """The normal forces of the first ``n`` contact rows (``rows``, as
    :func:`~emg_hand_sim.simulator.contact_kernel.find_contacts` leaves them) solved
    together (module docstring), their friction from them; the rows of the contacts that
    push moved to the front. ``chain``/``data``: the multibody at the step's state;
    ``cm``: the contacts' model; ``obj``/``dynamics``: the packed object and its mass,
    inertia and load;
    ``s_joints``: the servos' joints; ``ad.system``/``ad.held``: the joints' implicit step
    without the contacts (:func:`~emg_hand_sim.simulator.actuation.joint_step`), whose
    velocity change is ``dw_free``. Returns the number of contacts that push."""
    if n == 0:
        return 0
    ij, vec, s = rows
    links, J, prm, seg_links = data.rows, data.J, cm.prm, cm.seg_links
    system, held, joint_parent, gravity = ad.system, ad.held, chain.joint_parent, chain.gravity
    tree = lever_tree(chain, data)
    h, k = prm[ck.PRM_H], prm[ck.PRM_STIFFNESS]
    d = prm[ck.PRM_DAMPING] + h * k
    g, x = np.empty((n, dw_free.size)), np.empty((n, dw_free.size))
    rhs, vel = np.empty(n), np.empty((n, 3))
    for a in range(n):
        _lever(tree, seg_links, ij[a], vec[a], s_joints, held, g[a])
        x[a] = g[a]
        tree_ldl.solve_factored(system, joint_parent, x[a])
        v = vel[a]
        ck.relative_velocity(links, seg_links, obj, ij[a, 0], ij[a, 1], vec[a, 0], vec[a, 1],
                             v)
        v_free = vec[a, 2, 0] * v[0] + vec[a, 2, 1] * v[1] + vec[a, 2, 2] * v[2] \
            + np.dot(g[a], dw_free) \
            + _object_free_change(obj, dynamics, gravity, h, ij, vec, a)
        rhs[a] = -k * s[a, 0] - d * v_free
    on, w = np.empty(n, dtype=np.bool_), np.empty((n, 3))
    _object_arms(obj, dynamics, ij, vec, n, on, w)
    A = np.empty((n, n))
    _mobility_matrix(g, x, vec, dynamics, on, w, h, A)
    F = np.empty(n)
    _active_set_solve(A, d, rhs, F)
    count, model = 0, ck.force_model(cm)
    for a in range(n):
        if F[a] <= 0.0:
            continue
        ij[count, :] = ij[a, :]
        vec[count, :, :] = vec[a, :, :]
        s[count, 0], s[count, 1] = s[a, 0], F[a]
        _friction(links, model, J, obj, ij, vec, count, vel[a], F[a])
        count += 1
    return count


jit.refresh_module(globals(), jit, ck, contact_model, maths, rigid_body_dynamics, tree_ldl)
