"""The paper's contact model for one simulator step, compiled with numba: the same
computation as :mod:`emg_hand_sim.simulator.contact_numpy` (the reference path,
``contact_backend="numpy"``), written as loops over plain floats so that it runs as
machine code. Pure Python source, no rclpy; ``NUMBA_DISABLE_JIT=1`` runs it as Python.

What it computes, per step, from every link's state (one ``getLinkStates`` row each):

- each hand ellipsoid against the object: analytic against the box's faces, or the
  tracked ellipsoid-ellipsoid closest points against a sphere
  (:mod:`~emg_hand_sim.simulator.closest_points`: a search over directions the first
  time, then Newton's method on the sphere of normals from the previous solution);
- each hand ellipsoid against the table's top, the paper's ellipsoid-plane contact (the
  law of the object's faces) within the top's edges: the ellipsoid's lowest point
  c - M e_z / sqrt(e_z M e_z) against the plane, Δ = c_z - sqrt(e_z M e_z) - z_top (M = R
  diag(r^2) R^T), the table immovable;
- the fingertip pairs of neighbouring digits, skipped while a lower bound of their Δ
  says they are more than 2 mm apart, solved and tracked otherwise;
- for every contact with Δ < 0: the viscoelastic force (:func:`contact.viscoelastic_force`)
  with the normal spring-damper integrated implicitly over the pair's effective mass and
  the friction limited to what stops the slip within the step (its torques on the joints
  and its wrench on the object are the rigid-body dynamics', from these rows:
  :func:`emg_hand_sim.simulator.rigid_body_dynamics.contact_wrenches`).

Its records: :class:`ContactModel` (constant) and :class:`ContactData` (the packed object,
``OBJ_*``, the :class:`~emg_hand_sim.simulator.contact_model.TrackedNormals`, the
:class:`ContactRows` and the contacts' torques and wrench, changed in place). The tests
hold it to the numpy path on the same states.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from emg_hand_sim.common import jit
from emg_hand_sim.common.jit import inline_kernel, kernel
from emg_hand_sim.simulator import closest_points, contact_model, maths
from emg_hand_sim.simulator.closest_points import (box_contact, ellipsoid_matrix, pair_solve,
                                                   quad)
from emg_hand_sim.simulator.contact_model import OBJECT, TABLE
from emg_hand_sim.simulator.maths import quat_to_matrix

# Layout of the packed object (:class:`~emg_hand_sim.simulator.contact_compiled.
# CompiledContacts`): its shape and constants, and its state (position, orientation,
# velocity, angular velocity) that the step moves on.
OBJ_PRESENT, OBJ_SHAPE, OBJ_POS, OBJ_QUAT, OBJ_VEL, OBJ_ANG, OBJ_HALF, OBJ_REACH, \
    OBJ_MASS, OBJ_INERTIA_MIN = 0, 1, 2, 5, 9, 12, 15, 18, 19, 20
OBJ_SIZE = 21
SHAPE_BOX, SHAPE_SPHERE = 0.0, 1.0
# Layout of :attr:`ContactModel.table`: present (1.0) or not, its top's height and edges.
TABLE_PRESENT, TABLE_TOP, TABLE_X_MIN, TABLE_X_MAX, TABLE_Y_MIN, TABLE_Y_MAX = range(6)
TABLE_SIZE = 6
(PRM_STIFFNESS, PRM_DAMPING, PRM_FRICTION, PRM_SLIP, PRM_H, PRM_TOL,
 PRM_MAX_ITER) = range(7)
PRM_SIZE = 7
PAIR_REACH = 0.002      # [m] pairs whose lower bound of Δ is at least this are skipped
LEVER_SQ_FLOOR = 1e-8   # [m^2] added to a contact's squared lever about a joint
MOBILITY_FLOOR = 1e-9   # [1/kg] least mobility in the friction limit


class ContactModel(NamedTuple):
    """The contacts' constants for S hand segments and P self-contact pairs."""

    seg_links: np.ndarray    # (S,) each segment's link
    seg_radii: np.ndarray    # (S, 3) [m] its ellipsoid's semi-axes
    seg_bound: np.ndarray    # (S,) [m] its largest semi-axis
    pair_i: np.ndarray       # (P,) self-contact pairs: segment i ...
    pair_j: np.ndarray       # (P,) ... against segment j
    pair_bound: np.ndarray   # (P,) [m] the pair's summed largest semi-axes
    chain: np.ndarray        # (S, D, 2) per segment the joints to the palm: joint, and
    #                          the segment on that joint's axis; -1 pads
    prm: np.ndarray          # (PRM_SIZE,) the law's parameters (PRM_*)
    search: np.ndarray       # (K, 3) the search directions of a first pair solution
    table: np.ndarray        # (TABLE_SIZE,) the table's top (TABLE_*) [m]


