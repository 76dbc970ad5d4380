"""The hand's joint-space dynamics as machine code, at the links' frames and velocities
:mod:`~emg_hand_sim.simulator.kinematics` computed: the mass matrix M and gravity's
generalised force G (composite rigid bodies), the velocities' torques C (recursive
Newton-Euler at zero joint acceleration), each joint's apparent inertia J, and the joints'
torques of forces on the links (the contacts'). Records:
:class:`~emg_hand_sim.simulator.chain.ChainModel` and ``ChainData``.

Column k of the centre-of-mass Jacobian of link l, for each revolute joint k on its way to
the base, is (z_k x (c_l - o_k), z_k), so that M = sum_l m_l Jv^T Jv + Jw^T I_l Jw and
G = sum_l Jv^T m_l g. The tests hold M to ``calculateMassMatrix``, G to the potential
energy's gradient and C to ``calculateInverseDynamics``; Bullet's inverse dynamics takes
a fixed base as unrotated (its gravity torques are those of the hand standing upright), so
it is not the reference for gravity here.
"""
from __future__ import annotations

import numpy as np

from emg_hand_sim.common import jit
from emg_hand_sim.common.jit import inline_kernel, kernel
from emg_hand_sim.simulator import contact_model, kinematics, maths, tree_ldl
from emg_hand_sim.simulator.contact_model import OBJECT
from emg_hand_sim.simulator.kinematics import link_rows
from emg_hand_sim.simulator.maths import cross, dot, matvec
from emg_hand_sim.simulator.tree_ldl import factor, inverse_diagonal


@inline_kernel
def joint_space_dynamics(chain, data, orientation=True):
    """At the joints' state in ``data``: the link rows (``orientation``: as
    :func:`~emg_hand_sim.simulator.kinematics.link_rows`), M and G, and C."""
    link_rows(chain, data, orientation)
    mass_matrix_and_gravity(chain, data)
    velocity_torques(chain, data)


@inline_kernel
def _composites(chain, R, origin, s0, s1, s2):
    """Each link's subtree (the link and all it carries) as composite sums in the world
    frame: mass ``s0``, first moment ``s1`` (sum of m c) and inertia about the world's
    origin ``s2`` (sum of R I R^T + m (|c|^2 E - c c^T))."""
    parent, mass, com, inertia = chain.parent, chain.mass, chain.com, chain.inertia
    c = np.empty(3)
    for link in range(parent.size):
        m = mass[link]
        for a in range(3):
            c[a] = origin[link, a] + R[link, a, 0] * com[link, 0] \
                + R[link, a, 1] * com[link, 1] + R[link, a, 2] * com[link, 2]
        cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
        s0[link] = m
        for a in range(3):
            s1[link, a] = m * c[a]
            for b in range(3):
                s2[link, a, b] = R[link, a, 0] * inertia[link, 0] * R[link, b, 0] \
                    + R[link, a, 1] * inertia[link, 1] * R[link, b, 1] \
                    + R[link, a, 2] * inertia[link, 2] * R[link, b, 2] \
                    - m * c[a] * c[b] + (m * cc if a == b else 0.0)
    for link in range(parent.size - 1, -1, -1):     # a parent comes before its children
        p = parent[link]
        if p >= 0:
            s0[p] += s0[link]
            for a in range(3):
                s1[p, a] += s1[link, a]
                for b in range(3):
                    s2[p, a, b] += s2[link, a, b]


@inline_kernel
def _joint_axes(chain, R, z):
    """Every link's joint axis in the world frame into ``z`` (L, 3)."""
    axis = chain.axis
    for link in range(chain.dof.size):
        for a in range(3):
            z[link, a] = R[link, a, 0] * axis[link, 0] + R[link, a, 1] * axis[link, 1] \
                + R[link, a, 2] * axis[link, 2]


