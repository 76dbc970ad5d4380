"""The paper's contact model for one simulator step, compiled with numba: the same
computation as :mod:`emg_hand_sim.simulator.contact` and ``HandSimulation``'s reference path
(``contact_backend="numpy"``), written as loops over plain floats so that it runs as
machine code. Pure Python source, no rclpy; ``NUMBA_DISABLE_JIT=1`` runs it as Python.

What it computes, per step, from every link's state (one ``getLinkStates`` row each):

- each hand ellipsoid against the object: analytic against the box's faces
  (:func:`contact.ellipsoids_box`), or the tracked ellipsoid-ellipsoid closest points
  against a sphere (:class:`contact.EllipsoidPair`: a search over directions the first
  time, then Newton's method on the sphere of normals from the previous solution);
- the fingertip pairs of neighbouring digits, skipped while a lower bound of their Δ
  says they are more than 2 mm apart, solved and tracked otherwise;
- for every contact with Δ < 0: the viscoelastic force (:func:`contact.viscoelastic_force`)
  with the normal spring-damper integrated implicitly over the pair's effective mass and
  the friction limited to what stops the slip within the step (its torques on the joints
  and its wrench on the object are the compiled kinematics', from these rows:
  :func:`emg_hand_sim.simulator.kinematics.contact_wrenches`).

The tests hold it to the numpy path on the same states, and its primitives to
brute-force searches.
"""
from __future__ import annotations

import math

import numpy as np

from emg_hand_sim.common.jit import kernel

# Layout of the packed inputs (see HandSimulation._kernel_inputs).
OBJ_PRESENT, OBJ_SHAPE, OBJ_POS, OBJ_QUAT, OBJ_VEL, OBJ_ANG, OBJ_HALF, OBJ_REACH, \
    OBJ_MASS, OBJ_INERTIA_MIN = 0, 1, 2, 5, 9, 12, 15, 18, 19, 20
OBJ_SIZE = 21
SHAPE_BOX, SHAPE_SPHERE = 0.0, 1.0
(PRM_STIFFNESS, PRM_DAMPING, PRM_FRICTION, PRM_SLIP, PRM_H, PRM_TOL,
 PRM_MAX_ITER) = range(7)
PRM_SIZE = 7
PAIR_REACH = 0.002      # [m] pairs whose lower bound of Δ is at least this are skipped
LEVER_SQ_FLOOR = 1e-8   # [m^2] added to a contact's squared lever about a joint
MOBILITY_FLOOR = 1e-9   # [1/kg] least mobility in the friction limit


@kernel
def quat_to_matrix(q, R):
    """R (3x3) from the unit quaternion q (x, y, z, w), PyBullet's order."""
    x, y, z, w = q[0], q[1], q[2], q[3]
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - z * w)
    R[0, 2] = 2.0 * (x * z + y * w)
    R[1, 0] = 2.0 * (x * y + z * w)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - x * w)
    R[2, 0] = 2.0 * (x * z - y * w)
    R[2, 1] = 2.0 * (y * z + x * w)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@kernel
def _ellipsoid_matrix(R, r2, M):
    """M = R diag(r2) R^T."""
    for a in range(3):
        for b in range(3):
            M[a, b] = R[a, 0] * r2[0] * R[b, 0] + R[a, 1] * r2[1] * R[b, 1] \
                + R[a, 2] * r2[2] * R[b, 2]


@kernel
def _quad(M, u):
    """u^T M u."""
    s = 0.0
    for a in range(3):
        s += u[a] * (M[a, 0] * u[0] + M[a, 1] * u[1] + M[a, 2] * u[2])
    return s


@kernel
def _support(c, M, u, sign, x):
    """h(sign u) of the ellipsoid (c, M); its surface point with outward normal sign u
    into x."""
    mu0 = sign * (M[0, 0] * u[0] + M[0, 1] * u[1] + M[0, 2] * u[2])
    mu1 = sign * (M[1, 0] * u[0] + M[1, 1] * u[1] + M[1, 2] * u[2])
    mu2 = sign * (M[2, 0] * u[0] + M[2, 1] * u[1] + M[2, 2] * u[2])
    q = sign * (u[0] * mu0 + u[1] * mu1 + u[2] * mu2)
    s = math.sqrt(max(q, 1e-300))
    x[0] = c[0] + mu0 / s
    x[1] = c[1] + mu1 / s
    x[2] = c[2] + mu2 / s
    return sign * (u[0] * c[0] + u[1] * c[1] + u[2] * c[2]) + s


