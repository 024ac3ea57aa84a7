"""Oriented rounded boxes: S (19) and its gradient against independent computations, the
compiled kernel against numpy, the box's zone, footprint and marker."""

from __future__ import annotations

import math

import numpy as np
import pytest
from obstacle_helpers import fd_grad
from scipy.optimize import minimize

from mobmanip_planner.core.io.scenario import ObstacleSpec, obstacle_set
from mobmanip_planner.core.obstacles import kernel_table as col
from mobmanip_planner.core.obstacles.avoidance import Avoidance
from mobmanip_planner.core.obstacles.box import BOX_ROUNDING_M, Box
from mobmanip_planner.core.obstacles.obstacle_set import ObstacleSet
from mobmanip_planner.core.obstacles.shapes import Cylinder, Sphere

WALL = Box((1.0, -0.5, 0.9), (2.0, 0.12, 1.8), yaw_rad=0.7)
TABLE_TOP = Box((2.0, 1.0, 0.75), (1.2, 0.8, 0.04), yaw_rad=-1.9)
CUBE = Box((0.0, 0.0, 0.25), (0.5, 0.5, 0.5))


def _local(box: Box, P: np.ndarray) -> np.ndarray:
    """P in the box's frame (an independent rotation: a 3 x 3 matrix)."""
    c, s = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return (P - np.asarray(box.center)) @ R


def _distance_by_optimisation(box: Box, point: np.ndarray) -> float:
    """Outside: min |p - x| over x in the core box (scipy, bounded), plus nothing else; the
    rounded box is the core grown by r, so its distance is that minus r."""
    p = _local(box, point[None, :])[0]
    h = np.asarray(box.core_half_sizes_m)
    res = minimize(
        lambda x: float(((p - x) ** 2).sum()),
        np.zeros(3),
        jac=lambda x: -2.0 * (p - x),
        bounds=list(zip(-h, h)),
        method="L-BFGS-B",
        options={"ftol": 1e-15, "gtol": 1e-12},
    )
    return math.sqrt(res.fun) - box.rounding_m


def _surface_samples(box: Box, per_edge: int = 120) -> np.ndarray:
    """Dense samples of the (unrounded) box's surface, in the world frame."""
    h = np.asarray(box.half_sizes_m)
    u = np.linspace(-1.0, 1.0, per_edge)
    A, B = np.meshgrid(u, u, indexing="ij")
    faces = []
    for axis in range(3):
        others = [k for k in range(3) if k != axis]
        for sign in (-1.0, 1.0):
            F = np.zeros((A.size, 3))
            F[:, axis] = sign * h[axis]
            F[:, others[0]] = A.reshape(-1) * h[others[0]]
            F[:, others[1]] = B.reshape(-1) * h[others[1]]
            faces.append(F)
    local = np.vstack(faces)
    c, s = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return local @ R.T + np.asarray(box.center)


@pytest.mark.parametrize("box", [WALL, TABLE_TOP, CUBE])
def test_box_distance_outside_equals_a_bounded_optimisation(box, rng):
    P = np.asarray(box.center) + rng.uniform(-1.5, 1.5, (40, 3))
    S, _ = box.signed_distance(P)
    outside = S > 0.0
    assert outside.sum() > 20
    for p, s in zip(P[outside], S[outside]):
        assert s == pytest.approx(_distance_by_optimisation(box, p), abs=1e-7)


