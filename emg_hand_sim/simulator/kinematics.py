"""The hand's multibody as machine code: every link's pose and velocity from the joints'
(forward kinematics of the chain Bullet loaded), the joints' mass matrix and the torques
gravity puts on them, without a Bullet call per link.

The chain is read once from Bullet (:func:`chain_of`): each link's parent, its joint's
frame in the parent's frame, axis and type, its mass, centre of mass and principal
inertia (the inertial frames are not rotated against the links' frames, as
:func:`emg_hand_sim.simulator.scene.load_hand` checks). :meth:`Kinematics.link_rows` then
gives the rows ``getLinkStates`` returns (:data:`LINK_ROW`),
:meth:`Kinematics.mass_matrix_and_gravity` the matrix ``calculateMassMatrix`` returns and
the generalised force of gravity (minus the potential energy's gradient). The tests hold
each to Bullet's. Bullet's ``calculateInverseDynamics`` takes a fixed base as unrotated
(its gravity torques are those of the hand standing upright), so it is not the reference
for gravity here.

For link l with parent p, joint frame (R_j, o_l) = (R_p R_jp, o_p + R_p t_jp), link frame
R_l = R_j Rot(a_l, q_l); angular velocity w_l = w_p + R_l a_l qd_l, frame-origin velocity
v_l = v_p + w_p x (o_l - o_p). Column k of the centre-of-mass Jacobian of link l, for
each revolute joint k on its way to the base, is (z_k x (c_l - o_k), z_k), so that
M = sum_l m_l Jv^T Jv + Jw^T I_l Jw and the gravity force G = sum_l Jv^T m_l g.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from emg_hand_sim.common.jit import inline_kernel, kernel
from emg_hand_sim.simulator.contact_kernel import _cross

#: Values per link in :meth:`Kinematics.link_rows`, as ``getLinkStates`` (with
#: velocities) gives them: centre of mass [0:3] and its orientation [3:7], the centre of
#: mass in the link frame [7:10] and its orientation [10:14], the link frame's origin
#: [14:17] and orientation [17:21], the centre of mass's linear velocity [21:24] and the
#: link's angular velocity [24:27].
LINK_ROW = 27


@dataclass
class Chain:
    """The multibody's links as arrays, in Bullet's link order (a parent before its
    children)."""

    parent: np.ndarray        # (L,) parent link, -1: the base
    dof: np.ndarray           # (L,) the link's joint's position among the joints, -1: fixed
    joint_pos: np.ndarray     # (L, 3) joint frame origin in the parent's link frame
    joint_rot: np.ndarray     # (L, 3, 3) joint frame rotation against the parent's
    axis: np.ndarray          # (L, 3) joint axis in the link's frame
    mass: np.ndarray          # (L,)
    com: np.ndarray           # (L, 3) centre of mass in the link's frame
    inertia: np.ndarray       # (L, 3) principal moments about the centre of mass
    base_pos: np.ndarray      # (3,) the base's link frame in the world
    base_rot: np.ndarray      # (3, 3)


def _quat_matrix(q) -> np.ndarray:
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def chain_of(pb, client: int, body: int, joint_ids) -> Chain:
    """The chain of a fixed-base multibody loaded in Bullet; ``joint_ids``: the Bullet
    joint index of each joint position."""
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
                     _quat_matrix(info[15]).T, np.array(info[13], float)))
    dyn = [pb.getDynamicsInfo(body, i, physicsClientId=client) for i in range(n)]
    pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    base_rot = _quat_matrix(orn)
    return Chain(
        parent=np.array([r[0] for r in rows], dtype=np.int64),
        dof=np.array([r[1] for r in rows], dtype=np.int64),
        joint_pos=np.array([r[2] for r in rows]), joint_rot=np.array([r[3] for r in rows]),
        axis=np.array([r[4] for r in rows]), mass=np.array([d[0] for d in dyn]),
        com=com, inertia=np.array([d[2] for d in dyn]),
        # The base's link frame: Bullet reports the base's inertial frame.
        base_pos=np.array(pos) - base_rot @ base_com, base_rot=base_rot)


@kernel
def _rotation(axis, angle, out):
    """Rodrigues: the rotation by ``angle`` about the unit ``axis`` into ``out``."""
    c, s = np.cos(angle), np.sin(angle)
    x, y, z = axis[0], axis[1], axis[2]
    t = 1.0 - c
    out[0, 0], out[0, 1], out[0, 2] = c + x * x * t, x * y * t - z * s, x * z * t + y * s
    out[1, 0], out[1, 1], out[1, 2] = y * x * t + z * s, c + y * y * t, y * z * t - x * s
    out[2, 0], out[2, 1], out[2, 2] = z * x * t - y * s, z * y * t + x * s, c + z * z * t


@kernel
def _quaternion(R, out):
    """The unit quaternion (x, y, z, w) of rotation ``R`` into ``out`` (Shepperd)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0.0:
        s = 2.0 * np.sqrt(tr + 1.0)
        out[3], out[0] = 0.25 * s, (R[2, 1] - R[1, 2]) / s
        out[1], out[2] = (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        out[3], out[0] = (R[2, 1] - R[1, 2]) / s, 0.25 * s
        out[1], out[2] = (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        out[3], out[0] = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s
        out[1], out[2] = 0.25 * s, (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        out[3], out[0] = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s
        out[1], out[2] = (R[1, 2] + R[2, 1]) / s, 0.25 * s


@inline_kernel
def _matmul(A, B, out):
    """Write A B of 3x3 matrices into ``out`` (in loops: numba's @ calls BLAS, slow for
    3x3)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@inline_kernel
def _matvec(A, x, out):
    """Write A x of a 3x3 matrix and a 3-vector into ``out``."""
    for i in range(3):
        out[i] = A[i, 0] * x[0] + A[i, 1] * x[1] + A[i, 2] * x[2]


@inline_kernel
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@kernel
def frames(parent, dof, joint_pos, joint_rot, axis, base_pos, base_rot, q, qd,
           R, origin, w, v):
    """Every link's frame (``R``, ``origin``), angular velocity ``w`` and frame-origin
    velocity ``v`` for joint positions ``q`` and velocities ``qd`` (by joint position)."""
    rot, Rj = np.empty((3, 3)), np.empty((3, 3))
    t, arm, wv, z = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for link in range(parent.size):
        p = parent[link]
        Rp = base_rot if p < 0 else R[p]
        op = base_pos if p < 0 else origin[p]
        _matmul(Rp, joint_rot[link], Rj)
        _matvec(Rp, joint_pos[link], t)
        for i in range(3):
            origin[link, i] = op[i] + t[i]
        k = dof[link]
        if k >= 0:
            _rotation(axis[link], q[k], rot)
            _matmul(Rj, rot, R[link])
        else:
            R[link] = Rj
        if p < 0:
            w[link] = 0.0
            v[link] = 0.0
        else:
            for i in range(3):
                arm[i] = origin[link, i] - origin[p, i]
            _cross(w[p], arm, wv)
            for i in range(3):
                v[link, i] = v[p, i] + wv[i]
                w[link, i] = w[p, i]
        if k >= 0:
            _matvec(R[link], axis[link], z)
            for i in range(3):
                w[link, i] += z[i] * qd[k]


@kernel
def link_rows_kernel(parent, dof, joint_pos, joint_rot, axis, com, base_pos, base_rot,
                     q, qd, R, origin, w, v, rows, orientation=True):
    """The rows of ``getLinkStates`` (:data:`LINK_ROW` each) into ``rows``; without
    ``orientation`` their orientation columns are left as they were (the frames' rotations
    are in ``R``)."""
    frames(parent, dof, joint_pos, joint_rot, axis, base_pos, base_rot, q, qd, R, origin,
           w, v)
    quat, arm, wc = np.empty(4), np.empty(3), np.empty(3)
    for link in range(parent.size):
        _matvec(R[link], com[link], arm)
        if orientation:
            _quaternion(R[link], quat)
        _cross(w[link], arm, wc)
        for i in range(3):
            rows[link, i] = origin[link, i] + arm[i]
            rows[link, 7 + i] = com[link, i]
            rows[link, 10 + i] = 0.0
            rows[link, 14 + i] = origin[link, i]
            rows[link, 21 + i] = v[link, i] + wc[i]
            rows[link, 24 + i] = w[link, i]
        for i in range(4):
            rows[link, 3 + i] = quat[i]
            rows[link, 17 + i] = quat[i]
        rows[link, 13] = 1.0


@kernel
def _composites(parent, mass, com, inertia, R, origin, s0, s1, s2):
    """Each link's subtree (the link and all it carries) as composite sums in the world
    frame: mass ``s0``, first moment ``s1`` (sum of m c) and inertia about the world's
    origin ``s2`` (sum of R I R^T + m (|c|^2 E - c c^T))."""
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


@kernel
def _joint_axes(dof, axis, R, z):
    """Every link's joint axis in the world frame into ``z`` (L, 3)."""
    for link in range(dof.size):
        for a in range(3):
            z[link, a] = R[link, a, 0] * axis[link, 0] + R[link, a, 1] * axis[link, 1] \
                + R[link, a, 2] * axis[link, 2]


@kernel
def mass_matrix_kernel(parent, dof, axis, mass, com, inertia, gravity, R, origin, M, G):
    """The joints' mass matrix ``M`` and generalised gravity force ``G`` at the frames
    :func:`frames` computed last, by composite rigid bodies: a unit rate of joint i (axis
    z_i through its link's origin o_i) turns its subtree C (mass m, centre c, inertia I_o
    about o_i), whose momentum is P = m z_i x (c - o_i) and angular momentum about o_j
    H_j = I_o z_i + (o_i - o_j) x P; M_ji = z_j . H_j for every joint j on its way to
    the base, and G_i = z_i . ((c - o_i) x m g)."""
    n_links = parent.size
    M[:, :] = 0.0                     # joints of different digits do not couple
    s0, s1, s2 = np.empty(n_links), np.empty((n_links, 3)), np.empty((n_links, 3, 3))
    _composites(parent, mass, com, inertia, R, origin, s0, s1, s2)
    z = np.empty((n_links, 3))
    _joint_axes(dof, axis, R, z)
    io, h, p, d = np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3)
    for link in range(n_links):
        i = dof[link]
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
        _matvec(io, z[link], h)
        _cross(z[link], d, p)
        G[i] = z[link, 0] * (d[1] * gravity[2] - d[2] * gravity[1]) \
            + z[link, 1] * (d[2] * gravity[0] - d[0] * gravity[2]) \
            + z[link, 2] * (d[0] * gravity[1] - d[1] * gravity[0])
        _mass_column(parent, dof, origin, z, link, i, h, p, M)


@kernel
def _mass_column(parent, dof, origin, z, link, i, h, p, M):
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


@kernel
def _accelerations(parent, dof, R, origin, w, qd, z, alpha, acc):
    """Every link's angular acceleration ``alpha`` and frame-origin acceleration ``acc``
    at the velocities of :func:`frames` and no joint acceleration: a joint's axis z turns
    with its parent, alpha_l = alpha_p + (w_p x z_l) qd_l, and the origin, fixed in the
    parent, acc_l = acc_p + alpha_p x d + w_p x (w_p x d), d = o_l - o_p."""
    d, t, u = np.empty(3), np.empty(3), np.empty(3)
    for link in range(parent.size):
        p = parent[link]
        if p < 0:
            alpha[link] = 0.0
            acc[link] = 0.0
            continue
        for i in range(3):
            d[i] = origin[link, i] - origin[p, i]
        _cross(alpha[p], d, t)
        _cross(w[p], d, u)
        for i in range(3):
            acc[link, i] = acc[p, i] + t[i]
        _cross(w[p], u, t)
        for i in range(3):
            acc[link, i] += t[i]
            alpha[link, i] = alpha[p, i]
        k = dof[link]
        if k >= 0:
            _cross(w[p], z[link], t)
            for i in range(3):
                alpha[link, i] += t[i] * qd[k]


@kernel
def velocity_torque_kernel(parent, dof, axis, mass, com, inertia, R, origin, w, qd, C):
    """The joints' Coriolis and centrifugal torques ``C`` (M qdd + C = the joints'
    generalised forces) at the frames and velocities :func:`frames` computed last:
    the inverse dynamics of the chain at zero joint acceleration and no gravity. Each
    link's force f = m a_c and moment n = I alpha + w x I w about its centre of mass c
    are summed over each link's subtree as the force F and the moment N about the world's
    origin (c x f + n); joint i (axis z_i through o_i) carries z_i . (N - o_i x F)."""
    n_links = parent.size
    z = np.empty((n_links, 3))
    _joint_axes(dof, axis, R, z)
    alpha, acc = np.empty((n_links, 3)), np.empty((n_links, 3))
    _accelerations(parent, dof, R, origin, w, qd, z, alpha, acc)
    force, moment = np.zeros((n_links, 3)), np.zeros((n_links, 3))
    r, t, u, Iw, c = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for link in range(n_links):
        m = mass[link]
        if m <= 0.0:
            continue
        _matvec(R[link], com[link], r)
        _cross(alpha[link], r, t)
        _cross(w[link], r, u)
        _cross(w[link], u, c)
        for a in range(3):
            force[link, a] = m * (acc[link, a] + t[a] + c[a])
            c[a] = origin[link, a] + r[a]
        _world_inertia_times(R[link], inertia[link], alpha[link], moment[link])
        _world_inertia_times(R[link], inertia[link], w[link], Iw)
        _cross(w[link], Iw, t)
        _cross(c, force[link], u)
        for a in range(3):
            moment[link, a] += t[a] + u[a]
    C[:] = 0.0
    for link in range(n_links - 1, -1, -1):        # a parent comes before its children
        p = parent[link]
        if dof[link] >= 0:
            _cross(origin[link], force[link], t)
            C[dof[link]] = _dot(z[link], moment[link]) - _dot(z[link], t)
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


@kernel
def state_kernel(parent, dof, joint_pos, joint_rot, axis, mass, com, inertia, base_pos,
                 base_rot, gravity, q, qd, R, origin, w, v, rows, M, G, C, orientation=True):
    """At joint positions ``q`` and velocities ``qd``: the link rows (``orientation``: as
    :func:`link_rows_kernel`), M and G, and C (:func:`link_rows_kernel`,
    :func:`mass_matrix_kernel`, :func:`velocity_torque_kernel`) in one call."""
    link_rows_kernel(parent, dof, joint_pos, joint_rot, axis, com, base_pos, base_rot, q, qd,
                     R, origin, w, v, rows, orientation)
    mass_matrix_kernel(parent, dof, axis, mass, com, inertia, gravity, R, origin, M, G)
    velocity_torque_kernel(parent, dof, axis, mass, com, inertia, R, origin, w, qd, C)


@kernel
def add_generalised_force(parent, dof, axis, R, origin, link, point, force, out):
    """Add to ``out`` (by joint position) the joints' torques of a ``force`` [N] on
    ``link`` at world ``point``: z_k . ((point - o_k) x force) for each revolute joint k
    on the link's way to the base."""
    add_scaled_generalised_force(parent, dof, axis, R, origin, link, point, force, 1.0, out)


@inline_kernel
def add_scaled_generalised_force(parent, dof, axis, R, origin, link, point, force, scale,
                                 out):
    """:func:`add_generalised_force` of ``scale`` times ``force`` (without a vector of
    its own: the solved contacts take it at every step for every contact)."""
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
def contact_wrenches(parent, dof, axis, R, origin, seg_links, ij, vec, centre, torque,
                     wrench):
    """The contact rows' (:func:`~emg_hand_sim.simulator.contact_model.no_contacts`)
    forces as the joints' torques, added to ``torque``, and as the object's force and
    moment about ``centre``, into ``wrench`` (6,): each row's force on b, ``vec[i, 3]``,
    acts on b at its point ``vec[i, 1]`` (the object, or segment ``ij[i, 1]``) and,
    reversed, on segment ``ij[i, 0]`` at its point ``vec[i, 0]``."""
    wrench[:] = 0.0
    reverse, arm, moment = np.empty(3), np.empty(3), np.empty(3)
    for i in range(ij.shape[0]):
        for k in range(3):
            reverse[k] = -vec[i, 3, k]
        add_generalised_force(parent, dof, axis, R, origin, seg_links[ij[i, 0]], vec[i, 0],
                              reverse, torque)
        if ij[i, 1] >= 0:
            add_generalised_force(parent, dof, axis, R, origin, seg_links[ij[i, 1]],
                                  vec[i, 1], vec[i, 3], torque)
            continue
        for k in range(3):
            arm[k] = vec[i, 1, k] - centre[k]
        _cross(arm, vec[i, 3], moment)
        for k in range(3):
            wrench[k] += vec[i, 3, k]
            wrench[3 + k] += moment[k]


class Kinematics:
    """The chain's link states, mass matrix and gravity torques, computed in machine code
    from the joints' positions and velocities."""

    def __init__(self, chain: Chain, gravity: float):
        self.chain = chain
        n_links, n_dof = chain.parent.size, int(chain.dof.max()) + 1
        self.gravity = np.array([0.0, 0.0, -gravity])
        self.R = np.zeros((n_links, 3, 3))
        self.origin = np.zeros((n_links, 3))
        self.w = np.zeros((n_links, 3))
        self.v = np.zeros((n_links, 3))
        self.rows = np.zeros((n_links, LINK_ROW))
        self.M = np.zeros((n_dof, n_dof))
        self.G = np.zeros(n_dof)
        self.C = np.zeros(n_dof)

    def update(self, q, qd) -> np.ndarray:
        """The link rows (returned), :attr:`M`, :attr:`G` and :attr:`C` at joint positions
        ``q`` and velocities ``qd`` (float arrays), in one compiled call."""
        c = self.chain
        state_kernel(c.parent, c.dof, c.joint_pos, c.joint_rot, c.axis, c.mass, c.com,
                     c.inertia, c.base_pos, c.base_rot, self.gravity, q, qd, self.R,
                     self.origin, self.w, self.v, self.rows, self.M, self.G, self.C)
        return self.rows

    def link_rows(self, q, qd) -> np.ndarray:
        """Every link's state as ``getLinkStates`` gives it (with velocities), by link."""
        c = self.chain
        link_rows_kernel(c.parent, c.dof, c.joint_pos, c.joint_rot, c.axis, c.com,
                         c.base_pos, c.base_rot, np.asarray(q, float), np.asarray(qd, float),
                         self.R, self.origin, self.w, self.v, self.rows)
        return self.rows

    def add_force(self, link: int, point, force, out) -> None:
        """Add the joints' torques of ``force`` [N] on ``link`` at world ``point`` [m] to
        ``out``, at the pose of the last :meth:`link_rows`."""
        c = self.chain
        add_generalised_force(c.parent, c.dof, c.axis, self.R, self.origin, link,
                              np.asarray(point, float), np.asarray(force, float), out)

    def contact_wrenches(self, seg_links, ij, vec, centre, torque, wrench) -> None:
        """:func:`contact_wrenches` at the pose of the last :meth:`link_rows`."""
        c = self.chain
        contact_wrenches(c.parent, c.dof, c.axis, self.R, self.origin, seg_links, ij, vec,
                         centre, torque, wrench)

    def velocity_torque(self, qd) -> np.ndarray:
        """The Coriolis and centrifugal torques C by joint position (``M qdd + C`` is the
        joints' generalised force), at the pose and velocities ``qd`` of the last
        :meth:`link_rows`."""
        c = self.chain
        velocity_torque_kernel(c.parent, c.dof, c.axis, c.mass, c.com, c.inertia, self.R,
                               self.origin, self.w, np.asarray(qd, float), self.C)
        return self.C

    def mass_matrix_and_gravity(self) -> tuple[np.ndarray, np.ndarray]:
        """(M, G) by joint position, at the pose of the last :meth:`link_rows`."""
        c = self.chain
        mass_matrix_kernel(c.parent, c.dof, c.axis, c.mass, c.com, c.inertia, self.gravity,
                           self.R, self.origin, self.M, self.G)
        return self.M, self.G