@kernel
def _gap(ci, Mi, cj, Mj, u, xi, xj):
    """s(u) = -h_i(u) - h_j(-u), with the support points x_i(u), x_j(-u)."""
    return -_support(ci, Mi, u, 1.0, xi) - _support(cj, Mj, u, -1.0, xj)


@kernel
def box_contact(c, M, bc, R, half, pa, pb, n):
    """The ellipsoid (c, M) against the box (centre bc, rotation R, half extents): Δ, with
    the point on the ellipsoid (pa), on the box (pb) and the normal from ellipsoid to box
    (n), as :func:`contact.ellipsoids_box` (on ties the first face: +x, -x, +y, ...)."""
    best, best_f, best_sign, best_sigma = -math.inf, 0, 1.0, 1.0
    for f in range(3):
        e0, e1, e2 = R[0, f], R[1, f], R[2, f]          # the face's axis
        proj = (c[0] - bc[0]) * e0 + (c[1] - bc[1]) * e1 + (c[2] - bc[2]) * e2
        sigma = math.sqrt(e0 * (M[0, 0] * e0 + M[0, 1] * e1 + M[0, 2] * e2)
                          + e1 * (M[1, 0] * e0 + M[1, 1] * e1 + M[1, 2] * e2)
                          + e2 * (M[2, 0] * e0 + M[2, 1] * e1 + M[2, 2] * e2))
        d = abs(proj) - sigma - half[f]
        if d > best or f == 0:
            best, best_f, best_sign, best_sigma = d, f, 1.0 if proj >= 0 else -1.0, sigma
    f = best_f
    for a in range(3):
        me = M[a, 0] * R[0, f] + M[a, 1] * R[1, f] + M[a, 2] * R[2, f]
        pa[a] = c[a] - best_sign / best_sigma * me
        out = best_sign * R[a, f]                     # the face's outward normal
        pb[a] = pa[a] - best * out
        n[a] = -out
    return best


@kernel
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@kernel
def _initial_normal(ci, Mi, cj, Mj, u, search, xi, xj):
    """The first solution's start, into u: the best of the line of centres and the search
    directions (on ties the first, as numpy's argmax)."""
    d0, d1, d2 = cj[0] - ci[0], cj[1] - ci[1], cj[2] - ci[2]
    dn = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    best = -math.inf
    if dn != 0:
        u[0], u[1], u[2] = d0 / dn, d1 / dn, d2 / dn
        best = _gap(ci, Mi, cj, Mj, u, xi, xj)
    for k in range(search.shape[0]):
        v = _gap(ci, Mi, cj, Mj, search[k], xi, xj)
        if v > best:
            best = v
            u[:] = search[k]


@kernel
def _tangent_basis(u, a, t1, t2):
    """An orthonormal basis (t1, t2) of the sphere's tangent plane at u (a: scratch)."""
    a[0], a[1], a[2] = (1.0, 0.0, 0.0) if abs(u[0]) < 0.9 else (0.0, 1.0, 0.0)
    _cross(u, a, t1)
    nt = math.sqrt(t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2])
    t1 /= nt
    _cross(u, t1, t2)


@kernel
def _gap_hessian(Mi, Mj, u, H, Mv):
    """The Euclidean Hessian of the gap s(u), -(Hess h_i(u) + Hess h_j(-u)), into H
    (h the support functions; Mv: scratch)."""
    H[:, :] = 0.0
    for side in range(2):
        M = Mi if side == 0 else Mj
        sg = 1.0 if side == 0 else -1.0
        for r in range(3):
            Mv[r] = sg * (M[r, 0] * u[0] + M[r, 1] * u[1] + M[r, 2] * u[2])
        q = sg * (u[0] * Mv[0] + u[1] * Mv[1] + u[2] * Mv[2])
        sq = math.sqrt(q)
        q15 = q ** 1.5
        for r in range(3):
            for c in range(3):
                H[r, c] -= M[r, c] / sq - Mv[r] * Mv[c] / q15


