"""ObstacleSet: clearances (20), penalty (22) per obstacle, perturbation (21), Lyapunov function (23)-(25)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from obstacle_helpers import RNG_SEED, arm_points, fd_grad, paper_obstacles, vase

from mobmanip_planner.core.obstacles.obstacle_set import ObstacleSet, perturbation_21
from mobmanip_planner.core.obstacles.penalty import cubic_penalty, quadratic_penalty
from mobmanip_planner.core.obstacles.shapes import Cylinder, Sphere


def test_zone_boundary_is_where_the_penalty_starts():
    s = Sphere((0.0, 0.0, 0.0), 0.25)
    os_ = ObstacleSet([s], 0.5, 0.005)
    assert os_.eps[0] == pytest.approx(0.245)
    # a point exactly on the zone boundary (0.5 from the centre) has c == eps, kappa == 0
    c = os_.clearance_values([[0.5, 0.0, 0.0]])
    assert c[0, 0] == pytest.approx(0.245)
    assert os_.in_zone([[0.499, 0, 0]])[0, 0] and not os_.in_zone([[0.501, 0, 0]])[0, 0]
    k, _ = os_.penalty(os_.clearance_values([[0.501, 0, 0], [0.499, 0, 0]]))
    assert k[0, 0] == 0.0 and k[1, 0] > 0.0
    # cylinder: radial zone boundary at 0.5 from the axis at mid-height
    cyl = ObstacleSet([Cylinder((0, 0, 0.1), 0.25, 0.2)], 0.5, 0.005)
    assert cyl.in_zone([[0.499, 0, 0.1]])[0, 0] and not cyl.in_zone([[0.501, 0, 0.1]])[0, 0]


def test_penalty_per_obstacle_rho_and_eps():
    os_ = ObstacleSet(
        [Sphere((0, 0, 0), 0.25), Sphere((5, 0, 0), 0.1)], safety_zone_m=[0.5, 0.3], rho=[2.0, 5.0]
    )
    np.testing.assert_allclose(os_.eps, [0.245, 0.195])
    k, dk = os_.penalty(np.array([[0.1, 0.1]]))
    np.testing.assert_allclose(k, [[2 * 2.0 / (3 * 0.245) * 0.145**3, 2 * 5.0 / (3 * 0.195) * 0.095**3]])
    np.testing.assert_allclose(dk, [[-2 * 2.0 / 0.245 * 0.145**2, -2 * 5.0 / 0.195 * 0.095**2]])
    k2, _ = os_.penalty(np.array([[0.1, 0.1]]), rho=1.5)
    np.testing.assert_allclose(k2, [[0.145**3 / 0.245, 0.095**3 / 0.195]])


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
    assert os_.kernel_table is None  # the compiled kernel knows only its own penalty


def test_kernel_table_only_for_rounded_cylinders_and_the_compiled_penalty():
    assert ObstacleSet(paper_obstacles()).kernel_table is not None
    assert ObstacleSet(paper_obstacles() + [vase()]).kernel_table is None
    assert ObstacleSet(paper_obstacles(), penalty=quadratic_penalty).kernel_table is None
    assert ObstacleSet([]).kernel_table is None


def test_push_21_enters_the_zone_without_jumps():
    """Along a ray through a sphere's zone boundary the push |dkappa/dq| and its rate are continuous."""
    os_ = ObstacleSet([Sphere((0.0, 0.0, 0.0), 0.25)], 0.5, 0.005, rho=3000.0)
    jacobian = np.eye(3)[None]

    def push(r):
        return os_.perturbation([[r, 0.0, 0.0]], jacobian, np.zeros(3)).dkappa_dq[0]

    boundary = 0.5  # c = eps at |P| = 0.25 + 0.005 + 0.245
    for h in (1e-2, 1e-3):
        k = 1e-3 * h
        rate_in = (push(boundary - h + k) - push(boundary - h - k)) / (2 * k)
        rate_out = (push(boundary + h + k) - push(boundary + h - k)) / (2 * k)
        assert rate_out == 0.0 and abs(rate_in) == pytest.approx(4 * 3000.0 / 0.245 * h, rel=1e-4)
        assert abs(push(boundary - h) - push(boundary + h)) <= 2 * 3000.0 / 0.245 * h**2 * (1 + 1e-9)
    # at the enlarged surface the push is the paper's 2 rho eps
    assert push(0.255) == pytest.approx(-2 * 3000.0 * 0.245)


