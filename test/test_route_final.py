"""Final poses, the arm approach and the zones along a route (core/planning/route_final.py)."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from mobmanip_planner.core.planning.route_final import route_zone_m, sample_straight, segment_clearance


def test_the_zones_along_a_route_keep_what_the_route_keeps_never_more():
    route = SimpleNamespace(kind="route", clearance_m=np.array([0.10, 0.60, 0.02]))
    size, zone = np.array([0.1, 0.1, 0.1]), np.array([0.5, 0.5, 0.5])
    # thickness 0.4 each: max(min(0.4, c - 0.05), 0.05)
    np.testing.assert_allclose(route_zone_m(route, size, zone), [0.1 + 0.05, 0.5, 0.1 + 0.05])
    assert route_zone_m(SimpleNamespace(kind="direct", clearance_m=np.zeros(0)), size, zone) is zone


def test_a_segment_clearance_is_the_distance_to_the_ball_surface():
    assert segment_clearance((0, 0, 0), (2, 0, 0), (1, 1, 0), 0.25) == pytest.approx(0.75)
    assert segment_clearance((0, 0, 0), (2, 0, 0), (3, 0, 0), 0.5) == pytest.approx(0.5)  # beyond b
    assert segment_clearance((0, 0, 0), (2, 0, 0), (1, 0.1, 0), 0.25) < 0  # through it


def test_a_straight_drive_turns_in_place_drives_then_turns_to_the_final_heading():
    poses = sample_straight((0.0, 0.0, 0.0), (0.0, 1.0, math.pi))
    np.testing.assert_allclose(poses[0], [0, 0, 0])
    np.testing.assert_allclose(poses[-1], [0, 1, math.pi], atol=1e-12)
    moving = np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1) > 0
    assert np.allclose(poses[1:][moving, 2], math.pi / 2)  # drives along the line, facing it