@kernel
def _newton_step(H, g, u, t1, t2, tol):
    """The step (s1, s2) in the tangent basis from the Riemannian gradient and Hessian on
    the sphere, T^T (H - (u.g) I) T; a short gradient step where Newton's does not
    ascend. Returns (s1, s2, |gradient|); no step once the gradient is below tol."""
    g1 = t1[0] * g[0] + t1[1] * g[1] + t1[2] * g[2]
    g2 = t2[0] * g[0] + t2[1] * g[1] + t2[2] * g[2]
    ug = u[0] * g[0] + u[1] * g[1] + u[2] * g[2]
    h11 = _bilinear(H, t1, t1) - ug
    h12 = _bilinear(H, t1, t2)
    h21 = _bilinear(H, t2, t1)
    h22 = _bilinear(H, t2, t2) - ug
    gn = math.sqrt(g1 * g1 + g2 * g2)
    if gn < tol:
        return 0.0, 0.0, gn
    det = h11 * h22 - h12 * h21
    ok = det != 0.0
    s1, s2 = 0.0, 0.0
    if ok:
        s1 = -(h22 * g1 - h12 * g2) / det
        s2 = -(-h21 * g1 + h11 * g2) / det
        ok = g1 * s1 + g2 * s2 > 0        # an ascent direction
    if not ok:
        s1 = g1 / max(1e-9, gn) * 0.1
        s2 = g2 / max(1e-9, gn) * 0.1
    return s1, s2, gn


@kernel
def _line_search(ci, Mi, cj, Mj, u, s, s1, s2, t1, t2, un, xin, xjn):
    """Halve the step from u along (s1 t1 + s2 t2) until the gap does not fall below s
    (or the step is tiny); the new normal and points into un, xin, xjn; their gap."""
    alpha = 1.0
    while True:
        for k in range(3):
            un[k] = u[k] + alpha * (s1 * t1[k] + s2 * t2[k])
        nn = math.sqrt(un[0] * un[0] + un[1] * un[1] + un[2] * un[2])
        un /= nn
        sn = _gap(ci, Mi, cj, Mj, un, xin, xjn)
        if sn >= s - 1e-15 or alpha < 1e-6:
            return sn
        alpha *= 0.5


@kernel
def pair_solve(ci, Mi, cj, Mj, u, has_u, search, tol, max_iter, xi, xj):
    """Closest points of the ellipsoids (ci, Mi) and (cj, Mj), as
    :meth:`contact.EllipsoidPair.solve`: from the normal u if has_u, else from the best of
    the line of centres and the search directions; u is updated in place. Returns Δ; the
    points into xi, xj (the normal is u). Newton's method on the sphere of normals,
    maximising the gap s(u)."""
    if not has_u:
        _initial_normal(ci, Mi, cj, Mj, u, search, xi, xj)
    s = _gap(ci, Mi, cj, Mj, u, xi, xj)
    t1, t2, a, g = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    H = np.empty((3, 3))
    un, xin, xjn, Mv = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for _ in range(max_iter):
        _tangent_basis(u, a, t1, t2)
        for k in range(3):
            g[k] = xj[k] - xi[k]                  # Euclidean gradient of s
        _gap_hessian(Mi, Mj, u, H, Mv)
        s1, s2, gn = _newton_step(H, g, u, t1, t2, tol)
        if gn < tol:
            break
        sn = _line_search(ci, Mi, cj, Mj, u, s, s1, s2, t1, t2, un, xin, xjn)
        if sn < s - 1e-15:
            break
        u[:] = un
        xi[:] = xin
        xj[:] = xjn
        s = sn
    return s


@kernel
def _bilinear(H, a, b):
    s = 0.0
    for r in range(3):
        s += a[r] * (H[r, 0] * b[0] + H[r, 1] * b[1] + H[r, 2] * b[2])
    return s


@kernel
def _velocity_at(links, li, p, out):
    """Velocity of link li's material point p: v + w x (p - com)."""
    r0, r1, r2 = p[0] - links[li, 0], p[1] - links[li, 1], p[2] - links[li, 2]
    w0, w1, w2 = links[li, 24], links[li, 25], links[li, 26]
    out[0] = links[li, 21] + w1 * r2 - w2 * r1
    out[1] = links[li, 22] + w2 * r0 - w0 * r2
    out[2] = links[li, 23] + w0 * r1 - w1 * r0