@pytest.mark.parametrize("box", [WALL, TABLE_TOP])
def test_box_distance_against_brute_force_closest_surface_point(box, rng):
    """Off the rounded edges the rounded box is the box: S = the distance to a dense sampling
    of its surface (to the sampling's resolution); near an edge or corner S exceeds it by at
    most r (sqrt(3) - 1) (the edges are rounded inwards)."""
    samples = _surface_samples(box)
    spacing = 2.0 * max(box.half_sizes_m) / 119
    P = np.asarray(box.center) + rng.uniform(-1.2, 1.2, (60, 3))
    S, _ = box.signed_distance(P)
    brute = np.sqrt(((P[:, None, :] - samples[None]) ** 2).sum(axis=2)).min(axis=1)
    out = S > 0.0
    np.testing.assert_array_less(brute[out] - spacing, S[out] + 1e-12)
    np.testing.assert_array_less(S[out], brute[out] + (math.sqrt(3) - 1) * box.rounding_m + 1e-9)
    # inside the core: minus the distance to the nearest face plane, exactly
    local = rng.uniform(-1, 1, (100, 3)) * np.asarray(box.core_half_sizes_m)
    c, s = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
    inner = local @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]) + np.asarray(box.center)
    np.testing.assert_allclose(_local(box, inner), local, atol=1e-12)
    inside = np.ones(len(local), dtype=bool)
    to_face = (np.asarray(box.half_sizes_m) - np.abs(local[inside])).min(axis=1)
    np.testing.assert_allclose(box.signed_distance(inner[inside])[0], -to_face, atol=1e-12)


@pytest.mark.parametrize("box", [WALL, TABLE_TOP, CUBE])
def test_box_gradient_equals_finite_differences(box, rng):
    P = np.asarray(box.center) + rng.uniform(-1.0, 1.0, (200, 3)) * (np.asarray(box.half_sizes_m) + 0.3)
    S, grad = box.signed_distance(P)
    local = np.abs(_local(box, P)) - np.asarray(box.core_half_sizes_m)
    ordered = np.sort(local, axis=1)
    clear_of_ties = (S > -box.rounding_m + 1e-4) | (ordered[:, 2] - ordered[:, 1] > 1e-4)
    fd = fd_grad(lambda X: box.signed_distance(X)[0], P[clear_of_ties], h=1e-7)
    np.testing.assert_allclose(grad[clear_of_ties], fd, atol=2e-6)
    np.testing.assert_allclose(np.linalg.norm(grad, axis=1), 1.0, atol=1e-12)


def test_box_gradient_is_continuous_across_edges_and_corners():
    """C^1 outside the core: walking across a rounded edge and a corner, grad S turns smoothly."""
    box = Box((0.0, 0.0, 0.0), (1.0, 0.6, 0.4), yaw_rad=0.3)
    hx, hy, hz = box.half_sizes_m
    steps = np.linspace(-0.2, 0.2, 4001)
    for offset in ([0.0, hy + 0.02, hz + 0.02], [hx + 0.03, hy + 0.01, hz + 0.02]):
        local = np.column_stack(
            [steps + offset[0] - 0.1 * 0, np.full_like(steps, offset[1]), np.full_like(steps, offset[2])]
        )
        c, s = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
        world = local @ np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])
        grad = box.signed_distance(world)[1]
        jumps = np.linalg.norm(np.diff(grad, axis=0), axis=1)
        assert jumps.max() < 0.01  # 1e-4 m steps: a kink would jump by O(1)


def test_box_rounding_keeps_faces_and_is_documented_size():
    assert CUBE.rounding_m == BOX_ROUNDING_M
    board = Box((0, 0, 1), (0.8, 0.3, 0.02))
    assert board.rounding_m == pytest.approx(0.005)  # a quarter of the thickness
    assert board.signed_distance([[0.1, 0.05, 1.01 + 0.2]])[0][0] == pytest.approx(0.2)