def test_perturbation_21_formula():
    np.testing.assert_allclose(
        perturbation_21(np.array([1.0, -2.0]), 3.0, np.array([0.5, 1.0])), [-2.5, -1.0]
    )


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


def test_paper_scene_eps_and_collision():
    os_ = ObstacleSet(paper_obstacles(), 0.5, 0.005)
    np.testing.assert_allclose(os_.eps, 0.245)
    assert not os_.in_collision([[1.5, 1.0, 0.1], [0.5, 1.3, 1.0]])
    assert os_.in_collision([[0.7, 0.4, 0.2 + 0.004]])  # within delta above a cylinder top
    assert not os_.in_collision([[0.7, 0.4, 0.2 + 0.006]])
    assert os_.in_collision([[0.5, 1.3, 0.7]])
    np.testing.assert_allclose(os_.center_distance([[0.7, 0.4, 0.6]])[0], 0.5)


def _configs_in_zones(os_, n, rng):
    out = []
    while len(out) < n:
        q = np.array(
            [rng.uniform(0.0, 3.0), rng.uniform(0.0, 2.4), rng.uniform(-0.5, 1.5), rng.uniform(-2, 2)]
        )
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


def _unscaled_cubic_penalty(c, eps, rho):
    t = np.minimum(np.subtract(c, eps), 0.0)
    return -rho * t**3, -3.0 * rho * t**2


@pytest.mark.parametrize(
    "with_rev, penalty",
    [
        (False, cubic_penalty),
        (True, cubic_penalty),
        (False, quadratic_penalty),
        (False, _unscaled_cubic_penalty),
    ],
)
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
    # no collision (guaranteed when V_l(0) < kappa(0) = 2/3 rho eps^2, the value of one pair on
    # the enlarged surface, as V_l cannot increase)
    assert V[0] < os_.penalty(np.zeros(2))[0].min() or rho < 5.0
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