@kernel
def _mobility(links, seg_links, chain, J, s, p):
    """Sum over the joints between segment s and the palm of lever^2 / J: the inverse of
    the effective mass at its point p."""
    inv_m = 0.0
    for k in range(chain.shape[1]):
        jk = chain[s, k, 0]
        if jk < 0:
            break
        lf = seg_links[chain[s, k, 1]]
        d0, d1, d2 = p[0] - links[lf, 14], p[1] - links[lf, 15], p[2] - links[lf, 16]
        inv_m += (d0 * d0 + d1 * d1 + d2 * d2 + LEVER_SQ_FLOOR) / J[jk]
    return inv_m


@kernel
def _relative_velocity(links, seg_links, obj, i, j, pa, pb, v):
    """The velocity of b's material point pb relative to a's point pa (j = -1: the
    object), into v."""
    li = seg_links[i]
    r0, r1, r2 = pa[0] - links[li, 0], pa[1] - links[li, 1], pa[2] - links[li, 2]
    w0, w1, w2 = links[li, 24], links[li, 25], links[li, 26]
    va0 = links[li, 21] + w1 * r2 - w2 * r1
    va1 = links[li, 22] + w2 * r0 - w0 * r2
    va2 = links[li, 23] + w0 * r1 - w1 * r0
    if j < 0:
        r0, r1, r2 = pb[0] - obj[OBJ_POS], pb[1] - obj[OBJ_POS + 1], pb[2] - obj[OBJ_POS + 2]
        w0, w1, w2 = obj[OBJ_ANG], obj[OBJ_ANG + 1], obj[OBJ_ANG + 2]
        v[0] = obj[OBJ_VEL] + w1 * r2 - w2 * r1
        v[1] = obj[OBJ_VEL + 1] + w2 * r0 - w0 * r2
        v[2] = obj[OBJ_VEL + 2] + w0 * r1 - w1 * r0
    else:
        _velocity_at(links, seg_links[j], pb, v)
    v[0] -= va0
    v[1] -= va1
    v[2] -= va2


@kernel
def _pair_mobility(links, seg_links, chain, J, obj, i, j, pa, pb, n):
    """1 / m of the pair: both segments' mobilities, or the segment's and the object's
    (its translation and, conservatively, its rotation about its least principal
    moment)."""
    inv_m = _mobility(links, seg_links, chain, J, i, pa)
    if j >= 0:
        inv_m += _mobility(links, seg_links, chain, J, j, pb)
    elif obj[OBJ_MASS] > 0:
        r0, r1, r2 = pb[0] - obj[OBJ_POS], pb[1] - obj[OBJ_POS + 1], pb[2] - obj[OBJ_POS + 2]
        x0, x1, x2 = r1 * n[2] - r2 * n[1], r2 * n[0] - r0 * n[2], r0 * n[1] - r1 * n[0]
        inv_m += 1.0 / obj[OBJ_MASS] + (x0 * x0 + x1 * x1 + x2 * x2) / obj[OBJ_INERTIA_MIN]
    return inv_m


@kernel
def _contact_force(v, n, delta, inv_m, prm, f):
    """The viscoelastic law (contact.viscoelastic_force) with the normal spring-damper
    integrated implicitly over the pair's effective mass and friction that at most stops
    the slip within the step: the force on b into f; its normal part (0: no force)."""
    v_n = n[0] * v[0] + n[1] * v[1] + n[2] * v[2]
    fn = max(0.0, -prm[PRM_STIFFNESS] * delta - prm[PRM_DAMPING] * v_n)
    if fn <= 0:
        return 0.0
    h = prm[PRM_H]
    fn /= 1.0 + h * (prm[PRM_DAMPING] + h * prm[PRM_STIFFNESS]) * inv_m
    force_on_b(v, n, fn, inv_m, prm, f)
    return fn


