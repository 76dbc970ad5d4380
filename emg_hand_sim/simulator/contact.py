"""The paper's contact model (Section III): closest points of ellipsoids and planes, the
signed distance Δ, and a viscoelastic contact force. Pure Python (numpy).

Ellipsoid–plane (analytic)
    An ellipsoid with centre ``c``, rotation ``R`` and semi-axes ``D = diag(a, b, c)`` has
    the support function ``h(u) = u.c + sqrt(u^T M u)``, ``M = R D^2 R^T``, reached at the
    surface point ``x(u) = c + M u / sqrt(u^T M u)``, where the outward normal is ``u``.
    For a plane ``{y : n.y = d}`` whose normal ``n`` points out of the object, the point of
    the ellipsoid nearest the plane (deepest in it) is ``x(-n)`` and
    ``Δ = n.x(-n) - d`` — negative when the ellipsoid passes through the plane.
Ellipsoid–ellipsoid (the method of Chakraborty et al., the paper's [11])
    At the points of least distance the normals are directly opposed (Fig. 6):
    ``g_i = -g_j = u``. With support functions, the signed distance of two convex bodies
    is ``Δ = max over unit u of s(u)``, ``s(u) = -h_i(u) - h_j(-u)`` (the gap between their
    projections on ``u``): the distance when apart, minus the penetration depth when they
    interpenetrate; at the maximum, ``p_i = x_i(u)``, ``p_j = x_j(-u)`` and
    ``Δ = <u, p_j - p_i>`` — the paper's definition. The first solution comes from a
    numerical iteration (a search over directions, then Newton's method on the sphere);
    later ones are tracked: Newton's method from the previous normal, as the paper's
    time derivative of the closest points integrates them from step to step.
Boxes
    Objects made of planes: each face is a plane; the box's Δ is the largest of the
    faces' (exact while the closest point projects into that face, the case of a
    phalanx against a side; near edges and corners it is the supporting face's plane).
Force
    Viscoelastic, along the normal: ``F_n = max(0, -k Δ - c dΔ/dt)`` while ``Δ < 0``
    (a linear spring and damper, no pull). Friction: regularised Coulomb,
    ``F_t = -mu F_n tanh(|v_t| / v_s) v_t / |v_t|``, opposing the tangential slip
    velocity ``v_t`` (smooth, so that an explicit 1 kHz step stays stable; it holds an
    object with a small creep speed ~ v_s instead of sticking exactly).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from emg_hand_sim.simulator.geometry import cross_rows


@dataclass
class Ellipsoid:
    center: np.ndarray        # [m] world
    rotation: np.ndarray      # 3x3, body -> world
    radii: np.ndarray         # [m] semi-axes a, b, c along the body x, y, z

    def matrix(self) -> np.ndarray:
        """M = R D^2 R^T, D = diag(a, b, c): the matrix of the support function."""
        R = np.asarray(self.rotation, float)
        return (R * (np.asarray(self.radii, float) ** 2)) @ R.T

    def support(self, u: np.ndarray, M=None) -> tuple[float, np.ndarray]:
        """(h(u), x(u)): support value and the surface point with outward normal u."""
        M = self.matrix() if M is None else M
        Mu = M @ u
        s = math.sqrt(max(float(u @ Mu), 1e-300))
        x = self.center + Mu / s
        return float(u @ self.center) + s, x

    def surface_point(self, theta: float, phi: float) -> np.ndarray:
        """Parametric surface point (for brute-force checks)."""
        local = np.asarray(self.radii) * np.array([math.sin(theta) * math.cos(phi),
                                                   math.sin(theta) * math.sin(phi),
                                                   math.cos(theta)])
        return self.center + np.asarray(self.rotation) @ local


@dataclass
class ContactGeometry:
    delta: float              # [m] signed distance Δ
    point_a: np.ndarray       # closest point on body a (world)
    point_b: np.ndarray       # closest point on body b
    normal: np.ndarray        # unit, from a towards b


def ellipsoid_plane(e: Ellipsoid, n: np.ndarray, d: float) -> ContactGeometry:
    """Ellipsoid (a) against the plane n.y = d (b), n pointing out of the plane's body."""
    n = np.asarray(n, float)
    n = n / np.linalg.norm(n)
    _, x = e.support(-n)
    delta = float(n @ x - d)
    return ContactGeometry(delta, x, x - delta * n, -n)


