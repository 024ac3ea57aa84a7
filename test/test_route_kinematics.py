"""Routes of a differential drive (issue 16): it turns in place and backs up, the box stays
clear of the real geometry, boxes' rectangles are obstacles, per-obstacle zones, the arm's
approach between obstacles, and the cost of a search among thousands of obstacles."""

import math
import time

import numpy as np
import pytest

from mobmanip_planner.core.planning.route_geometry import Disc, Rect, box_clearance, segment_points
from mobmanip_planner.core.planning.route_ompl import MIN_STEP_M
from mobmanip_planner.core.planning.route_search import (
    APPROACH_CLEARANCE_M,
    APPROACH_M,
    ArmObstacle,
    Footprint,
    RouteRequest,
    plan_route,
    request_for,
)
from mobmanip_planner.core.planning.settings import RouteSettings

BOX = Footprint((-0.18, 0.38), (-0.2, 0.2), 0.3, 0.585, (0.3, 2.2))
MARGIN = RouteSettings().footprint_margin_m


def _request(floor, goal, pose=(0.0, 0.0, 0.0), zone_m=0.25, arm=(), zones=None) -> RouteRequest:
    ee = (pose[0] + BOX.reach_m * math.cos(pose[2]), pose[1] + BOX.reach_m * math.sin(pose[2]), 0.6)
    zones = tuple(item.radius_m + zone_m for item in floor) if zones is None else tuple(zones)
    return RouteRequest(pose, ee, goal, tuple(floor), zones, tuple(arm), BOX, RouteSettings())


def _assert_box_clear(route, floor):
    """Every pose keeps the required margin from the real geometry (within the motion check's
    step, ``route_ompl``), so the box never touches an obstacle."""
    hard = np.array([item.radius_m for item in floor])
    for pose in route.platform_path:
        assert box_clearance(BOX, pose, floor, hard + MARGIN) > -MIN_STEP_M - 1e-9, pose
        assert box_clearance(BOX, pose, floor, hard) > MARGIN - MIN_STEP_M - 1e-9, pose


def _turned_in_place_rad(route) -> float:
    """The largest heading change over a stretch where the axle moves less than 3 cm."""
    path = route.platform_path
    best = 0.0
    for i in range(len(path)):
        for j in range(i + 1, len(path)):
            if np.hypot(*(path[j, :2] - path[i, :2])) > 0.03:
                break
            best = max(best, abs(math.remainder(path[j, 2] - path[i, 2], 2 * math.pi)))
    return best


def test_a_turn_in_place_keeps_the_box_clear_of_a_wall_0_55_m_ahead_with_the_goal_behind():
    wall = [Disc(0.65, y, 0.1) for y in np.arange(-2.0, 2.01, 0.2)]  # surface 0.55 m ahead
    floor = wall
    route = plan_route(_request(floor, (-2.5, 0.3, 0.8)))
    assert route.kind == "route", route.reason
    _assert_box_clear(route, floor)
    assert _turned_in_place_rad(route) > 1.5  # it spins round rather than drive a loop
    assert set(np.unique(route.directions)) <= {-1, 0, 1} and 0 in route.directions