@kernel
def force_on_b(v, n, fn, inv_m, prm, f):
    """The force on b into f, for the normal force ``fn`` along n and the velocity v of
    b's point relative to a's: ``fn n`` and regularised Coulomb friction against the
    slip, at most what stops the slip within the step over the pair's mobility
    ``inv_m``."""
    v_n = n[0] * v[0] + n[1] * v[1] + n[2] * v[2]
    t0, t1, t2 = v[0] - v_n * n[0], v[1] - v_n * n[1], v[2] - v_n * n[2]     # slip velocity
    slip = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    gf = 0.0
    if slip >= 1e-12:
        ft_max = slip / (prm[PRM_H] * max(inv_m, MOBILITY_FLOOR))
        gf = -min(prm[PRM_FRICTION] * fn * math.tanh(slip / prm[PRM_SLIP]), ft_max) / slip
    f[0] = fn * n[0] + gf * t0
    f[1] = fn * n[1] + gf * t1
    f[2] = fn * n[2] + gf * t2


@kernel
def _force(links, seg_links, chain, J, obj, prm, i, j, pa, pb, n, delta, count, out_ij,
           out_vec, out_s):
    """The force of the contact (i, j; j = -1 the object) into row ``count`` of the
    outputs; returns the new count (unchanged if the contact pushes with no force). The
    relative velocity and the force go straight into the row's (unused) slots."""
    v, f = out_vec[count, 3], out_vec[count, 2]
    _relative_velocity(links, seg_links, obj, i, j, pa, pb, v)
    inv_m = _pair_mobility(links, seg_links, chain, J, obj, i, j, pa, pb, n)
    fn = _contact_force(v, n, delta, inv_m, prm, f)
    if fn <= 0:
        return count
    out_ij[count, 0] = i
    out_ij[count, 1] = j
    for a in range(3):
        out_vec[count, 3, a] = f[a]
        out_vec[count, 0, a] = pa[a]
        out_vec[count, 1, a] = pb[a]
        out_vec[count, 2, a] = n[a]
    out_s[count, 0] = delta
    out_s[count, 1] = fn
    return count + 1


@kernel
def find_contacts(links, seg_links, seg_radii, seg_bound, obj, obj_u, obj_has,
                  pair_i, pair_j, pair_bound, pair_active, pair_u, pair_has,
                  J, chain, prm, search, out_ij, out_vec, out_s):
    """One step's contacts and their forces. Inputs: every link's state row ``links``
    (L, 27); per segment its link, radii and largest radius; the packed object ``obj``
    (OBJ_*); the tracked normals (``obj_u``/``obj_has`` per segment against a sphere,
    ``pair_u``/``pair_has`` per digit pair, with ``pair_active``: updated in place); the
    joints' apparent inertias ``J``; per segment the joints between it and the palm
    (``chain`` (S, D, 2): joint, and the segment on that joint's axis; -1 pads); the
    packed parameters ``prm`` (PRM_*); the
    search directions of the first pair solution.

    Outputs, one row per contact with a force, the count returned: ``out_ij`` segment
    and other body (-1 the object); ``out_vec`` the point on a, on b, the normal from a
    to b and the force on b [N] (-force on a); ``out_s`` Δ [m] and the normal force
    [N]."""
    Rl = np.empty((links.shape[0], 3, 3))
    for li in range(links.shape[0]):
        quat_to_matrix(links[li, 3:7], Rl[li])
    return find_contacts_in_frames(links, Rl, seg_links, seg_radii, seg_bound, obj, obj_u,
                                   obj_has, pair_i, pair_j, pair_bound, pair_active, pair_u,
                                   pair_has, J, chain, prm, search, out_ij, out_vec, out_s)


@kernel
def find_contacts_in_frames(links, Rl, seg_links, seg_radii, seg_bound, obj, obj_u, obj_has,
                            pair_i, pair_j, pair_bound, pair_active, pair_u, pair_has, J,
                            chain, prm, search, out_ij, out_vec, out_s):
    """:func:`find_contacts` with every link frame's rotation ``Rl`` (L, 3, 3) given (the
    orientation columns of ``links`` are not read)."""
    centres, Ms = _segment_ellipsoids(links, seg_links, seg_radii, Rl)
    count = 0
    if obj[OBJ_PRESENT] != 0:
        count = _object_contacts(links, seg_links, seg_bound, obj, obj_u, obj_has, J, chain,
                                 prm, search, centres, Ms, out_ij, out_vec, out_s, count)
    return _digit_contacts(links, seg_links, obj, pair_i, pair_j, pair_bound, pair_active,
                           pair_u, pair_has, J, chain, prm, search, centres, Ms, out_ij,
                           out_vec, out_s, count)


