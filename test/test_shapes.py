"""Signed distance S(P) (19) of spheres and cylinders: analytic values, brute force, finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from obstacle_helpers import RNG_SEED, fd_grad

from mobmanip_planner.core.obstacles.shapes import (
    Box,
    SHAPE_TYPES,
    Cylinder,
    RevolutionSolid,
    Sphere,
    rounded_cylinder_distance,
    shape_from_spec,
)
from mobmanip_planner.core.io.scenario import ObstacleSpec


def test_sphere_distance_19_is_the_distance_to_the_centre_minus_the_radius():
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
def test_cylinder_distance_19_in_every_region(offset, expected):
    c = Cylinder((1.0, 2.0, 0.1), 0.25, 0.2)
    P = np.array([c.center]) + np.array(offset)
    S, g = c.signed_distance(P)
    assert S[0] == pytest.approx(expected, abs=1e-12)
    assert np.linalg.norm(g[0]) == pytest.approx(1.0)


def test_cylinder_distance_matches_a_dense_sampling_of_its_surface():
    rng = np.random.default_rng(RNG_SEED)
    c = Cylinder((0.0, 0.0, 0.0), 0.3, 0.4)
    th = np.linspace(0, 2 * np.pi, 181)[:-1]
    zz = np.linspace(-0.2, 0.2, 81)
    rr = np.linspace(0.0, 0.3, 61)
    side = np.stack(np.meshgrid(th, zz), -1).reshape(-1, 2)
    side = np.column_stack([0.3 * np.cos(side[:, 0]), 0.3 * np.sin(side[:, 0]), side[:, 1]])
    cap = np.stack(np.meshgrid(th, rr), -1).reshape(-1, 2)
    cap = np.column_stack([cap[:, 1] * np.cos(cap[:, 0]), cap[:, 1] * np.sin(cap[:, 0])])
    surf = np.vstack(
        [
            side,
            np.column_stack([cap, np.full(len(cap), 0.2)]),
            np.column_stack([cap, np.full(len(cap), -0.2)]),
        ]
    )
    P = rng.uniform(-0.6, 0.6, (60, 3))
    S, _ = c.signed_distance(P)
    d = np.sqrt(((P[:, None, :] - surf[None]) ** 2).sum(-1)).min(1)
    inside = (np.hypot(P[:, 0], P[:, 1]) < 0.3) & (np.abs(P[:, 2]) < 0.2)
    np.testing.assert_allclose(np.abs(S), d, atol=6e-3)  # sampling resolution
    assert np.all((S < 0) == inside)


@pytest.mark.parametrize("ob", [Sphere((0.2, 0.1, 0.5), 0.25), Cylinder((0.0, 0.0, 0.1), 0.25, 0.2)])
def test_distance_gradient_matches_finite_differences(ob):
    rng = np.random.default_rng(RNG_SEED)
    P = np.array(ob.reference_point) + rng.uniform(-0.7, 0.7, (300, 3))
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


def test_rounded_cylinder_distance_broadcasts_over_points_and_obstacles():
    """One (L, J) call equals J single-obstacle calls; a rounded core is the 'capsule' distance."""
    rng = np.random.default_rng(RNG_SEED)
    P = rng.uniform(-1, 1, (7, 3))
    a, b, r = np.array([0.0, 0.3, 0.0]), np.array([0.0, 0.1, 0.2]), np.array([0.25, 0.0, 0.05])
    S, g = rounded_cylinder_distance(*P.T[:, :, None], a, b, r)
    assert S.shape == (7, 3) and g.shape == (7, 3, 3)
    for j in range(3):
        Sj, gj = rounded_cylinder_distance(*P.T, a[j], b[j], r[j])
        np.testing.assert_allclose(S[:, j], Sj, atol=0)
        np.testing.assert_allclose(g[:, j], gj, atol=0)
    # a = 0, b = 0.2, r = 0.05: distance to the vertical segment |z| <= 0.2, minus 0.05
    z = np.clip(P[:, 2], -0.2, 0.2)
    capsule = np.linalg.norm(P - np.column_stack([np.zeros(7), np.zeros(7), z]), axis=1) - 0.05
    np.testing.assert_allclose(S[:, 2], capsule, atol=1e-14)
    assert rounded_cylinder_distance(*P.T, 0.3, 0.1, 0.0, with_gradient=False)[1] is None


def test_on_the_axis_the_gradient_is_a_unit_vector():
    S, g = Cylinder((0, 0, 0), 0.25, 0.2).signed_distance([[0.0, 0.0, 0.5], [0.0, 0.0, -0.05]])
    np.testing.assert_allclose(S, [0.4, -0.05])
    np.testing.assert_allclose(g, [[0, 0, 1], [0, 0, -1]])


def test_shape_types_map_the_scenario_type_to_its_class():
    assert SHAPE_TYPES == {"sphere": Sphere, "cylinder": Cylinder, "box": Box, "revolution": RevolutionSolid}
    assert shape_from_spec(ObstacleSpec("sphere", (1, 2, 3), 0.25)) == Sphere((1, 2, 3), 0.25)
    assert shape_from_spec(ObstacleSpec("cylinder", (1, 2, 0.1), 0.25, 0.2)) == Cylinder(
        (1, 2, 0.1), 0.25, 0.2
    )
    profile = ((0.0, 0.2), (0.5, 0.1))
    assert shape_from_spec(ObstacleSpec("revolution", (1, 2, 0), profile=profile)) == RevolutionSolid(
        (1, 2, 0), profile
    )
    with pytest.raises(ValueError, match="unknown obstacle type 'cube'"):
        shape_from_spec(ObstacleSpec("cube", (0, 0, 0), 0.2))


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
    ],
)
def test_bad_shape_values_are_rejected_with_their_name(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_shapes_are_frozen_and_hashable():
    s = Sphere([0, 0, 0.5], 0.25)
    assert s.center == (0.0, 0.0, 0.5)
    with pytest.raises(Exception):
        s.radius_m = 1.0  # type: ignore[misc]
    assert hash(Cylinder((0, 0, 0.1), 0.25, 0.2)) == hash(Cylinder((0, 0, 0.1), 0.25, 0.2))