class ContactData(NamedTuple):
    """What the contacts hold and compute over a step."""

    obj: np.ndarray          # (OBJ_SIZE,) the packed object, its state moved on in place
    tracked: object          # the TrackedNormals (contact_model)
    rows: object             # the step's ContactRows
    torque: np.ndarray       # (n,) [N m] the contacts' torques on the joints
    wrench: np.ndarray       # (6,) [N, N m] their force on the object and moment about it


class ContactRows(NamedTuple):
    """One row per contact with a force (the count is returned beside them): segment a
    and body b (a segment, :data:`~emg_hand_sim.simulator.contact_model.OBJECT` or
    ``TABLE``); the points on a and b, the normal from a to b and the
    force on b [N]; Δ [m] and the normal force [N]."""

    ij: np.ndarray           # (N, 2) int
    vec: np.ndarray          # (N, 4, 3)
    s: np.ndarray            # (N, 2)


@kernel
def _velocity_at(links, li, p, out):
    """Velocity of link li's material point p: v + w x (p - com)."""
    r0, r1, r2 = p[0] - links[li, 0], p[1] - links[li, 1], p[2] - links[li, 2]
    w0, w1, w2 = links[li, 24], links[li, 25], links[li, 26]
    out[0] = links[li, 21] + w1 * r2 - w2 * r1
    out[1] = links[li, 22] + w2 * r0 - w0 * r2
    out[2] = links[li, 23] + w0 * r1 - w1 * r0


@kernel
def _mobility(links, segments, J, s, p):
    """Sum over the joints between segment s and the palm of lever^2 / J: the inverse of
    the effective mass at its point p; ``segments``: the contact model's ``(chain,
    seg_links)``."""
    (chain, seg_links), inv_m = segments, 0.0
    for k in range(chain.shape[1]):
        jk = chain[s, k, 0]
        if jk < 0:
            break
        lf = seg_links[chain[s, k, 1]]
        d0, d1, d2 = p[0] - links[lf, 14], p[1] - links[lf, 15], p[2] - links[lf, 16]
        inv_m += (d0 * d0 + d1 * d1 + d2 * d2 + LEVER_SQ_FLOOR) / J[jk]
    return inv_m


@kernel
def relative_velocity(links, seg_links, obj, i, j, pa, pb, v):
    """The velocity of b's material point pb relative to a's point pa (j: a segment,
    :data:`~emg_hand_sim.simulator.contact_model.OBJECT` or the resting ``TABLE``), into
    v."""
    li = seg_links[i]
    r0, r1, r2 = pa[0] - links[li, 0], pa[1] - links[li, 1], pa[2] - links[li, 2]
    w0, w1, w2 = links[li, 24], links[li, 25], links[li, 26]
    va0 = links[li, 21] + w1 * r2 - w2 * r1
    va1 = links[li, 22] + w2 * r0 - w0 * r2
    va2 = links[li, 23] + w0 * r1 - w1 * r0
    if j == TABLE:
        v[:] = 0.0
    elif j == OBJECT:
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
def pair_mobility(links, segments, J, obj, i, j, pa, pb, n):
    """1 / m of the pair: both segments' mobilities, or the segment's and the object's
    (its translation and, conservatively, its rotation about its least principal
    moment), or the segment's alone against the table. ``segments``: the contact model's
    ``(chain, seg_links)``, the arrays a pair's mobility reads."""
    inv_m = _mobility(links, segments, J, i, pa)
    if j >= 0:
        inv_m += _mobility(links, segments, J, j, pb)
    elif j == OBJECT and obj[OBJ_MASS] > 0:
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


