"""core/io/random_scenes.py: seeded random cluttered scenes keep the spacing the module promises."""

import math

import numpy as np
import pytest

from mobmanip_planner.core.io.random_scenes import (
    PAPER_START_Q,
    _disc_route_exists,
    random_scene,
    random_scenes,
)
from mobmanip_planner.core.io.scenario import obstacle_set


@pytest.fixture(scope="module")
def scenes():
    return random_scenes(8, seed=7)


def test_the_same_seed_gives_the_same_scenes_and_another_seed_others(scenes):
    assert random_scenes(8, seed=7) == scenes
    assert random_scenes(3, seed=8) != scenes[:3]


def test_scenes_start_at_q0_of_the_paper_and_go_3_to_4_5_m(scenes):
    assert PAPER_START_Q == (0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0, 0.5, 0.3)
    for scene in scenes:
        assert scene.start_q == PAPER_START_Q and scene.safety_zone == 0.5
        assert 3.0 <= math.hypot(*scene.goal[:2]) <= 4.5 and 0.7 <= scene.goal[2] <= 1.2
        assert len(scene.obstacles) == 4 and set(scene.cases) >= {"sim1", "sim2", "sim3"}


def test_obstacles_are_floor_cylinders_or_arm_height_spheres_of_radius_0_15_to_0_25(scenes):
    for scene in scenes:
        for o in scene.obstacles:
            assert 0.15 <= o.radius <= 0.25
            if o.type == "cylinder":
                assert o.height == 0.2 and o.center[2] == pytest.approx(0.1)
            else:
                assert o.type == "sphere" and 0.6 <= o.center[2] <= 1.0


def test_obstacle_surfaces_keep_0_75_m_apart(scenes):
    for scene in scenes:
        obstacles = scene.obstacles
        for i, a in enumerate(obstacles):
            for b in obstacles[i + 1 :]:
                gap = math.dist(a.center[:2], b.center[:2]) - a.radius - b.radius  # in plan view
                assert gap >= 0.75, (scene.goal, a, b, gap)


def test_nothing_within_1_m_of_the_start(scenes):
    for scene in scenes:
        for o in scene.obstacles:
            assert math.hypot(o.center[0], o.center[1]) - o.radius >= 1.0


def test_the_goal_is_outside_every_safety_zone(scenes):
    for scene in scenes:
        goal = np.array(scene.goal)
        for o in scene.obstacles:
            assert (
                np.linalg.norm(goal - np.array(o.center)) > scene.safety_zone
            )  # zone radius from the centre
        zones = obstacle_set(scene.obstacles, scene.safety_zone, scene.delta, 3000.0)
        assert not zones.in_zone(goal.reshape(1, 3)).any()


def test_disc_route_search_against_hand_made_walls():
    start, goal = np.zeros(2), np.array([4.0, 0.0])
    assert _disc_route_exists(start, goal, [], 0.22)
    # a wall of discs across the way, from y = -3 to 3 (beyond the search box of 1.5 m margin)
    wall = [(2.0, y, 0.2) for y in np.arange(-3.0, 3.01, 0.3)]
    assert not _disc_route_exists(start, goal, wall, 0.22)
    # a gap of 0.8 m between two surfaces: a disc of 0.44 m passes, one of 0.9 m does not
    gap = [d for d in wall if abs(d[1]) > 0.5]  # the nearest discs at y = +-0.6: surfaces 0.8 apart
    assert _disc_route_exists(start, goal, gap, 0.22)
    assert not _disc_route_exists(start, goal, gap, 0.45)
    # a start inside an obstacle's clearance
    assert not _disc_route_exists(start, goal, [(0.1, 0.0, 0.2)], 0.22)


def test_floor_obstacles_leave_a_platform_route_to_the_goal(scenes):
    for scene in scenes:
        floor = [(o.center[0], o.center[1], o.radius) for o in scene.obstacles if o.type == "cylinder"]
        assert _disc_route_exists(np.zeros(2), np.array(scene.goal[:2]), floor, 0.22)


def test_an_impossible_request_raises():
    with pytest.raises(RuntimeError, match="no random scene with 30 obstacles in 2 tries"):
        random_scene(np.random.default_rng(0), obstacles=30, tries=2)
