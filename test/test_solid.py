"""What every shape knows of itself: safety zone (Sec. 4, eps of (22)), containment, floor footprint,
axis, markers and the zone's bounding ellipsoid."""

from __future__ import annotations

import numpy as np
import pytest
from obstacle_helpers import RNG_SEED, vase

from mobmanip_planner.core.obstacles.shapes import Cylinder, Sphere
from mobmanip_planner.core.obstacles.solid import FloorFootprint, MarkerGeometry

SPHERE = Sphere((0.5, 1.3, 0.7), 0.25)
CYLINDER = Cylinder((0.7, 0.4, 0.1), 0.25, 0.2)


def test_zone_threshold_is_the_eps_of_22():
    assert SPHERE.zone_thickness(0.5) == pytest.approx(0.25)
    assert SPHERE.zone_threshold(0.5, 0.005) == pytest.approx(0.245)
    assert vase().zone_threshold(0.5, 0.005) == pytest.approx(0.245)
    with pytest.raises(ValueError, match="must exceed the characteristic radius"):
        SPHERE.zone_thickness(0.2)
    with pytest.raises(ValueError, match="eps .* must be > 0"):
        SPHERE.zone_threshold(0.3, 0.06)
    with pytest.raises(ValueError, match="delta_m must be >= 0, got -0.01"):
        SPHERE.zone_threshold(0.5, -0.01)


def test_contains_is_a_negative_distance_with_margin():
    assert SPHERE.contains((0.5, 1.3, 0.7)) and SPHERE.contains((0.5, 1.3, 0.94))
    assert not SPHERE.contains((0.5, 1.3, 0.96)) and SPHERE.contains((0.5, 1.3, 0.96), margin_m=0.02)
    assert not SPHERE.contains((0.5, 1.3, 0.95))  # on the surface: outside (strict)
    assert CYLINDER.contains([0.7, 0.4, 0.199]) and not CYLINDER.contains([0.7, 0.4, 0.201])
    assert CYLINDER.contains([0.7, 0.4, 0.204], margin_m=0.005)  # inside the delta-enlarged cylinder


def test_floor_footprint_is_the_widest_disc_of_obstacles_below_the_platform_top():
    assert CYLINDER.floor_footprint(0.3) == FloorFootprint(0.7, 0.4, 0.25)
    assert SPHERE.floor_footprint(0.3) is None  # its bottom is at 0.45 m
    assert SPHERE.floor_footprint(0.45) == (0.5, 1.3, 0.25)
    assert vase().floor_footprint(0.0) == (1.5, 0.5, 0.25)
    assert Cylinder((0, 0, 1.0), 0.2, 0.4).floor_footprint(0.79) is None


def test_axis_segment_of_each_shape():
    assert SPHERE.axis_segment() == ((0.5, 1.3), 0.7, 0.7, 0.25)
    assert CYLINDER.axis_segment() == ((0.7, 0.4), 0.0, 0.2, 0.25)


@pytest.mark.parametrize("shape, tightness", [(SPHERE, 0.95), (CYLINDER, 0.95), (vase(), 0.8)])
def test_bounding_sphere_encloses_the_obstacle_and_touches_it(shape, tightness):
    rng = np.random.default_rng(RNG_SEED)
    P = np.array(shape.reference_point) + rng.uniform(-0.6, 0.6, (20000, 3))
    inside = shape.signed_distance(P)[0] <= 0.0
    distance = np.linalg.norm(P - shape.reference_point, axis=1)
    assert np.all(distance[inside] <= shape.bounding_radius_m)
    assert distance[inside].max() > tightness * shape.bounding_radius_m  # the vase is widest off its ends
    assert SPHERE.bounding_radius_m == 0.25 and CYLINDER.bounding_radius_m == pytest.approx(
        np.hypot(0.25, 0.1)
    )


def test_marker_geometries_follow_msg_docs_markers():
    assert SPHERE.marker_geometry() == MarkerGeometry("sphere", (0.5, 1.3, 0.7), (0.5, 0.5, 0.5))
    assert SPHERE.zone_marker_geometry(0.5) == MarkerGeometry("sphere", (0.5, 1.3, 0.7), (1.0, 1.0, 1.0))
    assert CYLINDER.marker_geometry() == MarkerGeometry("cylinder", (0.7, 0.4, 0.1), (0.5, 0.5, 0.2))
    # the zone is (zone - r) taller at each end: 0.2 + 2 * 0.25
    zone = CYLINDER.zone_marker_geometry(0.5)
    assert zone.marker_type == "cylinder" and zone.position == (0.7, 0.4, 0.1)
    assert zone.scale == pytest.approx((1.0, 1.0, 0.7))
    assert vase().zone_marker_geometry(0.5).position == pytest.approx((1.5, 0.5, 0.35))


@pytest.mark.parametrize("shape", [SPHERE, CYLINDER, vase()])
def test_zone_ellipsoid_encloses_the_zone(shape):
    """Every point with S <= thickness lies in the ellipsoid of zone_semi_axes_m (the prefilter of (21))."""
    rng = np.random.default_rng(RNG_SEED)
    thickness = 0.25
    P = np.array(shape.reference_point) + rng.uniform(-0.8, 0.8, (20000, 3))
    in_zone = shape.signed_distance(P)[0] <= thickness
    assert in_zone.sum() > 1000
    horizontal, vertical = shape.zone_semi_axes_m(thickness)
    d = (P - shape.reference_point) / np.array([horizontal, horizontal, vertical])
    assert np.all(np.einsum("ij,ij->i", d, d)[in_zone] <= 1.0)
