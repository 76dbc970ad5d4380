"""The contact model against independent computations: Δ by brute force / scipy.optimize
over the surfaces, for random poses, to 1e-6 m; the closest points to 0.1 mm, a plane's
deepest point to 1 mm (a minimisation of the distance fixes the points only to about the
square root of its value's accuracy) and exactly by its optimality (on the surface, its
normal along the plane's). Each test draws from a generator of its own, seeded by its name, so
that ``-k`` reproduces a failure."""
import math
import zlib

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from emg_hand_sim.simulator.contact import (Box, ContactParameters, Ellipsoid, EllipsoidPair,
                                            contact_force, ellipsoid_box, ellipsoid_plane,
                                            ellipsoids_box)


@pytest.fixture
def rng(request):
    """A generator per test, seeded by the test's name (parameters included)."""
    return np.random.default_rng(zlib.crc32(request.node.name.encode()))


def random_ellipsoid(rng, center_scale=0.03):
    return Ellipsoid(rng.normal(0, center_scale, 3), Rotation.random(random_state=rng).as_matrix(),
                     rng.uniform(0.004, 0.02, 3))


def surface_min_distance(ei, ej, rng, starts=12):
    """Independent: minimise |p_i - p_j| over both parametric surfaces."""
    def f(q):
        return float(np.linalg.norm(ei.surface_point(q[0], q[1]) - ej.surface_point(q[2], q[3])))
    best = None
    for _ in range(starts):
        q0 = rng.uniform([0, 0, 0, 0], [math.pi, 2 * math.pi, math.pi, 2 * math.pi])
        r = minimize(f, q0, method="Nelder-Mead",
                     options={"xatol": 1e-12, "fatol": 1e-14, "maxiter": 20000, "maxfev": 40000})
        r = minimize(f, r.x, method="BFGS", options={"gtol": 1e-12})
        if best is None or r.fun < best.fun:
            best = r
    q = best.x
    return best.fun, ei.surface_point(q[0], q[1]), ej.surface_point(q[2], q[3])


def test_ellipsoid_plane_analytic_vs_brute_force(rng):
    for _ in range(20):
        e = random_ellipsoid(rng)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        d = float(rng.uniform(-0.03, 0.03))
        g = ellipsoid_plane(e, n, d)
        # Brute force: the minimum of n.x - d over the surface (its deepest point).

        def f(q):
            return float(n @ e.surface_point(q[0], q[1]) - d)

        best = min((minimize(f, rng.uniform([0, 0], [math.pi, 2 * math.pi]),
                             method="Nelder-Mead", options={"xatol": 1e-12, "fatol": 1e-15,
                                                            "maxiter": 5000})
                    for _ in range(6)), key=lambda r: r.fun)
        assert g.delta == pytest.approx(best.fun, abs=1e-6)
        # The minimisation fixes the point only to the square root of its accuracy (the
        # distance is flat to second order at its minimum): within 1 mm. Exactly, the
        # deepest point lies on the surface, (x - c)' M^-1 (x - c) = 1, where the outward
        # normal, the gradient M^-1 (x - c), points along -n.
        assert np.linalg.norm(g.point_a - e.surface_point(*best.x)) < 1e-3
        inv = np.linalg.inv(e.matrix())
        x = g.point_a - e.center
        assert x @ inv @ x == pytest.approx(1.0, abs=1e-9)
        outward = inv @ x / np.linalg.norm(inv @ x)
        assert np.allclose(outward, -n, atol=1e-9), (outward, n)
        assert abs(n @ g.point_b - d) < 1e-12               # on the plane
        assert np.allclose(g.normal, -n)


@pytest.mark.parametrize("k", range(12))
def test_separated_ellipsoids_vs_surface_minimisation(k, rng):
    ei = random_ellipsoid(rng)
    ej = random_ellipsoid(rng)
    v = rng.normal(size=3)
    ej.center = ei.center + v / np.linalg.norm(v) * rng.uniform(0.045, 0.08)
    dist, pi, pj = surface_min_distance(ei, ej, rng)
    if dist < 1e-4:
        pytest.skip("random pose happened to overlap")
    g = EllipsoidPair().solve(ei, ej)
    assert g.delta == pytest.approx(dist, abs=1e-6)
    assert np.linalg.norm(g.point_a - pi) < 1e-4 and np.linalg.norm(g.point_b - pj) < 1e-4
    # The paper's conditions: normals opposed, Δ = <g_i, p_j - p_i>.
    assert g.delta == pytest.approx(float(g.normal @ (g.point_b - g.point_a)), abs=1e-12)


