"""The compiled pair kernel of (20)-(22) equals the numpy ObstacleSet, to 1e-10."""

import numpy as np
import pytest

from mobmanip_planner.core.io.scenario import ObstacleSpec, load_scenario, obstacle_set
from mobmanip_planner.core.obstacles import pair_kernel
from mobmanip_planner.core.obstacles.avoidance import Avoidance


def _random_q(rng):
    return np.array(
        [
            rng.uniform(-0.5, 3),
            rng.uniform(-0.5, 2.5),
            rng.uniform(-3, 3),
            0,
            0,
            rng.uniform(-2, 2),
            rng.uniform(0.5, 1.5),
            rng.uniform(0, 2),
        ]
    )


def test_compiled_kernel_equals_the_numpy_obstacle_set(law, rng):
    """The C pair kernel + reverse-mode J^T g against ObstacleSet.perturbation (numpy)."""
    scene = load_scenario()
    avoidance = Avoidance(law, obstacle_set(scene.obstacles, scene.safety_zone, scene.delta, rho=3000.0))
    assert avoidance._kernel is not None and avoidance.obstacles.kernel_table is not None
    active = 0
    for _ in range(100):
        q = _random_q(rng)
        points, jac = law.points_and_jacobians(q)
        reference = avoidance.obstacles.perturbation(points, jac, np.zeros(8))
        dk, ksum, clearance, lowest = avoidance._penalty_terms(q)
        assert lowest == clearance.min()
        np.testing.assert_allclose(dk, reference.dkappa_dq, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(ksum, reference.kappa_sum, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(
            clearance, avoidance.obstacles.clearance_values(points).min(axis=0), atol=1e-12
        )
        active += ksum > 0
    assert active > 10


def test_kernel_pushes_out_of_an_obstacle_the_robot_is_inside(law):
    """Points inside a cylinder (the kernel's nearest-face branch) and deep in the zones."""
    q = np.array([1.0, 1.0, 0.3, 0, 0, 0.4, 0.8, 1.0])
    points, jac = law.points_and_jacobians(q)
    around = ObstacleSpec("cylinder", tuple(points[0]), 0.3, 0.4)  # around the first collision point
    beside = ObstacleSpec("sphere", tuple(points[-1] + [0.2, 0.0, 0.0]), 0.25)
    avoidance = Avoidance(law, obstacle_set([around, beside], 0.6, 0.005, rho=3000.0))
    reference = avoidance.obstacles.perturbation(points, jac, np.zeros(8))
    dk, ksum, clearance, lowest = avoidance._penalty_terms(q)
    assert lowest < 0.0 and ksum > 0.0
    np.testing.assert_allclose(dk, reference.dkappa_dq, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(ksum, reference.kappa_sum, rtol=1e-12)
    assert lowest == pytest.approx(reference.min_clearance, abs=1e-12)


def test_kernel_source_has_the_table_layout_and_the_penalty():
    from mobmanip_planner.core.obstacles import kernel_table, penalty

    assert kernel_table.c_defines() in pair_kernel.KERNEL and penalty.C_SOURCE in pair_kernel.KERNEL


def test_pruned_kernel_gives_the_same_push_and_counts_only_pairs_within_reach(law, rng):
    """prune=True skips pairs beyond each zone's bounding sphere (ZONE_REACH): kappa = 0 there."""
    scene = load_scenario()
    obstacles = obstacle_set(scene.obstacles, scene.safety_zone, scene.delta, rho=3000.0)
    kernel = Avoidance(law, obstacles)._kernel
    table = obstacles.kernel_table
    for _ in range(100):
        q = _random_q(rng)
        dk, ksum, cmin, lowest = kernel(q, table)
        dk_p, ksum_p, cmin_p, lowest_p = kernel(q, table, prune=True)
        np.testing.assert_array_equal(dk_p, dk)
        assert ksum_p == ksum
        within = np.isfinite(cmin_p)
        np.testing.assert_array_equal(cmin_p[within], cmin[within])
        assert np.all(cmin[~within] > obstacles.eps[~within])  # skipped: outside the zone
        if lowest < obstacles.eps_min:
            assert lowest_p == lowest