@pytest.mark.parametrize(
    "make, match",
    [
        (
            lambda: ObstacleSet([Sphere((0, 0, 0), 0.25)], safety_zone_m=0.2),
            "must exceed the characteristic radius",
        ),
        (
            lambda: ObstacleSet([Sphere((0, 0, 0), 0.25)], safety_zone_m=0.3, delta_m=0.06),
            "eps .* must be > 0",
        ),
        (lambda: ObstacleSet([Sphere((0, 0, 0), 0.25)], delta_m=-0.01), "delta_m must be >= 0, got -0.01"),
        (lambda: ObstacleSet([Sphere((0, 0, 0), 0.25)], rho=0.0), "rho must be > 0, got 0.0"),
        (lambda: ObstacleSet([Sphere((0, 0, 0), 0.25)], rho=[1.0, 2.0]), "one value per obstacle"),
        (lambda: ObstacleSet([Sphere((0, 0, 0), 0.25)], safety_zone_m=[0.5, 0.5]), "one value per obstacle"),
        (lambda: ObstacleSet([(0, 0, 0)]), r"obstacles\[0\] must be a Sphere"),
        (lambda: ObstacleSet([Sphere((0, 0, 0), 0.25)], penalty=3), "penalty must be callable"),
    ],
)
def test_bad_sets_are_rejected_with_the_value(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_parameters_are_read_only():
    os_ = ObstacleSet([Sphere([0, 0, 0.5], 0.25)])
    with pytest.raises(ValueError):
        os_.rho[0] = 2.0  # baked into the precomputed tables


def test_for_goal_shrinks_only_the_zones_that_cover_the_goal_and_keeps_a_minimum():
    """The near-goal rule: the goal ends outside every zone by the margin (its penalty (22) and
    push (21) are zero there), never thinner than the minimum, others untouched."""
    from mobmanip_planner.core.obstacles.obstacle_set import GOAL_ZONE_MARGIN_M, MIN_ZONE_THICKNESS_M

    left, right = (
        Sphere((0.0, -0.45, 1.0), 0.2),
        Sphere((0.0, 0.45, 1.0), 0.2),
    )  # surfaces 0.25 m from the goal
    far, touching = Cylinder((3.0, 0.0, 0.1), 0.25, 0.2), Sphere((0.0, 0.0, 1.24), 0.2)
    s = ObstacleSet([left, right, far, touching], safety_zone_m=0.5, delta_m=0.005, rho=3000.0)
    goal = np.array([0.0, 0.0, 1.0])
    assert s.in_zone(goal).all(axis=0).tolist() == [True, True, False, True]
    g = s.for_goal(goal)
    assert isinstance(g, ObstacleSet) and g.obstacles == s.obstacles and g.rho.tolist() == s.rho.tolist()
    thickness = g.safety_zone_m - np.array([0.2, 0.2, 0.25, 0.2])
    np.testing.assert_allclose(thickness, [0.25 - GOAL_ZONE_MARGIN_M] * 2 + [0.25, MIN_ZONE_THICKNESS_M])
    assert not g.in_zone(goal)[0, :3].any() and g.penalty_sum(goal[None]) > 0.0  # 0.04 m: still in
    kappa, dkappa = g.penalty(g.clearance_values(goal))
    assert not kappa[0, :3].any() and not dkappa[0, :3].any()
    # the goal outside by exactly the margin
    np.testing.assert_allclose(g.clearance_values(goal)[0, :2] - g.eps[:2], GOAL_ZONE_MARGIN_M)
    assert s.for_goal((10.0, 10.0, 1.0)) is s  # nothing to shrink
    with pytest.raises(ValueError, match="min_thickness_m=0.001 must exceed delta_m=0.005"):
        s.for_goal(goal, min_thickness_m=0.001)


def test_point_radii_are_subtracted_from_every_clearance(rng):
    s = ObstacleSet(paper_obstacles(), 0.5, 0.005, rho=10.0)
    P = rng.uniform([0, 0, 0], [3, 2.5, 1.2], (40, 3))
    radii = rng.uniform(0.0, 0.2, 40)
    np.testing.assert_allclose(s.clearance_values(P, radii), s.clearance_values(P) - radii[:, None])
    np.testing.assert_allclose(s.clearance(P, radii)[0], s.clearance(P)[0] - radii[:, None])
    J = rng.normal(size=(40, 3, 5))
    with_r = s.perturbation(P, J, np.zeros(5), point_radii=radii)
    c = s.clearance_values(P, radii)
    kappa, dk = s.penalty(c)
    assert with_r.kappa_sum == pytest.approx(kappa.sum(), rel=1e-12)
    grad = s.clearance(P)[1]
    expected = np.einsum("lj,ljk,lkn->n", dk, grad, J)
    np.testing.assert_allclose(with_r.dkappa_dq, expected, rtol=1e-10, atol=1e-12)
    assert with_r.min_clearance == pytest.approx(c.min())
    with pytest.raises(ValueError, match="one value per point"):
        s.clearance_values(P, radii[:3])


def test_subset_keeps_each_obstacles_zone_and_strength():
    s = ObstacleSet(paper_obstacles(), safety_zone_m=[0.5, 0.6, 0.5, 0.7, 0.5, 0.8], rho=[1, 2, 3, 4, 5, 6])
    sub = s.subset([1, 3, 5])
    assert sub.obstacles == tuple(paper_obstacles()[j] for j in (1, 3, 5))
    assert sub.safety_zone_m.tolist() == [0.6, 0.7, 0.8] and sub.rho.tolist() == [2, 4, 6]
    np.testing.assert_array_equal(sub.kernel_table, s.kernel_table[[1, 3, 5]])