@pytest.mark.parametrize("k", range(8))
def test_interpenetrating_ellipsoids_negative_delta_is_the_minimum_translation(k, rng):
    ei = random_ellipsoid(rng)
    ej = random_ellipsoid(rng)
    ej.center = ei.center + rng.normal(0, 0.004, 3)     # overlapping
    g = EllipsoidPair().solve(ei, ej)
    assert g.delta < 0
    # Independent check: moving j by -Δ + eps along the normal separates them by eps
    # (brute-force surface distance), and by -Δ - eps they still overlap.
    eps = 1e-4
    moved = Ellipsoid(ej.center + (-g.delta + eps) * g.normal, ej.rotation, ej.radii)
    dist, *_ = surface_min_distance(ei, moved, rng, starts=8)
    assert dist == pytest.approx(eps, abs=1e-6)
    short = Ellipsoid(ej.center + (-g.delta - eps) * g.normal, ej.rotation, ej.radii)
    assert EllipsoidPair().solve(ei, short).delta == pytest.approx(-eps, abs=1e-9)
    # No direction separates them by less: the max over u of the projection gap is Δ.
    rng_u = rng.normal(size=(4000, 3))
    rng_u /= np.linalg.norm(rng_u, axis=1, keepdims=True)
    gaps = [-ei.support(u)[0] - ej.support(-u)[0] for u in rng_u]
    assert max(gaps) <= g.delta + 1e-12


def test_tracking_follows_a_moving_pair_in_few_iterations(rng):
    ei, ej = random_ellipsoid(rng), random_ellipsoid(rng)
    ej.center = ei.center + np.array([0.05, 0.0, 0.0])
    pair = EllipsoidPair()
    pair.solve(ei, ej)
    iters = []
    for step in range(200):
        ej.center = ej.center + np.array([-0.0002, 0.00005, 0.0])
        ej.rotation = Rotation.from_rotvec([0.0, 0.002, 0.0]).as_matrix() @ ej.rotation
        g = pair.solve(ei, ej)
        iters.append(pair.iterations)
        if step % 50 == 0:
            fresh = EllipsoidPair().solve(ei, ej)
            assert g.delta == pytest.approx(fresh.delta, abs=1e-9)
    assert np.mean(iters) <= 4
    assert g.delta < 0                                   # it passed through contact


def test_box_contact_on_a_face():
    box = Box(np.zeros(3), np.eye(3), np.array([0.02, 0.03, 0.04]))
    e = Ellipsoid(np.array([0.0, 0.0, 0.05]), np.eye(3), np.array([0.01, 0.01, 0.012]))
    g = ellipsoid_box(e, box)
    assert g.delta == pytest.approx(0.05 - 0.012 - 0.04)
    assert np.allclose(g.normal, [0, 0, -1])
    e.center = np.array([0.0, 0.0, 0.049])
    assert ellipsoid_box(e, box).delta == pytest.approx(-0.003)


def test_vectorised_box_contact_equals_the_face_by_face_one(rng):
    # The simulator's path (all ellipsoids at once, the closed form per face pair) against
    # ellipsoid_box (each of the six planes, tested against brute force above), for
    # ellipsoids around, touching and deep inside a rotated box.
    box = Box(rng.normal(0, 0.01, 3), Rotation.random(random_state=rng).as_matrix(),
              np.array([0.02, 0.025, 0.015]))
    es = [random_ellipsoid(rng, 0.03) for _ in range(300)]
    for e in es:
        e.center = e.center + box.center
    delta, pa, pb, n = ellipsoids_box(np.array([e.center for e in es]),
                                      np.array([e.matrix() for e in es]), box)
    assert (delta < 0).sum() > 50 and (delta > 0).sum() > 50     # both cases covered
    for k, e in enumerate(es):
        g = ellipsoid_box(e, box)
        assert delta[k] == pytest.approx(g.delta, abs=1e-12)
        assert np.allclose(pa[k], g.point_a, atol=1e-12)
        assert np.allclose(pb[k], g.point_b, atol=1e-12)
        assert np.allclose(n[k], g.normal, atol=1e-12)


def test_viscoelastic_force_and_friction():
    prm = ContactParameters(stiffness=1000.0, damping=2.0, friction=0.5, slip_velocity=0.01)
    from emg_hand_sim.simulator.contact import ContactGeometry
    g = ContactGeometry(-0.002, np.zeros(3), np.zeros(3), np.array([0.0, 0.0, 1.0]))
    fn, f = contact_force(g, np.zeros(3), prm)
    assert fn == pytest.approx(2.0) and np.allclose(f, [0, 0, 2.0])
    fn, f = contact_force(g, np.array([0.0, 0.0, -0.1]), prm)      # approaching: more
    assert fn == pytest.approx(2.2)
    fn, f = contact_force(g, np.array([0.0, 0.0, 5.0]), prm)       # receding fast: no pull
    assert fn == 0.0
    fn, f = contact_force(g, np.array([1.0, 0.0, 0.0]), prm)       # sliding: Coulomb
    assert f[0] == pytest.approx(-0.5 * 2.0, rel=1e-6)
    gap = ContactGeometry(0.001, np.zeros(3), np.zeros(3), np.array([0.0, 0.0, 1.0]))
    assert contact_force(gap, np.zeros(3), prm)[0] == 0.0
