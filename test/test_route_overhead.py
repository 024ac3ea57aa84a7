"""The overhead rule (a table top keeps only the arm's column out), the route's clearances and
zones along the route, the scene-scaled budget and the direct test's share of the zones."""

import math

import numpy as np
import pytest

from mobmanip_planner.core.obstacles.box import Box
from mobmanip_planner.core.planning.route_geometry import (
    Disc,
    box_clearance,
    column_footprint,
    platform_clearance,
)
from mobmanip_planner.core.planning.route_search import (
    Footprint,
    Route,
    RouteRequest,
    budget_scale,
    direct_is_free,
    final_poses,
    plan_route,
    request_for,
    route_clearances,
    route_zone_m,
)
from mobmanip_planner.core.planning.settings import RouteSettings

BOX = Footprint((-0.18, 0.38), (-0.2, 0.2), 0.3, 0.585, (0.3, 2.2), (0.2, 0.0))
NO_COLUMN = Footprint((-0.18, 0.38), (-0.2, 0.2), 0.3, 0.585, (0.3, 2.2))
Q0 = np.zeros(3)


def _table(edge_x=2.0, width=1.2, depth=0.8, height=0.75):
    """A table top 0.04 m thick (front edge at x = edge_x) on four legs 5 cm in from its corners."""
    top = Box((edge_x + depth / 2, 0.0, height - 0.02), (depth, width, 0.04))
    legs = [
        Box((edge_x + x, y, (height - 0.04) / 2), (0.05, 0.05, height - 0.04))
        for x in (0.05, depth - 0.05)
        for y in (-(width / 2 - 0.05), width / 2 - 0.05)
    ]
    return [top, *legs]


def _request(footprint, goal, obstacles, zone=0.5):
    ee = (footprint.reach_m, 0.0, 0.6)
    return request_for(footprint, Q0, ee, goal, obstacles, zone, RouteSettings())


def test_a_table_top_keeps_only_the_column_out_and_a_goal_well_in_from_its_edge_is_reached():
    goal = (2.2, 0.1, 0.95)  # 0.2 m in from the edge (more than ~0.1 m: refused before), 0.2 m above
    req = _request(BOX, goal, _table())
    assert req.floor[0].overhead and not any(item.overhead for item in req.floor[1:])
    finals = final_poses(req, np.array([item.radius_m for item in req.floor]) + 0.1)
    assert finals
    top = req.floor[:1]
    column = column_footprint(BOX)
    for pose in finals[:5]:
        # the box passes under the top, the column keeps the margin from its edge
        assert box_clearance(BOX, pose, top, [0.0]) < 0.0
        assert box_clearance(column, pose, top, [0.0]) >= 0.1 - 1e-9
        assert platform_clearance(BOX, pose, req.floor, [0.1] * len(req.floor)) >= -1e-9
    route = plan_route(req)
    assert route.kind == "route", route.reason
    # without knowing where the column stands the top keeps the whole box out: no final pose
    old = _request(NO_COLUMN, goal, _table())
    assert not final_poses(old, np.array([item.radius_m for item in old.floor]) + 0.1)


def test_an_item_right_above_the_goal_keeps_the_whole_box_out():
    board = Box((2.2, 0.0, 1.2), (0.4, 1.0, 0.03))  # a shelf board above the goal
    beside = Box((2.2, 1.5, 1.2), (0.4, 1.0, 0.03))  # the same, beside it
    req = _request(BOX, (2.1, 0.0, 0.9), [board, beside])
    assert [item.overhead for item in req.floor] == [False, True]


def test_route_clearances_are_the_least_distances_along_the_route_and_zones_shrink_to_them():
    floor = (Disc(1.5, 0.7, 0.1), Disc(1.5, -0.9, 0.1), Disc(30.0, 0.0, 0.1))
    req = RouteRequest((0.0, 0.0, 0.0), (0.585, 0, 0.6), (3, 0, 0.8), floor, (0.5,) * 3, (), BOX)
    path = np.column_stack([np.linspace(0.0, 3.0, 61), np.zeros(61), np.zeros(61)])
    clearance = route_clearances(req, path)
    assert clearance[0] == pytest.approx(0.7 - 0.2 - 0.1)
    assert clearance[1] == pytest.approx(0.9 - 0.2 - 0.1)
    assert clearance[2] == math.inf  # far from the route: not measured
    route = Route("route", platform_path=path, clearance_m=clearance)
    size = np.array([0.1, 0.1, 0.1])
    zones = route_zone_m(route, size, np.full(3, 0.5))
    # thickness min(0.4, c - 0.05), never below 0.05, never grown
    assert zones == pytest.approx([0.1 + 0.35, 0.1 + 0.4, 0.5])
    assert route_zone_m(Route("direct"), size, np.full(3, 0.5)) == pytest.approx([0.5] * 3)


def test_the_budget_grows_with_the_items_near_the_way_only():
    req = lambda floor: RouteRequest(  # noqa: E731
        (0.0, 0.0, 0.0), (0.585, 0, 0.6), (4, 0, 0.8), tuple(floor), (0.3,) * len(floor), (), BOX
    )
    assert budget_scale(req([Disc(2.0, 1.0, 0.1)])) == 1.0
    wall = [Disc(x, y, 0.1) for x in np.arange(0.0, 4.0, 0.3) for y in (-0.7, 0.7)]
    assert budget_scale(req(wall)) == pytest.approx(len(wall) / 10)
    far = [Disc(x, 20.0, 0.1) for x in np.arange(0.0, 40.0, 0.3)]
    assert budget_scale(req(far)) == 1.0


def test_the_direct_motion_keeps_half_the_zone_not_only_the_footprint_margin():
    # a cylinder 0.2 m beside the straight way's box: clear by the margin, deep in its zone
    floor = (Disc(1.5, 0.2 + 0.2 + 0.15, 0.15),)
    req = RouteRequest((0.0, 0.0, 0.0), (0.585, 0, 0.6), (3.0, 0, 0.8), floor, (0.6,), (), BOX)
    assert not direct_is_free(req)
    far = (Disc(1.5, 1.5, 0.15),)
    assert direct_is_free(RouteRequest((0.0, 0.0, 0.0), (0.585, 0, 0.6), (3.0, 0, 0.8), far, (0.6,), (), BOX))