@inline_kernel
def mass_matrix_and_gravity(chain, data):
    """The joints' mass matrix ``data.M`` and generalised gravity force ``data.G`` at the
    links' frames, by composite rigid bodies: a unit rate of joint i (axis z_i through its
    link's origin o_i) turns its subtree C (mass m, centre c, inertia I_o about o_i), whose
    momentum is P = m z_i x (c - o_i) and angular momentum about o_j H_j = I_o z_i + (o_i
    - o_j) x P; M_ji = z_j . H_j for every joint j on its way to the base, and G_i = z_i .
    ((c - o_i) x m g)."""
    R, origin, M, G, gravity = data.R, data.origin, data.M, data.G, chain.gravity
    n_links = chain.parent.size
    M[:, :] = 0.0                     # joints of different digits do not couple
    s0, s1, s2 = np.empty(n_links), np.empty((n_links, 3)), np.empty((n_links, 3, 3))
    _composites(chain, R, origin, s0, s1, s2)
    z = np.empty((n_links, 3))
    _joint_axes(chain, R, z)
    io, h, p, d = np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3)
    for link in range(n_links):
        i = chain.dof[link]
        if i < 0:
            continue
        o, m = origin[link], s0[link]
        for a in range(3):
            d[a] = s1[link, a] - m * o[a]          # m (c - o_i)
        s1o = s1[link, 0] * o[0] + s1[link, 1] * o[1] + s1[link, 2] * o[2]
        oo = o[0] * o[0] + o[1] * o[1] + o[2] * o[2]
        for a in range(3):                          # the inertia about o_i
            for b in range(3):
                io[a, b] = s2[link, a, b] + s1[link, a] * o[b] + o[a] * s1[link, b] \
                    - m * o[a] * o[b] + ((m * oo - 2.0 * s1o) if a == b else 0.0)
        matvec(io, z[link], h)
        cross(z[link], d, p)
        G[i] = z[link, 0] * (d[1] * gravity[2] - d[2] * gravity[1]) \
            + z[link, 1] * (d[2] * gravity[0] - d[0] * gravity[2]) \
            + z[link, 2] * (d[0] * gravity[1] - d[1] * gravity[0])
        _mass_column(chain.dof, chain.parent, origin, z, link, i, h, p, M)


@kernel
def _mass_column(dof, parent, origin, z, link, i, h, p, M):
    """Column i of M (and its row): z_j . (h + (o_i - o_j) x p) for joint i and every
    joint j on its way to the base."""
    b = link
    while b >= 0:
        j = dof[b]
        if j >= 0:
            e0 = origin[link, 0] - origin[b, 0]
            e1 = origin[link, 1] - origin[b, 1]
            e2 = origin[link, 2] - origin[b, 2]
            value = z[b, 0] * (h[0] + e1 * p[2] - e2 * p[1]) \
                + z[b, 1] * (h[1] + e2 * p[0] - e0 * p[2]) \
                + z[b, 2] * (h[2] + e0 * p[1] - e1 * p[0])
            M[i, j] = value
            M[j, i] = value
        b = parent[b]


@inline_kernel
def _accelerations(chain, data, z, alpha, acc):
    """Every link's angular acceleration ``alpha`` and frame-origin acceleration ``acc``
    at the links' velocities, the base's acceleration and no joint acceleration: a
    joint's axis z turns with its parent (the base for a root link), alpha_l = alpha_p +
    (w_p x z_l) qd_l, and the origin, fixed in the parent, acc_l = acc_p + alpha_p x d +
    w_p x (w_p x d), d = o_l - o_p."""
    origin, w, qd = data.origin, data.w, data.qd
    d, t, u = np.empty(3), np.empty(3), np.empty(3)
    op, wp, alpha_p, acc_p = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    base = (data.base_pos, data.base_w, data.base_alpha, data.base_a)
    for link in range(chain.parent.size):
        p = chain.parent[link]
        _parent_motion(base, origin, w, alpha, acc, p, op, wp, alpha_p, acc_p)
        for i in range(3):
            d[i] = origin[link, i] - op[i]
        cross(alpha_p, d, t)
        cross(wp, d, u)
        for i in range(3):
            acc[link, i] = acc_p[i] + t[i]
        cross(wp, u, t)
        for i in range(3):
            acc[link, i] += t[i]
            alpha[link, i] = alpha_p[i]
        k = chain.dof[link]
        if k >= 0:
            cross(wp, z[link], t)
            for i in range(3):
                alpha[link, i] += t[i] * qd[k]


