"""The hand's forward kinematics as machine code: every link's frame, velocity and state
row from the joints' and the base's (:class:`~emg_hand_sim.simulator.chain.ChainData`),
without a Bullet call per link. The tests hold the rows to ``getLinkStates``.

For link l with parent p (the base for a root link), joint frame (R_j, o_l) = (R_p R_jp,
o_p + R_p t_jp), link frame R_l = R_j Rot(a_l, q_l); angular velocity w_l = w_p + R_l a_l
qd_l, frame-origin velocity v_l = v_p + w_p x (o_l - o_p).
"""
from __future__ import annotations

import numpy as np

from emg_hand_sim.common import jit
from emg_hand_sim.common.jit import inline_kernel, kernel
from emg_hand_sim.simulator import maths
from emg_hand_sim.simulator.maths import axis_rotation, cross, matmul, matrix_to_quat, matvec


@inline_kernel
def frames(chain, data):
    """Every link's frame (``data.R``, ``data.origin``), angular velocity ``data.w`` and
    frame-origin velocity ``data.v`` at the joints' state ``data.q``, ``data.qd`` and the
    base's (``data.base_*``)."""
    R, origin, w, v, q, qd = data.R, data.origin, data.w, data.v, data.q, data.qd
    rot, Rj, Rp = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    t, arm, wv, z = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    op, wp, vp = np.empty(3), np.empty(3), np.empty(3)
    base = (data.base_rot, data.base_pos, data.base_w, data.base_v)
    for link in range(chain.parent.size):
        parent_frame(base, R, origin, w, v, chain.parent[link], Rp, op, wp, vp)
        matmul(Rp, chain.joint_rot[link], Rj)
        matvec(Rp, chain.joint_pos[link], t)
        for i in range(3):
            origin[link, i] = op[i] + t[i]
        k = chain.dof[link]
        if k >= 0:
            axis_rotation(chain.axis[link], q[k], rot)
            matmul(Rj, rot, R[link])
        else:
            R[link] = Rj
        for i in range(3):
            arm[i] = origin[link, i] - op[i]
        cross(wp, arm, wv)
        for i in range(3):
            v[link, i] = vp[i] + wv[i]
            w[link, i] = wp[i]
        if k >= 0:
            matvec(R[link], chain.axis[link], z)
            for i in range(3):
                w[link, i] += z[i] * qd[k]


@kernel
def parent_frame(base, R, origin, w, v, p, Rp, op, wp, vp):
    """Link ``p``'s frame rotation, origin, angular velocity and origin velocity, or for -1
    the base's (``base``: its rotation, origin, angular and linear velocity), copied into
    ``Rp``, ``op``, ``wp``, ``vp``: a copy rather than a view that is one array or another,
    which numba reference-counts at every link."""
    base_rot, base_pos, base_w, base_v = base
    for i in range(3):
        op[i] = base_pos[i] if p < 0 else origin[p, i]
        wp[i] = base_w[i] if p < 0 else w[p, i]
        vp[i] = base_v[i] if p < 0 else v[p, i]
        for j in range(3):
            Rp[i, j] = base_rot[i, j] if p < 0 else R[p, i, j]


@inline_kernel
def link_rows(chain, data, orientation=True):
    """The links' frames (:func:`frames`) and their rows of ``getLinkStates``
    (:data:`~emg_hand_sim.simulator.chain.LINK_ROW` each) into ``data.rows``; without
    ``orientation`` their orientation columns are left as they were (the frames'
    rotations are in ``data.R``)."""
    frames(chain, data)
    R, origin, w, v, rows, com = data.R, data.origin, data.w, data.v, data.rows, chain.com
    quat, arm, wc = np.empty(4), np.empty(3), np.empty(3)
    for link in range(chain.parent.size):
        matvec(R[link], com[link], arm)
        cross(w[link], arm, wc)
        for i in range(3):
            rows[link, i] = origin[link, i] + arm[i]
            rows[link, 7 + i] = com[link, i]
            rows[link, 10 + i] = 0.0
            rows[link, 14 + i] = origin[link, i]
            rows[link, 21 + i] = v[link, i] + wc[i]
            rows[link, 24 + i] = w[link, i]
        rows[link, 13] = 1.0
        if orientation:
            matrix_to_quat(R[link], quat)
            for i in range(4):
                rows[link, 3 + i] = quat[i]
                rows[link, 17 + i] = quat[i]


jit.refresh_module(globals(), jit, maths)
