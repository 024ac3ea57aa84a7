"""Route search: the box footprint, the direct-motion test, routes that keep the footprint clear."""

import math

import numpy as np
import pytest

from mobmanip_planner.core.planning.route_search import (
    Disc,
    Footprint,
    RouteRequest,
    box_clearance,
    direct_is_free,
    end_effector_path,
    final_poses,
    plan_route,
    request_for,
    sample_straight,
    segment_clearance,
)
from mobmanip_planner.core.planning.route_ompl import MIN_STEP_M
from mobmanip_planner.core.planning.settings import RouteSettings

BOX = Footprint(
    box_x_m=(-0.18, 0.38), box_y_m=(-0.2, 0.2), platform_top_m=0.3, reach_m=0.585, end_effector_z_m=(0.3, 2.2)
)


def request(floor=(), zones=None, arm=(), pose=(0.0, 0.0, 0.0), goal=(3.0, 0.0, 1.0), **settings):
    zones = tuple(d.radius_m + 0.25 for d in floor) if zones is None else zones
    ee = (pose[0] + BOX.reach_m * math.cos(pose[2]), pose[1] + BOX.reach_m * math.sin(pose[2]), 0.6)
    return RouteRequest(
        platform_pose=pose,
        end_effector=ee,
        goal=goal,
        floor=tuple(floor),
        floor_zone_m=zones,
        arm=tuple(arm),
        footprint=BOX,
        settings=RouteSettings(**settings),
    )


def test_box_clearance_is_the_exact_distance_from_the_box_to_a_disc():
    disc = (Disc(1.0, 0.0, 0.1),)
    # heading 0: the box's front face is at x = 0.38
    assert box_clearance(BOX, (0.0, 0.0, 0.0), disc, np.array([0.1])) == pytest.approx(1.0 - 0.38 - 0.1)
    # turned by 90 degrees the side faces it: y half-width 0.2
    assert box_clearance(BOX, (0.0, 0.0, math.pi / 2), disc, np.array([0.1])) == pytest.approx(
        1.0 - 0.2 - 0.1
    )
    # corner: box corner (0.38, 0.2) to a disc centred at (1, 1)
    corner = (Disc(1.0, 1.0, 0.0),)
    assert box_clearance(BOX, (0.0, 0.0, 0.0), corner, np.array([0.0])) == pytest.approx(
        math.hypot(0.62, 0.8)
    )
    # inside: negative
    assert box_clearance(BOX, (0.0, 0.0, 0.0), (Disc(0.1, 0.0, 0.05),), np.array([0.05])) < 0


def test_a_box_is_not_a_disc_it_passes_a_gap_narrower_than_its_length():
    # two discs 0.6 m apart (surface to surface): the box (0.40 wide, 0.56 long) passes only sideways-on
    gap = (Disc(1.5, 0.55, 0.25), Disc(1.5, -0.55, 0.25))
    facing = box_clearance(BOX, (1.5, 0.0, 0.0), gap, np.array([0.25, 0.25]))
    across = box_clearance(BOX, (1.5, 0.0, math.pi / 2), gap, np.array([0.25, 0.25]))
    assert facing > 0.0 and across < 0.0


def test_segment_clearance():
    assert segment_clearance((0, 0, 0), (2, 0, 0), (1, 1, 0), 0.5) == pytest.approx(0.5)
    assert segment_clearance((0, 0, 0), (2, 0, 0), (3, 0, 0), 0.5) == pytest.approx(0.5)
    assert segment_clearance((0, 0, 0), (2, 0, 0), (1, 0.2, 0), 0.5) < 0


def test_free_scene_is_direct_and_a_blocked_line_is_not():
    assert direct_is_free(request())
    assert plan_route(request()).kind == "direct"
    blocked = request(floor=[Disc(1.5, 0.0, 0.25)])
    assert not direct_is_free(blocked)


def test_final_poses_reach_the_goal_and_keep_the_box_clear():
    floor = [Disc(3.3, 0.0, 0.25)]
    req = request(floor=floor)
    poses = final_poses(req, np.array([0.35]))
    assert poses
    for x, y, heading in poses:
        ahead = (x + BOX.reach_m * math.cos(heading), y + BOX.reach_m * math.sin(heading))
        assert np.allclose(ahead, req.goal[:2], atol=1e-9)
        assert box_clearance(BOX, (x, y, heading), req.floor, np.array([0.35])) > 0