@kernel
def _parent_motion(base, origin, w, alpha, acc, p, op, wp, alpha_p, acc_p):
    """Link ``p``'s origin, angular velocity, angular acceleration and origin acceleration
    (for -1 the base's: ``base`` holds them in that order) copied into ``op``, ``wp``,
    ``alpha_p``, ``acc_p``: a copy rather than a view of one array or another, which numba
    reference-counts at every link."""
    base_pos, base_w, base_alpha, base_a = base
    for i in range(3):
        op[i] = base_pos[i] if p < 0 else origin[p, i]
        wp[i] = base_w[i] if p < 0 else w[p, i]
        alpha_p[i] = base_alpha[i] if p < 0 else alpha[p, i]
        acc_p[i] = base_a[i] if p < 0 else acc[p, i]


@inline_kernel
def velocity_torques(chain, data):
    """The joints' bias torques ``data.C`` (M qdd + C = the joints' generalised forces):
    the Coriolis and centrifugal torques at the links' frames and velocities and the
    base's acceleration's, the inverse dynamics of the chain at zero joint acceleration
    and no gravity. Each link's force f = m a_c and moment
    n = I alpha + w x I w about its centre of mass c are summed over each link's subtree as
    the force F and the moment N about the world's origin (c x f + n); joint i (axis z_i
    through o_i) carries z_i . (N - o_i x F)."""
    R, origin, w, C = data.R, data.origin, data.w, data.C
    n_links, parent, dof = chain.parent.size, chain.parent, chain.dof
    z = np.empty((n_links, 3))
    _joint_axes(chain, R, z)
    alpha, acc = np.empty((n_links, 3)), np.empty((n_links, 3))
    _accelerations(chain, data, z, alpha, acc)
    force, moment = np.zeros((n_links, 3)), np.zeros((n_links, 3))
    r, t, u, Iw, c = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for link in range(n_links):
        m = chain.mass[link]
        if m <= 0.0:
            continue
        matvec(R[link], chain.com[link], r)
        cross(alpha[link], r, t)
        cross(w[link], r, u)
        cross(w[link], u, c)
        for a in range(3):
            force[link, a] = m * (acc[link, a] + t[a] + c[a])
            c[a] = origin[link, a] + r[a]
        _world_inertia_times(R[link], chain.inertia[link], alpha[link], moment[link])
        _world_inertia_times(R[link], chain.inertia[link], w[link], Iw)
        cross(w[link], Iw, t)
        cross(c, force[link], u)
        for a in range(3):
            moment[link, a] += t[a] + u[a]
    C[:] = 0.0
    for link in range(n_links - 1, -1, -1):        # a parent comes before its children
        p = parent[link]
        if dof[link] >= 0:
            cross(origin[link], force[link], t)
            C[dof[link]] = dot(z[link], moment[link]) - dot(z[link], t)
        if p >= 0:
            for a in range(3):
                force[p, a] += force[link, a]
                moment[p, a] += moment[link, a]


@inline_kernel
def _world_inertia_times(R, principal, x, out):
    """Write R diag(principal) R^T x into ``out``: a link's inertia in the world frame
    times ``x``."""
    l0 = (R[0, 0] * x[0] + R[1, 0] * x[1] + R[2, 0] * x[2]) * principal[0]
    l1 = (R[0, 1] * x[0] + R[1, 1] * x[1] + R[2, 1] * x[2]) * principal[1]
    l2 = (R[0, 2] * x[0] + R[1, 2] * x[1] + R[2, 2] * x[2]) * principal[2]
    for i in range(3):
        out[i] = R[i, 0] * l0 + R[i, 1] * l1 + R[i, 2] * l2


@inline_kernel
def apparent_inertia(chain, data):
    """Each joint's apparent inertia ``data.J``: J_i = 1 / (M^-1)_ii, the inertia joint i
    'feels' with the others free (the I element its 1-junction sees), M factored along the
    joints' tree (:mod:`~emg_hand_sim.simulator.tree_ldl`)."""
    out = data.J
    factored = data.M.copy()
    factor(factored, chain.joint_parent)
    inverse_diagonal(factored, chain.joint_parent, out, np.empty(out.size))
    for i in range(out.size):
        out[i] = 1.0 / out[i]