def test_compiled_kernel_equals_numpy_with_boxes_spheres_and_cylinders(law, rng):
    """The C pair kernel's box branch + J^T g against ObstacleSet.perturbation (numpy)."""
    specs = [
        ObstacleSpec("box", (0.8, 0.6, 0.5), size=(0.6, 0.3, 1.0), yaw=0.4),
        ObstacleSpec("box", (1.5, 1.2, 0.8), size=(1.2, 0.8, 0.04), yaw=-2.0),
        ObstacleSpec("box", (0.4, 1.6, 0.1), size=(2.0, 0.1, 0.2)),
        ObstacleSpec("sphere", (0.5, 1.3, 0.7), 0.25),
        ObstacleSpec("cylinder", (2.25, 1.0, 0.1), 0.25, 0.2),
    ]
    avoidance = Avoidance(law, obstacle_set(specs, 0.6, 0.005, rho=3000.0))
    assert avoidance._kernel is not None and avoidance.obstacles.kernel_table is not None
    active = inside = 0
    for _ in range(150):
        q = np.array(
            [*rng.uniform([-0.5, -0.5, -3], [2.5, 2.5, 3]), 0, 0, *rng.uniform([-2, 0.5, 0], [2, 1.5, 2])]
        )
        points, jac = law.points_and_jacobians(q)
        reference = avoidance.obstacles.perturbation(points, jac, np.zeros(8))
        dk, ksum, clearance, lowest = avoidance._penalty_terms(q)
        np.testing.assert_allclose(dk, reference.dkappa_dq, rtol=1e-10, atol=1e-8)
        np.testing.assert_allclose(ksum, reference.kappa_sum, rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(
            clearance, avoidance.obstacles.clearance_values(points).min(axis=0), atol=1e-12
        )
        active += ksum > 0
        inside += lowest < 0
    assert active > 30 and inside > 3


def test_box_table_row_zone_footprint_and_marker():
    s = ObstacleSet([WALL], safety_zone_m=0.5, delta_m=0.005)
    row = s.kernel_table[0]
    assert row[col.KIND] == col.KIND_BOX
    np.testing.assert_allclose(
        row[[col.BOX_HALF_X, col.BOX_HALF_Y, col.CORE_HALF_HEIGHT]], [0.99, 0.05, 0.89]
    )
    np.testing.assert_allclose(row[[col.YAW_COS, col.YAW_SIN]], [math.cos(0.7), math.sin(0.7)])
    assert s.eps[0] == pytest.approx(0.5 - 0.06 - 0.005)  # characteristic radius: half the thinnest edge
    rect = WALL.floor_rectangle(0.3)
    assert rect == (1.0, -0.5, 1.0, 0.06, 0.7)
    assert TABLE_TOP.floor_rectangle(0.3) is None and TABLE_TOP.floor_footprint(0.3) is None
    assert WALL.floor_footprint(0.3).radius_m == pytest.approx(math.hypot(1.0, 0.06))
    assert Sphere((1, 2, 0.1), 0.2).floor_rectangle(0.3) == (1.0, 2.0, 0.2, 0.2, 0.0)
    marker = WALL.marker_geometry()
    assert marker.marker_type == "cube" and marker.scale == (2.0, 0.12, 1.8)
    np.testing.assert_allclose(marker.orientation_xyzw, (0, 0, math.sin(0.35), math.cos(0.35)))
    zone = WALL.zone_marker_geometry(0.5)
    np.testing.assert_allclose(zone.scale, (2.0 + 0.88, 0.12 + 0.88, 1.8 + 0.88))


def test_prefilter_encloses_the_box_zone(rng):
    """Every point in a box's zone passes the zone prefilter (its ellipsoid encloses the zone)."""
    s = ObstacleSet([WALL, TABLE_TOP, Cylinder((3, 3, 0.1), 0.25, 0.2)], 0.5, 0.005)
    P = rng.uniform([-1, -2, -0.5], [4, 3, 2.5], (20000, 3))
    in_zone = s.in_zone(P)
    flat = s._prefilter(0.0).candidates(P)
    passes = np.zeros(in_zone.size, dtype=bool)
    passes[flat] = True
    assert in_zone.sum() > 500
    assert np.all(passes[in_zone.reshape(-1)])


def test_box_checks_its_values():
    with pytest.raises(ValueError, match="Box.size.y must be > 0"):
        Box((0, 0, 0), (1, 0, 1))
    with pytest.raises(ValueError, match="Box.yaw_rad must be finite"):
        Box((0, 0, 0), (1, 1, 1), float("nan"))