def test_route_keeps_the_whole_footprint_clear_and_moves_along_its_heading():
    wall = [Disc(1.5, y, 0.2) for y in (-1.2, -0.8, -0.4, 0.0, 0.4)]
    req = request(floor=wall, goal=(3.0, 0.0, 1.0), planning_time_s=0.3)
    route = plan_route(req)
    assert route.kind == "route"
    hard = np.array([d.radius_m for d in wall])
    for pose in route.platform_path:
        assert box_clearance(BOX, pose, req.floor, hard + 0.1) > -MIN_STEP_M  # the required margin
    # nonholonomic: consecutive poses move along their heading (or turn in place), never sideways,
    # in the direction the route states
    steps = np.diff(route.platform_path[:, :2], axis=0)
    heading = route.platform_path[:-1, 2]
    sideways = -steps[:, 0] * np.sin(heading) + steps[:, 1] * np.cos(heading)
    forward = steps[:, 0] * np.cos(heading) + steps[:, 1] * np.sin(heading)
    assert np.max(np.abs(sideways)) < 0.02
    assert len(route.directions) == len(route.platform_path)
    moving = route.directions[:-1] != 0
    np.testing.assert_array_equal(np.sign(forward[moving]), route.directions[:-1][moving])
    # the end-effector path starts at the end-effector and ends at the goal
    np.testing.assert_allclose(route.end_effector_path[0], req.end_effector, atol=1e-9)
    np.testing.assert_allclose(route.end_effector_path[-1], req.goal, atol=1e-12)


def test_no_route_when_the_goal_is_walled_in_says_why():
    ring = [
        Disc(3.0 + 1.0 * math.cos(a), 1.0 * math.sin(a), 0.3)
        for a in np.linspace(0, 2 * math.pi, 20, endpoint=False)
    ]
    route = plan_route(request(floor=ring, planning_time_s=0.1))
    assert route.kind == "none" and "no route" in route.reason


def test_end_effector_path_lifts_over_an_arm_level_obstacle():
    from mobmanip_planner.core.planning.route_search import ArmObstacle

    path = sample_straight((0.0, 0.0, 0.0), (2.4, 0.0, 0.0))
    req = request(arm=[ArmObstacle((1.7, 0.0, 0.7), 0.5)], goal=(3.0, 0.0, 0.7))
    points = end_effector_path(req, path)
    for point in points[len(points) // 4 : -1]:
        distance = np.linalg.norm(point - np.array([1.7, 0.0, 0.7]))
        assert distance >= 0.5 + req.settings.arm_clearance_m - 1e-9 or abs(point[0] - 1.7) > 0.6


def test_request_for_sees_floor_obstacles_and_zones_that_reach_the_platform(law):
    from mobmanip_planner.core.io.scenario import load_scenario

    scene = load_scenario()
    q = np.array(scene.start_q)
    req = request_for(
        Footprint.of(law.model),
        q,
        law.kinematics(q)[0],
        scene.goal,
        scene.obstacles,
        scene.safety_zone,
        RouteSettings(),
    )
    # four cylinders touch the platform; the two spheres are passed by the arm, and the platform
    # keeps the arm's column from under them: 6 floor items, the spheres' with their whole zone
    assert len(req.floor) == 6 and len(req.arm) == 2
    assert [d.radius_m for d in req.floor] == [0.25] * 6
    assert req.floor_zone_m == (0.5,) * 6


def test_a_request_gives_the_same_route_whatever_was_searched_before():
    """OMPL is re-seeded per search: the route depends on the request, not on the process's history."""
    blocked = request(floor=(Disc(1.5, 0.0, 0.3),), zones=(0.5,), goal=(3.5, 0.0, 1.0))
    other = request(floor=(Disc(1.5, 0.4, 0.3),), zones=(0.5,), goal=(3.5, 0.5, 1.0))
    first = plan_route(blocked)
    plan_route(other)
    again = plan_route(blocked)
    assert first.kind == again.kind == "route"
    np.testing.assert_array_equal(first.platform_path, again.platform_path)


def test_a_superseded_search_stops_at_once():
    """plan_route stops as soon as its request is superseded (the worker's shared request number)."""
    import time

    from test_route_worker import hopeless_request

    from mobmanip_planner.core.planning.route_search import plan_route

    request = hopeless_request()
    started = time.perf_counter()
    route = plan_route(request, superseded=lambda: time.perf_counter() - started > 0.05)
    assert route.kind == "none" and "superseded" in route.reason
    assert time.perf_counter() - started < 1.0