@inline_kernel
def force_model(cm):
    """What a contact's force reads of the contact model ``cm`` (:func:`_force`): its
    arrays rather than the record for the kernels run for every contact
    (:mod:`~emg_hand_sim.simulator.step`)."""
    return (cm.chain, cm.seg_links), cm.prm


@kernel
def _force(links, model, J, obj, i, j, pa, pb, n, delta, count, rows):
    """The force of the contact (i, j; j a segment,
    :data:`~emg_hand_sim.simulator.contact_model.OBJECT` or ``TABLE``) into row ``count`` of the
    :class:`ContactRows`; returns the new count (unchanged if the contact pushes with no
    force). ``model``: the contact model's :func:`force_model`. The relative velocity and
    the force go straight into the row's (unused) slots."""
    segments, prm = model
    out_ij, out_vec, out_s = rows
    v, f = out_vec[count, 3], out_vec[count, 2]
    relative_velocity(links, segments[1], obj, i, j, pa, pb, v)
    inv_m = pair_mobility(links, segments, J, obj, i, j, pa, pb, n)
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
def find_contacts(cm, obj, tracked, J, rows, links):
    """One step's contacts and their forces into ``rows`` (:class:`ContactRows`), the
    count returned. Inputs: the :class:`ContactModel` ``cm``; the packed object ``obj``
    (OBJ_*); the tracked normals (``tracked``, moved on in place); the joints' apparent
    inertias ``J``; every link's state row ``links`` (L, 27)."""
    Rl = np.empty((links.shape[0], 3, 3))
    for li in range(links.shape[0]):
        quat_to_matrix(links[li, 3:7], Rl[li])
    return find_contacts_in_frames(cm, obj, tracked, J, rows, links, Rl)


@inline_kernel
def find_contacts_in_frames(cm, obj, tracked, J, rows, links, Rl):
    """:func:`find_contacts` with every link frame's rotation ``Rl`` (L, 3, 3) given (the
    orientation columns of ``links`` are not read)."""
    centres, Ms = _segment_ellipsoids(links, cm, Rl)
    count = 0
    if obj[OBJ_PRESENT] != 0:
        count = _object_contacts(links, cm, obj, tracked, J, centres, Ms, rows, count)
    if cm.table[TABLE_PRESENT] != 0:
        count = _table_contacts(links, cm, obj, J, centres, Ms, rows, count)
    return _digit_contacts(links, cm, obj, tracked, J, centres, Ms, rows, count)


@inline_kernel
def _segment_ellipsoids(links, cm, Rl):
    """Every segment's ellipsoid: its centre (S, 3) and R diag(r^2) R^T (S, 3, 3)."""
    seg_links, seg_radii = cm.seg_links, cm.seg_radii
    S = seg_links.shape[0]
    centres = np.empty((S, 3))
    Ms = np.empty((S, 3, 3))
    r2 = np.empty(3)
    for s in range(S):
        li = seg_links[s]
        for a in range(3):
            centres[s, a] = links[li, 14 + a] + Rl[li, a, 2] * seg_radii[s, 2]
            r2[a] = seg_radii[s, a] ** 2
        ellipsoid_matrix(Rl[li], r2, Ms[s])
    return centres, Ms


