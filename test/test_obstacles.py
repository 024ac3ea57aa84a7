"""Tests of the obstacle model (paper Sec. 3.2, eqs. (19)-(25))."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from mobmanip_planner.core.obstacles.shapes import (
    Cylinder,
    ObstacleSet,
    RevolutionSolid,
    Sphere,
    quadratic_penalty,
)

RNG_SEED = 1234


def paper_obstacles():
    """Sec. 4 scene: 4 cylinders r=0.25 h=0.2 standing on the floor, 2 spheres r=0.25."""
    cyl = [(0.7, 0.4), (1.0, 1.65), (2.25, 1.0), (2.1, 1.95)]
    obs = [Cylinder((x, y, 0.1), 0.25, 0.2) for x, y in cyl]
    obs += [Sphere((0.5, 1.3, 0.7), 0.25), Sphere((2.7, 1.9, 0.8), 0.25)]
    return obs


def vase():
    """A non-convex solid of revolution (waist between two bulges)."""
    return RevolutionSolid((1.5, 0.5, 0.0), [(0.0, 0.15), (0.2, 0.25), (0.4, 0.1), (0.6, 0.2), (0.7, 0.05)])


def fd_grad(f, P, h=1e-6):
    """Central differences of a scalar function of each point: f (L, 3) -> (L,), returns (L, 3)."""
    g = np.empty(P.shape)
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        g[:, k] = (f(P + e) - f(P - e)) / (2 * h)
    return g


# ------------------------------------------------------------------------------------------
# analytic distances
# ------------------------------------------------------------------------------------------
def test_sphere_distance_analytic():
    rng = np.random.default_rng(RNG_SEED)
    s = Sphere((0.3, -0.2, 0.7), 0.25)
    P = np.array(s.center) + rng.uniform(-1, 1, (200, 3))
    S, g = s.signed_distance(P)
    r = np.linalg.norm(P - s.center, axis=1)
    np.testing.assert_allclose(S, r - 0.25, atol=1e-14)
    np.testing.assert_allclose(g, (P - s.center) / r[:, None], atol=1e-12)
    # inside points are negative, the centre is -radius with a unit gradient
    S0, g0 = s.signed_distance(np.array([s.center]))
    assert S0[0] == pytest.approx(-0.25)
    assert np.linalg.norm(g0[0]) == pytest.approx(1.0)


@pytest.mark.parametrize(
    "offset, expected",
    [
        ((0.40, 0.0, 0.0), 0.15),  # side
        ((0.0, -0.30, 0.05), 0.05),  # side, off mid-plane
        ((0.1, 0.1, 0.25), 0.15),  # top
        ((0.0, 0.0, -0.30), 0.20),  # bottom, on the axis
        ((0.55, 0.0, 0.5), math.hypot(0.3, 0.4)),  # top edge region (corner)
        ((0.0, -0.35, -0.2), math.hypot(0.1, 0.1)),  # bottom edge region
        ((0.25, 0.0, 0.0), 0.0),  # on the side surface
        ((0.20, 0.0, 0.0), -0.05),  # inside, nearest the side
        ((0.0, 0.0, 0.08), -0.02),  # inside, nearest the top
        ((0.0, 0.0, 0.0), -0.10),  # centre: nearest the caps
        ((0.0, 0.16, -0.09), -0.01),  # inside, nearest the bottom
    ],
)
def test_cylinder_distance_regions(offset, expected):
    c = Cylinder((1.0, 2.0, 0.1), 0.25, 0.2)
    P = np.array([c.center]) + np.array(offset)
    S, g = c.signed_distance(P)
    assert S[0] == pytest.approx(expected, abs=1e-12)
    assert np.linalg.norm(g[0]) == pytest.approx(1.0)


def test_cylinder_distance_random_vs_bruteforce():
    """Compare with the distance to a dense sampling of the surface (outside and inside)."""
    rng = np.random.default_rng(RNG_SEED)
    c = Cylinder((0.0, 0.0, 0.0), 0.3, 0.4)
    # dense surface samples: side + two caps
    th = np.linspace(0, 2 * np.pi, 181)[:-1]
    zz = np.linspace(-0.2, 0.2, 81)
    rr = np.linspace(0.0, 0.3, 61)
    side = np.stack(np.meshgrid(th, zz), -1).reshape(-1, 2)
    side = np.column_stack([0.3 * np.cos(side[:, 0]), 0.3 * np.sin(side[:, 0]), side[:, 1]])
    cap = np.stack(np.meshgrid(th, rr), -1).reshape(-1, 2)
    cap = np.column_stack([cap[:, 1] * np.cos(cap[:, 0]), cap[:, 1] * np.sin(cap[:, 0])])
    surf = np.vstack([side, np.column_stack([cap, np.full(len(cap), 0.2)]), np.column_stack([cap, np.full(len(cap), -0.2)])])
    P = rng.uniform(-0.6, 0.6, (60, 3))
    S, _ = c.signed_distance(P)
    d = np.sqrt(((P[:, None, :] - surf[None]) ** 2).sum(-1)).min(1)
    inside = (np.hypot(P[:, 0], P[:, 1]) < 0.3) & (np.abs(P[:, 2]) < 0.2)
    np.testing.assert_allclose(np.abs(S), d, atol=6e-3)  # sampling resolution
    assert np.all((S < 0) == inside)


# ------------------------------------------------------------------------------------------
# gradients vs finite differences
# ------------------------------------------------------------------------------------------
def _points_away_from_kinks(ob, n, rng, lo=-0.7, hi=0.7):
    """Random points near ``ob`` whose finite differences do not straddle a kink."""
    ref = np.array(ob.reference_point)
    P = ref + rng.uniform(lo, hi, (n, 3))
    return P


@pytest.mark.parametrize("ob", [Sphere((0.2, 0.1, 0.5), 0.25), Cylinder((0.0, 0.0, 0.1), 0.25, 0.2)])
def test_gradient_fd_primitives(ob):
    rng = np.random.default_rng(RNG_SEED)
    P = _points_away_from_kinks(ob, 300, rng)
    if isinstance(ob, Cylinder):
        # inside a cylinder the distance has kinks on its medial surfaces: keep off them
        d = P - ob.center
        a = np.hypot(d[:, 0], d[:, 1]) - ob.radius_m
        b = np.abs(d[:, 2]) - 0.5 * ob.height_m
        keep = ~((a < 0) & (b < 0) & (np.abs(a - b) < 1e-3)) & (np.abs(d[:, 2]) > 1e-3)
        keep &= np.hypot(d[:, 0], d[:, 1]) > 1e-3
        P = P[keep]
    S, g = ob.signed_distance(P)
    gfd = fd_grad(lambda X: ob.signed_distance(X)[0], P)
    np.testing.assert_allclose(g, gfd, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(g, axis=1), 1.0, atol=1e-12)


def test_gradient_fd_obstacle_set_mixed():
    rng = np.random.default_rng(RNG_SEED + 1)
    obs = paper_obstacles() + [vase()]
    os_ = ObstacleSet(obs, delta_m=0.005)
    P = rng.uniform([0.0, 0.0, 0.0], [3.0, 2.5, 1.2], (150, 3))
    c, g = os_.clearance(P)
    assert c.shape == (150, 7) and g.shape == (150, 7, 3)
    for j in range(7):
        gfd = fd_grad(lambda X: os_.clearance_values(X)[:, j], P)
        # (the revolution solid's gradient is that of its polyline, exact away from the rare
        # points whose nearest segment changes within the FD step; none for this seed)
        np.testing.assert_allclose(g[:, j], gfd, atol=1e-6)


def test_clearance_matches_per_obstacle_and_columns():
    rng = np.random.default_rng(RNG_SEED)
    obs = [vase()] + paper_obstacles()[:3] + [Sphere((0.0, 0.0, 0.0), 0.1)]
    os_ = ObstacleSet(obs, safety_zone_m=[0.5, 0.5, 0.5, 0.5, 0.3], delta_m=0.01)
    P = rng.uniform(-0.5, 2.5, (40, 3))
    c, g = os_.clearance(P)
    S, gS = os_.signed_distance(P)
    for j, ob in enumerate(obs):
        s, gj = ob.signed_distance(P)
        np.testing.assert_allclose(c[:, j], s - 0.01, atol=1e-12)
        np.testing.assert_allclose(S[:, j], s, atol=1e-12)
        np.testing.assert_allclose(g[:, j], gj, atol=1e-12)
    np.testing.assert_allclose(os_.clearance_values(P), c, atol=1e-12)
    assert os_.min_clearance(P) == pytest.approx(c.min())
    np.testing.assert_array_equal(os_.in_zone(P), c <= os_.eps)


# ------------------------------------------------------------------------------------------
# safety zone / threshold semantics
# ------------------------------------------------------------------------------------------
def test_zone_threshold_matches_zone_radius():
    s = Sphere((0.0, 0.0, 0.0), 0.25)
    assert s.zone_thickness(0.5) == pytest.approx(0.25)
    eps = s.zone_threshold(0.5, 0.005)
    assert eps == pytest.approx(0.245)
    os_ = ObstacleSet([s], 0.5, 0.005)
    assert os_.eps[0] == pytest.approx(eps)
    # a point exactly on the zone boundary (0.5 from the centre) has c == eps, kappa == 0
    c = os_.clearance_values([[0.5, 0.0, 0.0]])
    assert c[0, 0] == pytest.approx(eps)
    assert os_.in_zone([[0.499, 0, 0]])[0, 0] and not os_.in_zone([[0.501, 0, 0]])[0, 0]
    k, _ = os_.penalty(os_.clearance_values([[0.501, 0, 0], [0.499, 0, 0]]))
    assert k[0, 0] == 0.0 and k[1, 0] > 0.0
    # cylinder: radial zone boundary at 0.5 from the axis at mid-height
    cyl = ObstacleSet([Cylinder((0, 0, 0.1), 0.25, 0.2)], 0.5, 0.005)
    assert cyl.in_zone([[0.499, 0, 0.1]])[0, 0] and not cyl.in_zone([[0.501, 0, 0.1]])[0, 0]
    # revolution solid: characteristic radius = max profile radius
    assert vase().characteristic_radius_m == pytest.approx(0.25, abs=1e-3)


def test_paper_scene_eps_and_collision():
    os_ = ObstacleSet(paper_obstacles(), 0.5, 0.005)
    np.testing.assert_allclose(os_.eps, 0.245)
    assert not os_.in_collision([[1.5, 1.0, 0.1], [0.5, 1.3, 1.0]])
    assert os_.in_collision([[0.7, 0.4, 0.2 + 0.004]])  # within delta above a cylinder top
    assert not os_.in_collision([[0.7, 0.4, 0.2 + 0.006]])
    assert os_.in_collision([[0.5, 1.3, 0.7]])
    np.testing.assert_allclose(os_.center_distance([[0.7, 0.4, 0.6]])[0], 0.5)


# ------------------------------------------------------------------------------------------
# penalty (22)
# ------------------------------------------------------------------------------------------
def test_quadratic_penalty_values_and_derivative():
    c = np.linspace(-0.1, 0.5, 601)
    k, dk = quadratic_penalty(c, 0.245, 3.0)
    np.testing.assert_allclose(k, np.where(c <= 0.245, 3.0 * (c - 0.245) ** 2, 0.0))
    assert np.all(k >= 0) and np.all(k[c >= 0.245] == 0) and np.all(dk[c >= 0.245] == 0)
    h = 1e-7
    kp, _ = quadratic_penalty(c + h, 0.245, 3.0)
    km, _ = quadratic_penalty(c - h, 0.245, 3.0)
    np.testing.assert_allclose(dk, (kp - km) / (2 * h), atol=1e-6)
    assert np.all(np.diff(k[c <= 0.245]) < 0)  # increasing towards the obstacle


def test_penalty_per_obstacle_rho_and_eps():
    os_ = ObstacleSet([Sphere((0, 0, 0), 0.25), Sphere((5, 0, 0), 0.1)], safety_zone_m=[0.5, 0.3], rho=[2.0, 5.0])
    np.testing.assert_allclose(os_.eps, [0.245, 0.195])
    k, dk = os_.penalty(np.array([[0.1, 0.1]]))
    np.testing.assert_allclose(k, [[2.0 * 0.145**2, 5.0 * 0.095**2]])
    np.testing.assert_allclose(dk, [[-4.0 * 0.145, -10.0 * 0.095]])
    k2, _ = os_.penalty(np.array([[0.1, 0.1]]), rho=1.0)
    np.testing.assert_allclose(k2, [[0.145**2, 0.095**2]])


def test_custom_penalty_is_used():
    def cubic(c, eps, rho):
        t = np.minimum(np.subtract(c, eps), 0.0)
        return -rho * t**3, -3.0 * rho * t**2

    os_ = ObstacleSet([Sphere((0, 0, 0), 0.25)], penalty=cubic, rho=2.0)
    P = np.array([[0.3, 0.0, 0.0]])
    c = os_.clearance_values(P)[0, 0]
    assert os_.penalty_sum(P) == pytest.approx(-2.0 * (c - 0.245) ** 3)
    r = os_.perturbation(P, np.eye(3)[None], np.zeros(3))
    np.testing.assert_allclose(r.dkappa_dq, -6.0 * (c - 0.245) ** 2 * np.array([1.0, 0, 0]))


# ------------------------------------------------------------------------------------------
# perturbation (21) with an analytic point map P(q)
# ------------------------------------------------------------------------------------------
def arm_points(q):
    """Platform translating in the plane + 2-link arm in a vertical plane.

    q = (x, y, th1, th2). Platform points: a ring at z = 0.1; arm: shoulder at (x, y, 0.35),
    link 1 (0.5 m) direction (cos th1, 0, sin th1), link 2 (0.45 m) at th1 + th2.
    Returns points (L, 3) and dP/dq (L, 3, 4).
    """
    x, y, t1, t2 = q
    ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    ring = np.column_stack([x + 0.3 * np.cos(ang), y + 0.3 * np.sin(ang), np.full(12, 0.1)])
    Jr = np.zeros((12, 3, 4))
    Jr[:, 0, 0] = 1.0
    Jr[:, 1, 1] = 1.0
    s1 = np.linspace(0.0, 0.5, 6)
    s2 = np.linspace(0.1, 0.45, 5)
    u1 = np.array([np.cos(t1), 0.0, np.sin(t1)])
    du1 = np.array([-np.sin(t1), 0.0, np.cos(t1)])
    u2 = np.array([np.cos(t1 + t2), 0.0, np.sin(t1 + t2)])
    du2 = np.array([-np.sin(t1 + t2), 0.0, np.cos(t1 + t2)])
    sh = np.array([x, y, 0.35])
    l1 = sh + s1[:, None] * u1
    l2 = sh + 0.5 * u1 + s2[:, None] * u2
    J1 = np.zeros((6, 3, 4))
    J1[:, 0, 0] = J1[:, 1, 1] = 1.0
    J1[:, :, 2] = s1[:, None] * du1
    J2 = np.zeros((5, 3, 4))
    J2[:, 0, 0] = J2[:, 1, 1] = 1.0
    J2[:, :, 2] = 0.5 * du1 + s2[:, None] * du2
    J2[:, :, 3] = s2[:, None] * du2
    return np.vstack([ring, l1, l2]), np.concatenate([Jr, J1, J2])


def test_arm_points_jacobian():
    q = np.array([0.3, 1.1, 0.4, -0.7])
    _, Jac = arm_points(q)
    h = 1e-6
    for i in range(4):
        e = np.zeros(4)
        e[i] = h
        fd = (arm_points(q + e)[0] - arm_points(q - e)[0]) / (2 * h)
        np.testing.assert_allclose(Jac[:, :, i], fd, atol=1e-8)


def _configs_in_zones(os_, n, rng):
    out = []
    while len(out) < n:
        q = np.array([rng.uniform(0.0, 3.0), rng.uniform(0.0, 2.4), rng.uniform(-0.5, 1.5), rng.uniform(-2, 2)])
        P, _ = arm_points(q)
        c = os_.clearance_values(P)
        if os_.penalty_sum(P) > 0 and c.min() > 0.01:
            out.append(q)
    return out


@pytest.mark.parametrize("with_rev", [False, True])
def test_perturbation_gradient_vs_fd(with_rev):
    rng = np.random.default_rng(RNG_SEED + 2)
    obs = paper_obstacles() + ([vase()] if with_rev else [])
    os_ = ObstacleSet(obs, 0.5, 0.005, rho=4.0)
    for q in _configs_in_zones(os_, 8, rng):
        P, Jac = arm_points(q)
        qd = rng.normal(size=4)
        r = os_.perturbation(P, Jac, qd)
        h = 1e-6
        fd = np.empty(4)
        for i in range(4):
            e = np.zeros(4)
            e[i] = h
            fd[i] = (os_.penalty_sum(arm_points(q + e)[0]) - os_.penalty_sum(arm_points(q - e)[0])) / (2 * h)
        np.testing.assert_allclose(r.dkappa_dq, fd, atol=2e-6 * max(1.0, np.abs(fd).max()))
        ks = os_.penalty_sum(P)
        assert r.kappa_sum == pytest.approx(ks, rel=1e-12)
        np.testing.assert_allclose(r.qdd_o, -r.dkappa_dq - ks * qd, atol=1e-12)
        assert r.min_clearance == pytest.approx(os_.min_clearance(P), abs=1e-12)
        assert r.n_active == int(np.count_nonzero(os_.clearance_values(P) < os_.eps))


def _dense_reference(os_, P, Jac, qd, rho=None):
    c, g = os_.clearance(P)
    k, dk = os_.penalty(c, rho)
    dk_dq = np.einsum("lj,ljk,lkn->n", dk, g, Jac)
    return -dk_dq - k.sum() * qd, k.sum(), c.min()


def _cubic_penalty(c, eps, rho):
    t = np.minimum(np.subtract(c, eps), 0.0)
    return -rho * t**3, -3.0 * rho * t**2


@pytest.mark.parametrize("with_rev, penalty", [(False, quadratic_penalty), (True, quadratic_penalty), (False, _cubic_penalty)])
def test_perturbation_prefilter_matches_dense(with_rev, penalty):
    """The prefilter must not drop a pair inside a zone (incl. points inside obstacles)."""
    rng = np.random.default_rng(RNG_SEED + 3)
    obs = paper_obstacles() + ([vase()] if with_rev else [])
    rho = [1, 2, 3, 4, 5, 6] + ([7] if with_rev else [])
    os_ = ObstacleSet(obs, 0.5, 0.005, rho=rho, penalty=penalty)
    n = 5
    hits = 0
    for _ in range(60):
        P = rng.uniform([0.0, 0.0, -0.2], [3.0, 2.5, 1.2], (110, 3))
        Jac = rng.normal(size=(110, 3, n))
        qd = rng.normal(size=n)
        for rho in (None, 2.5):
            r = os_.perturbation(P, Jac, qd, rho=rho)
            qdd, ks, cmin = _dense_reference(os_, P, Jac, qd, rho)
            np.testing.assert_allclose(r.qdd_o, qdd, rtol=1e-10, atol=1e-12)
            assert r.kappa_sum == pytest.approx(ks, rel=1e-12, abs=1e-15)
            assert r.min_clearance == pytest.approx(cmin, abs=1e-12)
        hits += r.n_active > 0
    assert hits > 30
    # a point far from everything: zero perturbation, exact (lazy) min clearance
    P = np.array([[1.6, 1.2, 1.3], [1.62, 1.2, 1.3]])
    r = os_.perturbation(P, np.zeros((2, 3, n)), np.ones(n))
    assert r.kappa_sum == 0.0 and not r.qdd_o.any() and r.n_active == 0
    assert r.min_clearance == pytest.approx(os_.min_clearance(P))


def test_perturbation_inside_obstacle_pushes_out():
    os_ = ObstacleSet(paper_obstacles(), rho=10.0)
    # points inside a cylinder (near its side) and inside a sphere
    P = np.array([[0.7 + 0.2, 0.4, 0.1], [0.5, 1.3, 0.7 + 0.1], [0.5, 1.3, 0.7]])
    for l in range(3):
        Jac = np.eye(3)[None]
        r = os_.perturbation(P[l : l + 1], Jac, np.zeros(3))
        c, g = os_.clearance(P[l : l + 1])
        j = int(np.argmin(c[0]))
        # the push -dkappa/dP is along +grad S (outward)
        assert r.qdd_o @ g[0, j] > 0
        qdd, ks, _ = _dense_reference(os_, P[l : l + 1], Jac, np.zeros(3))
        np.testing.assert_allclose(r.qdd_o, qdd, atol=1e-12)


def test_empty_set():
    os_ = ObstacleSet([])
    P = np.zeros((3, 3))
    r = os_.perturbation(P, np.zeros((3, 3, 2)), np.ones(2))
    assert r.kappa_sum == 0.0 and r.min_clearance == math.inf and not r.qdd_o.any()
    assert os_.min_clearance(P) == math.inf and not os_.in_collision(P)
    assert os_.clearance(P)[0].shape == (3, 0)


# ------------------------------------------------------------------------------------------
# Lyapunov function (23)-(25)
# ------------------------------------------------------------------------------------------
def _simulate(os_, offsets, q0, v0, dt=1e-3, t_end=6.0):
    """Rigid translating body P_l = q + offset_l under qdd = qdd_o (semi-implicit RK2)."""
    L = len(offsets)
    Jac = np.broadcast_to(np.eye(3), (L, 3, 3)).copy()
    q, v = np.array(q0, float), np.array(v0, float)
    V, cmin, ks = [], [], []

    def acc(q, v):
        return os_.perturbation(q + offsets, Jac, v)

    for _ in range(int(t_end / dt)):
        r = acc(q, v)
        V.append(0.5 * v @ v + r.kappa_sum)
        cmin.append(r.min_clearance)
        ks.append(r.kappa_sum)
        # midpoint (RK2) step
        qm, vm = q + 0.5 * dt * v, v + 0.5 * dt * r.qdd_o
        rm = acc(qm, vm)
        q, v = q + dt * vm, v + dt * rm.qdd_o
        if r.kappa_sum == 0.0 and rm.kappa_sum == 0.0:
            break
    return np.array(V), np.array(cmin), np.array(ks), v


@pytest.mark.parametrize(
    "q0, v0, rho",
    [
        ([-0.42, 0.03, 0.02], [0.8, 0.0, 0.0], 40.0),  # in the sphere's zone, heading for it
        ([-0.30, 0.10, 0.05], [0.0, 0.0, 0.0], 2.0),  # deep in the zone, at rest, weak penalty
        ([0.45, 0.0, 0.15], [0.0, 0.6, 0.0], 10.0),  # between sphere and cylinder, tangential
    ],
)
def test_lyapunov_decreases_and_robot_leaves_zone(q0, v0, rho):
    sph = Sphere((0.0, 0.0, 0.0), 0.25)
    os_ = ObstacleSet([sph, Cylinder((0.9, 0.0, 0.1), 0.25, 0.2)], 0.5, 0.005, rho=rho)
    offsets = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.05, 0.0], [0.05, 0.05, 0.02]])
    V, cmin, ks, v_end = _simulate(os_, offsets, q0, v0)
    assert ks[0] > 0.0
    # V_l is non-increasing along the motion (25), up to the integration error
    assert np.all(np.diff(V) <= 1e-7 * max(1.0, V[0]))
    assert V[-1] < V[0]
    # no collision (guaranteed when V_l(0) < rho eps^2, the value of one pair on the enlarged
    # surface, as V_l cannot increase)
    assert V[0] < rho * os_.eps.min() ** 2 or rho < 5.0
    assert cmin.min() > 0.0
    # it leaves the zone (kappa = 0) or stops
    assert ks[-1] == 0.0 or np.linalg.norm(v_end) < 1e-3


def test_lyapunov_derivative_formula():
    """dV/dt along (21) equals -(sum kappa) |q_dot|^2 (25), checked by a small time step."""
    os_ = ObstacleSet(paper_obstacles(), rho=5.0)
    q = np.array([0.75, 1.15, 0.2, 0.9])
    P, Jac = arm_points(q)
    assert os_.penalty_sum(P) > 0
    qd = np.array([0.1, -0.2, 0.3, 0.1])
    r = os_.perturbation(P, Jac, qd)
    # V(t) = 1/2 |qd|^2 + sum kappa(q); dV/dt = qd.qdd + dkappa/dq . qd
    dV = qd @ r.qdd_o + r.dkappa_dq @ qd
    assert dV == pytest.approx(-r.kappa_sum * (qd @ qd), rel=1e-12)
    h = 1e-6
    V = lambda t: os_.lyapunov(arm_points(q + t * qd + 0.5 * t * t * r.qdd_o)[0], qd + t * r.qdd_o)
    assert (V(h) - V(-h)) / (2 * h) == pytest.approx(dV, rel=1e-5, abs=1e-9)


# ------------------------------------------------------------------------------------------
# solid of revolution
# ------------------------------------------------------------------------------------------
def test_revolution_cylinder_profile_matches_cylinder():
    rng = np.random.default_rng(RNG_SEED)
    rev = RevolutionSolid((0.7, 0.4, 0.0), [(0.0, 0.25), (0.1, 0.25), (0.2, 0.25)])
    cyl = Cylinder((0.7, 0.4, 0.1), 0.25, 0.2)
    P = np.array(cyl.center) + rng.uniform(-0.6, 0.6, (400, 3))
    S_r, g_r = rev.signed_distance(P)
    S_c, g_c = cyl.signed_distance(P)
    np.testing.assert_allclose(S_r, S_c, atol=1e-12)
    d = P - cyl.center
    a = np.hypot(d[:, 0], d[:, 1]) - 0.25
    b = np.abs(d[:, 2]) - 0.1
    away = (np.minimum(np.abs(a), np.abs(b)) > 1e-3) & ~((a < 0) & (b < 0) & (np.abs(a - b) < 1e-3))
    np.testing.assert_allclose(g_r[away], g_c[away], atol=1e-9)
    os_r = ObstacleSet([rev])
    os_c = ObstacleSet([cyl])
    np.testing.assert_allclose(os_r.eps, os_c.eps)
    np.testing.assert_allclose(os_r.clearance_values(P), os_c.clearance_values(P), atol=1e-12)


def test_revolution_nonconvex_vs_dense_reference():
    rng = np.random.default_rng(RNG_SEED)
    v = vase()
    prof = np.array(v.profile)
    H = v.height_m
    # an independent, much denser boundary of the (rho, h) cross-section
    hh = np.linspace(0, H, 20001)
    rr = PchipInterpolator(prof[:, 0], prof[:, 1])(hh)
    bnd = np.vstack(
        [
            np.column_stack([np.linspace(0, rr[0], 2001), np.zeros(2001)]),
            np.column_stack([rr, hh]),
            np.column_stack([np.linspace(rr[-1], 0, 2001), np.full(2001, H)]),
        ]
    )
    P = np.array(v.base) + rng.uniform([-0.5, -0.5, -0.2], [0.5, 0.5, 0.9], (300, 3))
    S, _ = v.signed_distance(P)
    d = P - v.base
    q = np.column_stack([np.hypot(d[:, 0], d[:, 1]), d[:, 2]])
    ref = np.sqrt(((q[:, None, :] - bnd[None]) ** 2).sum(-1)).min(1)
    inside = (d[:, 2] > 0) & (d[:, 2] < H) & (q[:, 0] < PchipInterpolator(prof[:, 0], prof[:, 1])(np.clip(d[:, 2], 0, H)))
    np.testing.assert_allclose(np.abs(S), ref, atol=2e-4)
    far = ref > 1e-3
    assert np.all((S[far] < 0) == inside[far])
    # points in the waist's concavity are outside although within the max radius
    Pw = np.array([[v.base[0] + 0.18, v.base[1], v.base[2] + 0.4]])
    assert v.signed_distance(Pw)[0][0] > 0.05
    np.testing.assert_allclose(v.radius_at([0.0, 0.4, 0.7, 0.8]), [0.15, 0.1, 0.05, np.nan])


def test_revolution_gradient_on_surface_and_axis():
    v = vase()
    h = 0.3
    r = float(v.radius_at(h))
    S, g = v.signed_distance(np.array([[v.base[0] + r, v.base[1], v.base[2] + h], [v.base[0], v.base[1], v.base[2] + 0.35]]))
    assert abs(S[0]) < 1e-4
    np.testing.assert_allclose(np.linalg.norm(g, axis=1), 1.0, atol=1e-9)
    assert g[0, 0] > 0.5  # outward
    assert S[1] < 0  # axis point inside


# ------------------------------------------------------------------------------------------
# validation
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Sphere((0, 0, 0), -0.1), "radius_m must be > 0, got -0.1"),
        (lambda: Sphere((0, 0, 0), 0.0), "radius_m must be > 0"),
        (lambda: Sphere((0, np.nan, 0), 0.1), "center must be finite"),
        (lambda: Sphere((0, 0), 0.1), "3-vector"),
        (lambda: Sphere((0, 0, 0), math.inf), "radius_m must be finite"),
        (lambda: Sphere((0, 0, 0), "big"), "radius_m must be a real number"),
        (lambda: Cylinder((0, 0, 0), 0.25, 0.0), "height_m must be > 0, got 0.0"),
        (lambda: Cylinder((0, 0, 0), -1, 0.2), "Cylinder.radius_m must be > 0, got -1"),
        (lambda: RevolutionSolid((0, 0, 0), [(0, 0.1)]), r"shape \(N >= 2, 2\)"),
        (lambda: RevolutionSolid((0, 0, 0), [(0.1, 0.1), (0.2, 0.1)]), "start at h = 0, got h_0 = 0.1"),
        (lambda: RevolutionSolid((0, 0, 0), [(0, 0.1), (0.2, 0.1), (0.2, 0.3)]), "strictly increasing"),
        (lambda: RevolutionSolid((0, 0, 0), [(0, 0.1), (0.2, -0.1)]), r"r\[1\]=-0.1"),
        (lambda: RevolutionSolid((0, 0, 0), [(0, 0.0), (0.2, 0.0)]), "radius > 0"),
        (lambda: RevolutionSolid((0, 0, 0), [(0, 0.1), (np.inf, 0.1)]), "finite"),
        (lambda: RevolutionSolid((0, 0, 0), [(0, 0.1), (0.2, 0.1)], n_samples=1), "n_samples"),
        (lambda: ObstacleSet([Sphere((0, 0, 0), 0.25)], safety_zone_m=0.2), "must exceed the characteristic radius"),
        (lambda: ObstacleSet([Sphere((0, 0, 0), 0.25)], safety_zone_m=0.3, delta_m=0.06), "eps .* must be > 0"),
        (lambda: ObstacleSet([Sphere((0, 0, 0), 0.25)], delta_m=-0.01), "delta_m must be >= 0, got -0.01"),
        (lambda: ObstacleSet([Sphere((0, 0, 0), 0.25)], rho=0.0), "rho must be > 0, got 0.0"),
        (lambda: ObstacleSet([Sphere((0, 0, 0), 0.25)], rho=[1.0, 2.0]), "one value per obstacle"),
        (lambda: ObstacleSet([Sphere((0, 0, 0), 0.25)], safety_zone_m=[0.5, 0.5]), "one value per obstacle"),
        (lambda: ObstacleSet([(0, 0, 0)]), r"obstacles\[0\] must be a Sphere"),
        (lambda: ObstacleSet([Sphere((0, 0, 0), 0.25)], penalty=3), "penalty must be callable"),
    ],
)
def test_validation_errors(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_call_shape_errors():
    os_ = ObstacleSet(paper_obstacles())
    with pytest.raises(ValueError, match=r"points must have shape \(L, 3\)"):
        os_.clearance(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="point_jacobians must have shape"):
        os_.perturbation(np.zeros((4, 3)), np.zeros((3, 3, 5)), np.zeros(5))
    with pytest.raises(ValueError, match="q_dot must have shape"):
        os_.perturbation(np.zeros((4, 3)), np.zeros((4, 3, 5)), np.zeros(4))
    with pytest.raises(ValueError, match="rho must be > 0"):
        os_.perturbation(np.zeros((4, 3)), np.zeros((4, 3, 5)), np.zeros(5), rho=-1.0)


def test_obstacles_are_frozen_and_hashable():
    s = Sphere([0, 0, 0.5], 0.25)
    assert s.center == (0.0, 0.0, 0.5)
    with pytest.raises(Exception):
        s.radius_m = 1.0  # type: ignore[misc]
    v = vase()
    assert hash(v) == hash(vase()) and v == vase()
    os_ = ObstacleSet([s])
    with pytest.raises(ValueError):
        os_.rho[0] = 2.0  # baked into the precomputed tables