@kernel
def _segment_ellipsoids(links, seg_links, seg_radii, Rl):
    """Every segment's ellipsoid: its centre (S, 3) and R diag(r^2) R^T (S, 3, 3)."""
    S = seg_links.shape[0]
    centres = np.empty((S, 3))
    Ms = np.empty((S, 3, 3))
    r2 = np.empty(3)
    for s in range(S):
        li = seg_links[s]
        for a in range(3):
            centres[s, a] = links[li, 14 + a] + Rl[li, a, 2] * seg_radii[s, 2]
            r2[a] = seg_radii[s, a] ** 2
        _ellipsoid_matrix(Rl[li], r2, Ms[s])
    return centres, Ms


@kernel
def _object_contacts(links, seg_links, seg_bound, obj, obj_u, obj_has, J, chain, prm,
                     search, centres, Ms, out_ij, out_vec, out_s, count):
    """Every segment within reach against the object (a box's faces, or a tracked
    sphere), their forces from row ``count``; returns the new count."""
    pa, pb, n = np.empty(3), np.empty(3), np.empty(3)
    opos = obj[OBJ_POS:OBJ_POS + 3]
    Ro = np.empty((3, 3))
    quat_to_matrix(obj[OBJ_QUAT:OBJ_QUAT + 4], Ro)
    Mo, r2 = np.empty((3, 3)), np.empty(3)
    rs = obj[OBJ_HALF] ** 2
    r2[0], r2[1], r2[2] = rs, rs, rs
    _ellipsoid_matrix(Ro, r2, Mo)
    for s in range(seg_links.shape[0]):
        d0, d1, d2 = centres[s, 0] - opos[0], centres[s, 1] - opos[1], centres[s, 2] - opos[2]
        if math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - seg_bound[s] >= obj[OBJ_REACH]:
            continue
        if obj[OBJ_SHAPE] == SHAPE_BOX:
            delta = box_contact(centres[s], Ms[s], opos, Ro, obj[OBJ_HALF:OBJ_HALF + 3],
                                pa, pb, n)
        else:
            delta = pair_solve(centres[s], Ms[s], opos, Mo, obj_u[s], obj_has[s], search,
                               prm[PRM_TOL], int(prm[PRM_MAX_ITER]), pa, pb)
            obj_has[s] = True
            n[:] = obj_u[s]
        if delta < 0:
            count = _force(links, seg_links, chain, J, obj, prm, s, -1, pa, pb, n, delta,
                           count, out_ij, out_vec, out_s)
    return count


@kernel
def _digit_contacts(links, seg_links, obj, pair_i, pair_j, pair_bound, pair_active, pair_u,
                    pair_has, J, chain, prm, search, centres, Ms, out_ij, out_vec, out_s,
                    count):
    """Self contact between digits, skipped while the lower bound of Δ along the line of
    centres (|d| - sqrt(u M_i u) - sqrt(u M_j u)) is at least PAIR_REACH; forces from row
    ``count``; returns the new count."""
    pa, pb, n, d = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for q in range(pair_i.shape[0]):
        i, j = pair_i[q], pair_j[q]
        for a in range(3):
            d[a] = centres[j, a] - centres[i, a]
        dn = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        lb = dn - pair_bound[q]
        if lb < PAIR_REACH:
            d /= dn
            lb = dn - math.sqrt(_quad(Ms[i], d)) - math.sqrt(_quad(Ms[j], d))
        if lb >= PAIR_REACH:
            pair_has[q] = False
            pair_active[q] = False
            continue
        pair_active[q] = True
        delta = pair_solve(centres[i], Ms[i], centres[j], Ms[j], pair_u[q], pair_has[q],
                           search, prm[PRM_TOL], int(prm[PRM_MAX_ITER]), pa, pb)
        pair_has[q] = True
        if delta < 0:
            n[:] = pair_u[q]
            count = _force(links, seg_links, chain, J, obj, prm, i, j, pa, pb, n, delta,
                           count, out_ij, out_vec, out_s)
    return count