@inline_kernel
def _object_contacts(links, cm, obj, tracked, J, centres, Ms, rows, count):
    """Every segment within reach against the object (a box's faces, or a tracked
    sphere), their forces from row ``count``; returns the new count."""
    obj_u, obj_has, prm, model = tracked.obj_u, tracked.obj_has, cm.prm, force_model(cm)
    pa, pb, n = np.empty(3), np.empty(3), np.empty(3)
    opos = obj[OBJ_POS:OBJ_POS + 3]
    Ro = np.empty((3, 3))
    quat_to_matrix(obj[OBJ_QUAT:OBJ_QUAT + 4], Ro)
    Mo, r2 = np.empty((3, 3)), np.empty(3)
    rs = obj[OBJ_HALF] ** 2
    r2[0], r2[1], r2[2] = rs, rs, rs
    ellipsoid_matrix(Ro, r2, Mo)
    for s in range(cm.seg_links.shape[0]):
        d0, d1, d2 = centres[s, 0] - opos[0], centres[s, 1] - opos[1], centres[s, 2] - opos[2]
        if math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - cm.seg_bound[s] >= obj[OBJ_REACH]:
            continue
        if obj[OBJ_SHAPE] == SHAPE_BOX:
            delta = box_contact(centres[s], Ms[s], opos, Ro, obj[OBJ_HALF:OBJ_HALF + 3],
                                pa, pb, n)
        else:
            delta = pair_solve(centres[s], Ms[s], opos, Mo, obj_u[s], obj_has[s], cm.search,
                               prm[PRM_TOL], int(prm[PRM_MAX_ITER]), pa, pb)
            obj_has[s] = True
            n[:] = obj_u[s]
        if delta < 0:
            count = _force(links, model, J, obj, s, -1, pa, pb, n, delta, count, rows)
    return count


@inline_kernel
def _table_contacts(links, cm, obj, J, centres, Ms, rows, count):
    """Every segment whose ellipsoid reaches below the table's top within its edges
    (module docstring), their forces from row ``count``; returns the new count."""
    table, model = cm.table, force_model(cm)
    pa, pb, n = np.empty(3), np.empty(3), np.empty(3)
    n[0], n[1], n[2] = 0.0, 0.0, -1.0                # from the segment into the table
    for s in range(cm.seg_links.shape[0]):
        reach = math.sqrt(Ms[s, 2, 2])
        delta = centres[s, 2] - reach - table[TABLE_TOP]
        if delta >= 0:
            continue
        for a in range(3):
            pa[a] = centres[s, a] - Ms[s, a, 2] / reach
        if not (table[TABLE_X_MIN] <= pa[0] <= table[TABLE_X_MAX]
                and table[TABLE_Y_MIN] <= pa[1] <= table[TABLE_Y_MAX]):
            continue
        pb[0], pb[1], pb[2] = pa[0], pa[1], table[TABLE_TOP]
        count = _force(links, model, J, obj, s, TABLE, pa, pb, n, delta, count, rows)
    return count


@inline_kernel
def _digit_contacts(links, cm, obj, tracked, J, centres, Ms, rows, count):
    """Self contact between digits, skipped while the lower bound of Δ along the line of
    centres (|d| - sqrt(u M_i u) - sqrt(u M_j u)) is at least PAIR_REACH; forces from row
    ``count``; returns the new count."""
    pair_u, pair_has, pair_active = tracked.pair_u, tracked.pair_has, tracked.pair_active
    pair_i, pair_j, pair_bound, search = cm.pair_i, cm.pair_j, cm.pair_bound, cm.search
    model = force_model(cm)
    tol, max_iter = cm.prm[PRM_TOL], int(cm.prm[PRM_MAX_ITER])
    pa, pb, n, d = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for q in range(pair_i.shape[0]):
        i, j = pair_i[q], pair_j[q]
        for a in range(3):
            d[a] = centres[j, a] - centres[i, a]
        dn = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        lb = dn - pair_bound[q]
        if lb < PAIR_REACH:
            d /= dn
            lb = dn - math.sqrt(quad(Ms[i], d)) - math.sqrt(quad(Ms[j], d))
        if lb >= PAIR_REACH:
            pair_has[q] = False
            pair_active[q] = False
            continue
        pair_active[q] = True
        delta = pair_solve(centres[i], Ms[i], centres[j], Ms[j], pair_u[q], pair_has[q],
                           search, tol, max_iter, pa, pb)
        pair_has[q] = True
        if delta < 0:
            n[:] = pair_u[q]
            count = _force(links, model, J, obj, i, j, pa, pb, n, delta, count, rows)
    return count


jit.refresh_module(globals(), jit, contact_model, closest_points, maths)
