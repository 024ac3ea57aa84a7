"""Solid of revolution: S(P) (19) against a cylinder and a dense independent reference."""

from __future__ import annotations

import numpy as np
import pytest
from obstacle_helpers import RNG_SEED, vase
from scipy.interpolate import PchipInterpolator

from mobmanip_planner.core.obstacles.obstacle_set import ObstacleSet
from mobmanip_planner.core.obstacles.revolution import RevolutionSolid
from mobmanip_planner.core.obstacles.shapes import Cylinder


def test_a_constant_profile_is_the_cylinder():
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
    os_r, os_c = ObstacleSet([rev]), ObstacleSet([cyl])
    np.testing.assert_allclose(os_r.eps, os_c.eps)
    np.testing.assert_allclose(os_r.clearance_values(P), os_c.clearance_values(P), atol=1e-12)
    assert rev.axis_segment() == cyl.axis_segment()
    assert rev.floor_footprint(0.3) == cyl.floor_footprint(0.3)


def test_nonconvex_distance_matches_a_much_denser_boundary():
    rng = np.random.default_rng(RNG_SEED)
    v = vase()
    prof = np.array(v.profile)
    H = v.height_m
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
    inside = (
        (d[:, 2] > 0)
        & (d[:, 2] < H)
        & (q[:, 0] < PchipInterpolator(prof[:, 0], prof[:, 1])(np.clip(d[:, 2], 0, H)))
    )
    np.testing.assert_allclose(np.abs(S), ref, atol=2e-4)
    far = ref > 1e-3
    assert np.all((S[far] < 0) == inside[far])
    # points in the waist's concavity are outside although within the max radius
    Pw = np.array([[v.base[0] + 0.18, v.base[1], v.base[2] + 0.4]])
    assert v.signed_distance(Pw)[0][0] > 0.05
    assert not v.contains(Pw[0]) and v.contains(Pw[0], margin_m=0.1)
    np.testing.assert_allclose(v.radius_at([0.0, 0.4, 0.7, 0.8]), [0.15, 0.1, 0.05, np.nan])


def test_gradient_on_the_surface_and_on_the_axis_is_a_unit_vector():
    v = vase()
    h = 0.3
    r = float(v.radius_at(h))
    S, g = v.signed_distance(
        np.array([[v.base[0] + r, v.base[1], v.base[2] + h], [v.base[0], v.base[1], v.base[2] + 0.35]])
    )
    assert abs(S[0]) < 1e-4
    np.testing.assert_allclose(np.linalg.norm(g, axis=1), 1.0, atol=1e-9)
    assert g[0, 0] > 0.5  # outward
    assert S[1] < 0  # axis point inside


def test_widest_radius_and_axis_of_the_vase():
    v = vase()
    assert v.characteristic_radius_m == 0.25
    assert v.reference_point == pytest.approx((1.5, 0.5, 0.35))
    assert v.axis_segment() == ((1.5, 0.5), 0.0, 0.7, 0.25)
    geometry = v.marker_geometry()
    assert geometry.marker_type == "triangle_list" and geometry.position == (1.5, 0.5, 0.0)
    assert geometry.profile == v.profile


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: RevolutionSolid((0, 0, 0), [(0, 0.1)]), r"shape \(N >= 2, 2\)"),
        (lambda: RevolutionSolid((0, 0, 0), [(0.1, 0.1), (0.2, 0.1)]), "start at h = 0, got h_0 = 0.1"),
        (lambda: RevolutionSolid((0, 0, 0), [(0, 0.1), (0.2, 0.1), (0.2, 0.3)]), "strictly increasing"),
        (lambda: RevolutionSolid((0, 0, 0), [(0, 0.1), (0.2, -0.1)]), r"r\[1\]=-0.1"),
        (lambda: RevolutionSolid((0, 0, 0), [(0, 0.0), (0.2, 0.0)]), "radius > 0"),
        (lambda: RevolutionSolid((0, 0, 0), [(0, 0.1), (np.inf, 0.1)]), "finite"),
        (lambda: RevolutionSolid((0, 0, 0), [(0, 0.1), (0.2, 0.1)], n_samples=1), "n_samples"),
    ],
)
def test_bad_profiles_are_rejected(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_equal_solids_hash_equal():
    assert hash(vase()) == hash(vase()) and vase() == vase()