def test_a_reversal_backs_out_of_a_dead_end_too_narrow_to_turn_in():
    # a corridor 0.75 m wide (the box turning in place needs 0.86 m), closed 0.2 m ahead of the box
    walls = [
        Rect(0.0, 0.425, 2.0, 0.05, 0.0),
        Rect(0.0, -0.425, 2.0, 0.05, 0.0),
        Rect(0.63, 0.0, 0.05, 0.5, 0.0),
    ]
    route = plan_route(_request(walls, (-3.5, 1.2, 0.8), pose=(0.0, 0.0, 0.0), zone_m=0.15))
    assert route.kind == "route", route.reason
    _assert_box_clear(route, walls)
    assert np.any(route.directions == -1)
    # backing up, the end-effector trails the platform: it stays at platform + reach * heading
    backing = np.nonzero(route.directions == -1)[0]
    path, ee = route.platform_path, route.end_effector_path
    k = backing[len(backing) // 2]
    lead = path[k, :2] + BOX.reach_m * np.array([math.cos(path[k, 2]), math.sin(path[k, 2])])
    np.testing.assert_allclose(ee[k, :2], lead, atol=1e-9)


def test_a_doorway_in_a_wall_of_boxes_is_passed_with_the_box_clear_of_the_rectangles():
    walls = [Rect(1.5, -4.5, 0.05, 4.05, 0.3), Rect(1.5, 4.5, 0.05, 4.05, -0.3)]
    walls = [Rect(1.5, -2.0, 0.05, 1.55, 0.0), Rect(1.5, 2.0, 0.05, 1.55, 0.0)]  # a 0.9 m doorway
    route = plan_route(_request(walls, (3.2, 0.4, 0.8), zone_m=0.2))
    assert route.kind == "route", route.reason
    _assert_box_clear(route, walls)
    crossing = np.nonzero(np.diff(np.sign(route.platform_path[:, 0] - 1.5)))[0]
    assert len(crossing) and np.all(np.abs(route.platform_path[crossing, 1]) < 0.45)


def test_request_for_takes_one_zone_per_obstacle_and_a_box_rectangle():
    from mobmanip_planner.core.obstacles.shapes import Cylinder, Sphere

    box_mod = pytest.importorskip("mobmanip_planner.core.obstacles.box")
    obstacles = [
        Cylinder(center=(1.0, 0.0, 0.1), radius_m=0.25, height_m=0.2),
        Sphere(center=(2.0, 1.0, 1.0), radius_m=0.2),
        box_mod.Box(center=(3.0, -1.0, 0.4), size=(1.2, 0.1, 0.8), yaw_rad=0.5),
    ]
    q = np.zeros(8)
    req = request_for(
        BOX, q, (0.585, 0.0, 0.6), (4.0, 0.0, 1.0), obstacles, [0.5, 0.35, 0.3], RouteSettings()
    )
    assert isinstance(req.floor[0], Disc) and req.floor_zone_m[0] == 0.5
    assert req.arm[0].zone_radius_m == 0.35 and req.arm[0].radius_m == 0.2
    rect = req.floor[2]
    assert (
        isinstance(rect, Rect) and rect.half_x_m == pytest.approx(0.6) and rect.yaw_rad == pytest.approx(0.5)
    )
    assert req.floor_zone_m[2] == pytest.approx(0.3 - 0.05)  # the zone's thickness beyond the surface
    with pytest.raises(ValueError, match="3 obstacles"):
        request_for(BOX, q, (0.585, 0, 0.6), (4.0, 0.0, 1.0), obstacles, [0.5, 0.5], RouteSettings())


def test_each_obstacle_keeps_its_own_safety_zone():
    floor = [Disc(1.5, 0.3, 0.2), Disc(3.0, -0.3, 0.2)]
    zones = np.array([0.9, 0.35])  # the planner shrinks the zones near the goal: one per obstacle
    route = plan_route(_request(floor, (4.5, 0.0, 0.8), zones=zones))
    assert route.kind == "route"
    # the search level (share of each zone beyond the required clearance) that gave the route:
    # each obstacle keeps its own share, the one with the larger zone farther
    hard = np.array([0.2, 0.2])
    level = (route.margin_m - MARGIN) / np.min(zones - hard - MARGIN)
    assert 0.0 <= level <= 1.0
    kept = hard + MARGIN + level * (zones - hard - MARGIN)
    for item, radius in zip(floor, kept):
        nearest = min(box_clearance(BOX, pose, [item], [radius]) for pose in route.platform_path)
        assert nearest > -MIN_STEP_M
    assert kept[0] - hard[0] > route.margin_m + 0.2


def _between_spheres():
    # the goal at arm height between two spheres of radius 0.2 m, 0.5 m apart surface to surface
    spheres = [ArmObstacle((3.0, y, 1.0), 0.5, 0.2) for y in (0.45, -0.45)]
    columns = [Disc(3.0, y, 0.2, (0.8, 1.2)) for y in (0.45, -0.45)]
    return spheres, columns


def test_a_goal_between_two_spheres_gets_an_approach_clear_of_their_surfaces():
    spheres, columns = _between_spheres()
    goal = (3.0, 0.0, 1.0)
    route = plan_route(_request(columns, goal, arm=spheres, zones=(0.5, 0.5)))
    assert route.kind == "route", route.reason
    _assert_box_clear(route, columns)
    final = route.platform_path[-1]
    np.testing.assert_allclose(
        final[:2] + BOX.reach_m * np.array([math.cos(final[2]), math.sin(final[2])]), goal[:2]
    )
    assert abs(math.sin(final[2])) < 0.3  # it comes in between them, not across one
    # the arm's approach: the last APPROACH_M of the end-effector path is straight and clears the
    # spheres' surfaces by the stated clearance, though it lies inside their safety zones
    ee = route.end_effector_path
    travelled = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(ee, axis=0), axis=1))])
    approach = ee[travelled >= travelled[-1] - APPROACH_M + 1e-9]
    assert len(approach) >= 3
    points = segment_points(approach[0], goal)
    for sphere in spheres:
        assert np.min(sphere.surface_distance(points)) >= APPROACH_CLEARANCE_M
        assert np.min(sphere.surface_distance(ee)) >= APPROACH_CLEARANCE_M - 1e-9
        assert sphere.surface_distance(np.array([goal]))[0] < sphere.thickness_m  # inside the zone


def test_a_goal_closer_than_the_approach_clearance_to_a_surface_gets_no_route_and_the_reason():
    spheres, columns = _between_spheres()
    goal = (3.0, 0.2, 1.0)  # 0.05 m from the upper sphere's surface
    route = plan_route(_request(columns, goal, arm=spheres, zones=(0.5, 0.5)))
    assert route.kind == "none" and "closer than the approach clearance" in route.reason


def _scattered(count, seed=0):
    rng = np.random.default_rng(seed)
    side = max(math.sqrt(count / 0.5), 8.0)
    xy = rng.uniform(-side / 2, side / 2, (count, 2))
    start, goal = np.array([-3.0, 0.0]), np.array([3.0, 0.0])
    keep = (np.linalg.norm(xy - start, axis=1) > 1.0) & (np.linalg.norm(xy - goal, axis=1) > 1.2)
    return [Disc(float(x), float(y), 0.08) for x, y in xy[keep]]


def test_a_search_among_5000_obstacles_costs_about_what_one_among_100_does():
    def timed(floor):
        req = _request(floor, (3.0, 0.0, 0.8), pose=(-3.0, 0.0, 0.0), zone_m=0.15)
        plan_route(req)  # the static scene's index is built once per scene (cached)
        started = time.perf_counter()
        route = plan_route(req)
        return time.perf_counter() - started, route

    few_s, few = timed(_scattered(100))
    many_s, many = timed(_scattered(5000))
    assert many.kind in ("route", "direct") and few.kind in ("route", "direct")
    if many.kind == "route":
        _assert_box_clear(many, _scattered(5000))
    assert many_s < 1.0 and many_s < 10 * few_s + 0.2