@kernel
def add_generalised_force(chain, data, link, point, force, out):
    """Add to ``out`` (by joint position) the joints' torques of a ``force`` [N] on
    ``link`` at world ``point``: z_k . ((point - o_k) x force) for each revolute joint k
    on the link's way to the base."""
    add_scaled_generalised_force(lever_tree(chain, data), link, point, force, 1.0, out)


@kernel
def add_scaled_generalised_force(tree, link, point, force, scale, out):
    """:func:`add_generalised_force` of ``scale`` times ``force`` (without a vector of
    its own), on the chain's :func:`lever_tree` (the contacts take it at every step for
    every contact)."""
    parent, dof, axis, R, origin = tree
    f0, f1, f2 = scale * force[0], scale * force[1], scale * force[2]
    a = link
    while a >= 0:
        if dof[a] >= 0:
            d0, d1, d2 = point[0] - origin[a, 0], point[1] - origin[a, 1], \
                point[2] - origin[a, 2]
            m0, m1, m2 = d1 * f2 - d2 * f1, d2 * f0 - d0 * f2, d0 * f1 - d1 * f0
            Ra, x = R[a], axis[a]
            z0 = Ra[0, 0] * x[0] + Ra[0, 1] * x[1] + Ra[0, 2] * x[2]
            z1 = Ra[1, 0] * x[0] + Ra[1, 1] * x[1] + Ra[1, 2] * x[2]
            z2 = Ra[2, 0] * x[0] + Ra[2, 1] * x[1] + Ra[2, 2] * x[2]
            out[dof[a]] += z0 * m0 + z1 * m1 + z2 * m2
        a = parent[a]


@kernel
def contact_wrenches(chain, data, seg_links, ij, vec, centre, torque, wrench):
    """The contact rows' (:func:`~emg_hand_sim.simulator.contact_model.no_contacts`)
    forces as the joints' torques, added to ``torque``, and as the object's force and
    moment about ``centre``, into ``wrench`` (6,): :func:`tree_wrenches` on the chain's
    :func:`lever_tree`."""
    tree_wrenches(lever_tree(chain, data), seg_links, ij, vec, centre, torque, wrench)


@inline_kernel
def lever_tree(chain, data):
    """What a force's torques on the joints read (:func:`add_scaled_generalised_force`):
    the chain's parent, dof and axis and the links' R and origin, the arrays rather than
    the records for the kernels run for every contact
    (:mod:`~emg_hand_sim.simulator.step`)."""
    return chain.parent, chain.dof, chain.axis, data.R, data.origin


@kernel
def tree_wrenches(tree, seg_links, ij, vec, centre, torque, wrench):
    """:func:`contact_wrenches` on the chain's :func:`lever_tree`: each row's force on b,
    ``vec[i, 3]``, acts on b at its point ``vec[i, 1]`` (segment ``ij[i, 1]``, the object,
    or the table, which it does not move) and, reversed, on segment ``ij[i, 0]`` at its
    point ``vec[i, 0]``."""
    wrench[:] = 0.0
    arm, moment = np.empty(3), np.empty(3)
    for i in range(ij.shape[0]):
        add_scaled_generalised_force(tree, seg_links[ij[i, 0]], vec[i, 0], vec[i, 3], -1.0,
                                     torque)
        if ij[i, 1] >= 0:
            add_scaled_generalised_force(tree, seg_links[ij[i, 1]], vec[i, 1], vec[i, 3], 1.0,
                                         torque)
            continue
        if ij[i, 1] != OBJECT:                     # the table takes its force unmoved
            continue
        for k in range(3):
            arm[k] = vec[i, 1, k] - centre[k]
        cross(arm, vec[i, 3], moment)
        for k in range(3):
            wrench[k] += vec[i, 3, k]
            wrench[3 + k] += moment[k]


jit.refresh_module(globals(), jit, contact_model, kinematics, maths, tree_ldl)