@dataclass
class Box:
    center: np.ndarray
    rotation: np.ndarray
    half_extents: np.ndarray

    def planes(self):
        R = np.asarray(self.rotation, float)
        for axis in range(3):
            for sign in (1.0, -1.0):
                n = sign * R[:, axis]
                yield n, float(n @ self.center) + self.half_extents[axis]


def ellipsoid_box(e: Ellipsoid, box: Box) -> ContactGeometry:
    """Ellipsoid (a) against a box (b): the face whose plane separates them most."""
    best = None
    for n, d in box.planes():
        g = ellipsoid_plane(e, n, d)
        if best is None or g.delta > best.delta:
            best = g
    return best


def ellipsoids_box(centres, M, box: Box):
    """:func:`ellipsoid_box` for K ellipsoids at once (the simulator's path, every step):
    ``centres`` (K, 3) and ``M`` (K, 3, 3), each ellipsoid's R diag(a^2, b^2, c^2) R^T.
    Returns Δ (K,), the points on the ellipsoids (K, 3), on the box (K, 3) and the normals
    from ellipsoid to box (K, 3), as ellipsoid_box's.

    The faces come in pairs ±e_f (the box's axes e_f, half extents h_f); with
    n = ±e_f the ellipsoid's deepest point is ``x = c - M n / sqrt(n M n)``, so
    ``Δ = ±e_f.(c - b) - sqrt(e_f M e_f) - h_f``: of a pair the face the centre lies
    beyond is the larger, ``Δ_f = |e_f.(c - b)| - sqrt(e_f M e_f) - h_f``, and the box's
    Δ is the largest over f (on ties the first: +x before -x before +y ...)."""
    centres = np.asarray(centres, float)
    R = np.asarray(box.rotation, float)
    proj = (centres - np.asarray(box.center, float)) @ R      # e_f.(c - b), (K, 3)
    MR = np.asarray(M, float) @ R                              # column f: M e_f
    sigma = np.sqrt(np.einsum("if,kif->kf", R, MR))           # sqrt(e_f M e_f)
    deltas = np.abs(proj) - sigma - np.asarray(box.half_extents, float)
    k = np.arange(len(centres))
    f = np.argmax(deltas, axis=1)
    sign = np.where(proj[k, f] >= 0, 1.0, -1.0)
    n = sign[:, None] * R[:, f].T                             # the face's outward normal
    pa = centres - (sign / sigma[k, f])[:, None] * MR[k, :, f]
    d = deltas[k, f]
    return d, pa, pa - d[:, None] * n, -n


def _tangent_basis(u):
    a = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = cross_rows(u, a)
    t1 /= math.sqrt(float(t1 @ t1))
    return t1, cross_rows(u, t1)


