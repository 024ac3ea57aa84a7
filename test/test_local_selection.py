"""The law's local table (core/obstacles/local_selection.py, avoidance.Avoidance): with
thousands of obstacles the law sees only those within reach, gives the same perturbation (21)
as the whole set, and selects again only after the robot has moved the margin."""

from __future__ import annotations

import numpy as np
import pytest

from mobmanip_planner.core.obstacles.avoidance import Avoidance
from mobmanip_planner.core.obstacles.box import Box
from mobmanip_planner.core.obstacles.local_selection import LocalSelection
from mobmanip_planner.core.obstacles.obstacle_set import ObstacleSet
from mobmanip_planner.core.obstacles.shapes import Cylinder, Sphere


def _field(rng, n: int, half_m: float) -> ObstacleSet:
    centres = rng.uniform([-half_m, -half_m, 0.2], [half_m, half_m, 1.8], (n, 3))
    shapes = [
        Sphere(tuple(c), 0.08) if k % 3 else Cylinder((c[0], c[1], 0.3), 0.06, 0.6)
        for k, c in enumerate(centres)
    ]
    shapes += [Box((0.0, 1.2, 1.0), (6.0, 0.1, 2.0), 0.2)]  # a long wall: large reach, tested apart
    return ObstacleSet(shapes, safety_zone_m=0.3, delta_m=0.005, rho=3000.0)


def test_selection_keeps_every_obstacle_whose_zone_a_nearby_point_can_enter(rng):
    s = _field(rng, 3000, 12.0)
    selection = LocalSelection(s, point_radius_max_m=0.05, margin_m=0.3)
    points = rng.uniform([-1, -1, 0], [1, 1, 1.5], (60, 3))
    chosen = selection.select(points)
    assert 0 < chosen.size < 200 and len(s) - 1 in chosen  # few, and the wall
    # any point within the margin of an anchor: obstacles not chosen have no penalty there
    moved = points + rng.normal(size=points.shape) * 0.1
    moved = (
        points + (moved - points) * np.minimum(1.0, 0.299 / np.linalg.norm(moved - points, axis=1))[:, None]
    )
    radii = np.full(60, 0.05)
    others = np.setdiff1d(np.arange(len(s)), chosen)
    assert (s.clearance_values(moved, radii)[:, others] > s.eps[others]).all()


@pytest.mark.parametrize("compiled", [True, False])
def test_avoidance_with_thousands_of_obstacles_equals_the_whole_set(law, rng, compiled):
    s = _field(rng, 2000, 5.0)
    local = Avoidance(law, s)
    if not compiled:
        local._kernel = None
    q = np.array([0.0, 0.0, 0.3, 0.0, 0.0, 0.4, 0.8, 0.9])
    active = 0
    for k in range(60):  # drive through the field: 6 cm per step
        q[0] += 0.06
        q[2] += 0.02
        points, jac = law.points_and_jacobians(q)
        whole = s.perturbation(points, jac, np.zeros(8))
        dk, ksum, _, lowest = local._penalty_terms(q)
        np.testing.assert_allclose(dk, whole.dkappa_dq, rtol=1e-9, atol=1e-8)
        assert ksum == pytest.approx(whole.kappa_sum, rel=1e-10, abs=1e-12)
        if lowest < s.eps_min:
            assert lowest == pytest.approx(whole.min_clearance, abs=1e-12)
        active += ksum > 0
    assert active > 10 and 4 <= local.selections <= 25  # selected again only after moving the margin
    assert local.selected.size < 300
    np.testing.assert_allclose(
        local.clearance_per_obstacle(q),
        s.clearance_values(law.points_and_jacobians(q)[0]).min(axis=0),
        atol=1e-12,
    )