def _fibonacci_sphere(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(1 - z * z)
    ph = math.pi * (1 + 5 ** 0.5) * i
    return np.stack([r * np.cos(ph), r * np.sin(ph), z], axis=1)


SEARCH_DIRECTIONS = _fibonacci_sphere(200)


class EllipsoidPair:
    """Closest points of two ellipsoids, initialised by a numerical search, then tracked."""

    def __init__(self, tol: float = 1e-12, max_iter: int = 50):
        self.u = None
        self.tol = tol
        self.max_iter = max_iter
        self.iterations = 0

    @staticmethod
    def _s(ei, ej, Mi, Mj, u):
        hi, xi = ei.support(u, Mi)
        hj, xj = ej.support(-u, Mj)
        return -hi - hj, xi, xj

    def solve(self, ei: Ellipsoid, ej: Ellipsoid) -> ContactGeometry:
        """Δ = max over unit u of s(u) = -h_i(u) - h_j(-u), with the closest points
        p_i = x_i(u), p_j = x_j(-u) and the normal u (from the tracked u when there is one)."""
        Mi, Mj = ei.matrix(), ej.matrix()
        if self.u is None:
            # Initialisation: the best of a set of directions, from centre i towards j first.
            d = ej.center - ei.center
            cands = SEARCH_DIRECTIONS if np.linalg.norm(d) == 0 else np.vstack(
                [d / np.linalg.norm(d), SEARCH_DIRECTIONS])
            vals = [self._s(ei, ej, Mi, Mj, u)[0] for u in cands]
            u = cands[int(np.argmax(vals))].copy()
        else:
            u = self.u.copy()
        s, xi, xj = self._s(ei, ej, Mi, Mj, u)
        it = 0
        for it in range(1, self.max_iter + 1):
            t1, t2 = _tangent_basis(u)
            T = np.stack([t1, t2], axis=1)          # 3x2
            g = xj - xi                              # Euclidean gradient of s
            # Euclidean Hessian of s: -(Hess h_i(u) + Hess h_j(-u)).
            H = np.zeros((3, 3))
            for M, v in ((Mi, u), (Mj, -u)):
                Mv = M @ v
                q = float(v @ Mv)
                H -= M / math.sqrt(q) - np.outer(Mv, Mv) / q ** 1.5
            grad_t = T.T @ g
            # Riemannian Hessian on the sphere: T^T (H - (u.g) I) T.
            Ht = T.T @ H @ T - float(u @ g) * np.eye(2)
            if np.linalg.norm(grad_t) < self.tol:
                break
            try:
                step = -np.linalg.solve(Ht, grad_t)
                if grad_t @ step <= 0:           # not an ascent direction: gradient step
                    raise np.linalg.LinAlgError
            except np.linalg.LinAlgError:
                step = grad_t / max(1e-9, np.linalg.norm(grad_t)) * 0.1
            alpha = 1.0
            while True:
                un = u + T @ (alpha * step)
                un /= np.linalg.norm(un)
                sn, xin, xjn = self._s(ei, ej, Mi, Mj, un)
                if sn >= s - 1e-15 or alpha < 1e-6:
                    break
                alpha *= 0.5
            if sn < s - 1e-15:
                break
            u, s, xi, xj = un, sn, xin, xjn
        self.iterations = it
        self.u = u
        return ContactGeometry(float(s), xi, xj, u)


@dataclass(frozen=True)
class ContactParameters:
    stiffness: float = 2000.0     # [N/m] k
    damping: float = 1.0          # [N s/m] c (stable explicit at 1 kHz on a phalanx)
    friction: float = 0.8         # [1] mu (skin on wood/plastic: 0.5-1)
    slip_velocity: float = 0.005  # [m/s] v_s of the regularised Coulomb friction

    def __post_init__(self):
        for name in ("stiffness", "damping", "friction", "slip_velocity"):
            value = getattr(self, name)
            positive = name in ("stiffness", "slip_velocity")
            if not math.isfinite(value) or value < 0.0 or (positive and value == 0.0):
                raise ValueError(f"contact {name} = {value!r}: in "
                                 f"{'(0' if positive else '[0'}, inf)")


def viscoelastic_force(delta: float, normal, v_rel, prm: ContactParameters):
    """The force law on plain floats (the simulator calls it per contact and step):
    (normal force F_n [N], friction force F_t (3-tuple) [N]) on body b, for the signed
    distance ``delta``, the unit normal from a to b and the velocity of b's contact point
    relative to a's (3-sequences). (0, 0) where Δ >= 0. The paper's spring and damper,
    F_n = max(0, -k Δ - c dΔ/dt) with dΔ/dt = n . v_rel; friction (our addition)
    F_t = -mu F_n tanh(|v_t| / v_s) v_t / |v_t|."""
    if delta >= 0:
        return 0.0, (0.0, 0.0, 0.0)
    n0, n1, n2 = normal
    v0, v1, v2 = v_rel
    v_n = n0 * v0 + n1 * v1 + n2 * v2
    fn = max(0.0, -prm.stiffness * delta - prm.damping * v_n)
    t0, t1, t2 = v0 - v_n * n0, v1 - v_n * n1, v2 - v_n * n2     # the slip velocity v_t
    speed = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    if speed < 1e-12:
        return fn, (0.0, 0.0, 0.0)
    g = -prm.friction * fn * math.tanh(speed / prm.slip_velocity) / speed
    return fn, (g * t0, g * t1, g * t2)


def contact_force(g: ContactGeometry, v_rel: np.ndarray,
                  prm: ContactParameters) -> tuple[float, np.ndarray]:
    """(normal force [N], total force on body b [N]) for the geometry ``g`` and the velocity
    of b's contact point relative to a's, ``v_rel``."""
    n = np.asarray(g.normal, float)
    fn, ft = viscoelastic_force(float(g.delta), n.tolist(), np.asarray(v_rel, float).tolist(),
                                prm)
    return fn, fn * n + np.array(ft)
