"""Feasibility up front: the height band from the model, goals and starts refused with the numbers."""

import time

import casadi as ca
import numpy as np
import pytest

from mobmanip_planner.core.io.scenario import load_scenario, obstacle_set
from mobmanip_planner.core.planning.feasibility import check_goal, check_start, check_task

Q0 = np.array([0.0, 0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.5, 0.3])


@pytest.fixture(scope="module")
def scene(config_dir):
    s = load_scenario(config_dir / "paper_scenario.yaml")
    return s, obstacle_set(s.obstacles, s.safety_zone, s.delta, 3000.0)


def test_height_band_of_the_paper_robot_is_q2_minus_plus_l3(robot):
    """Computed by the model from f(q) and the joint limits; here against the paper's formula
    z = q2 - l3 sin q3 with q2 in [0.5, 2.0] and q3 over a range that includes +-pi/2."""
    p = robot.params
    z_min, z_max = robot.end_effector_height_range()
    assert z_min == pytest.approx(p.q_arm_min[1] - p.l3, abs=1e-9) == pytest.approx(0.3)
    assert z_max == pytest.approx(p.q_arm_max[1] + p.l3, abs=1e-9) == pytest.approx(2.2)


def test_height_band_is_the_extreme_of_random_configurations(robot, rng):
    """An independent check: no random configuration within the limits leaves the band, and
    the band's ends are approached by them."""
    q = ca.SX.sym("q", robot.n)
    f = ca.Function("f", [q], [robot.end_effector(q)])
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -10.0)
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, 10.0)
    zs = np.array([float(f(rng.uniform(lo, hi))[2]) for _ in range(3000)])
    z_min, z_max = robot.end_effector_height_range()
    assert zs.min() >= z_min - 1e-12 and zs.max() <= z_max + 1e-12
    assert zs.min() < z_min + 0.05 and zs.max() > z_max - 0.05


@pytest.mark.parametrize(
    "goal, words",
    [
        ((3.5, 2.0, 0.05), ["below the arm's reach", "z = 0.05 m", "0.3 m"]),
        ((3.5, 2.0, 10.0), ["above the arm's reach", "z = 10 m", "2.2 m"]),
        ((3.5, 2.0, 2.3), ["above the arm's reach"]),
        ((1e300, 0.0, 1.0), ["beyond 1000 m"]),
        ((float("nan"), 2.0, 1.0), ["not finite"]),
        ((1.0, 2.0), ["must be 3 numbers"]),
        ((0.5, 1.3, 0.7), ["inside obstacle 4", "clearance"]),  # the centre of the first sphere
        ((2.7, 1.9, 0.9), ["inside obstacle 5"]),
    ],
)
def test_impossible_goals_are_refused_with_the_numbers(law, scene, goal, words):
    reason = check_goal(law, goal, scene[1])
    assert reason is not None and "\n" not in reason
    for word in words:
        assert word in reason


@pytest.mark.parametrize(
    "goal", [(3.5, 2.0, 1.0), (3.5, 2.0, 0.3), (3.5, 2.0, 2.2), (-900.0, 5.0, 1.0), (0.5, 1.3, 1.15)]
)  # 0.2 m above the sphere: free
def test_reachable_goals_pass(law, scene, goal):
    assert check_goal(law, goal, scene[1]) is None


def test_goal_check_without_obstacles_and_on_a_bare_model(law, robot):
    assert check_goal(law, (0.5, 1.3, 0.7)) is None
    assert "below" in check_goal(robot, (0.0, 0.0, 0.1))


@pytest.mark.parametrize(
    "change, words",
    [
        ({6: 0.2}, ["arm_joint2 = 0.2", "below its joint limit 0.5", "by 0.3"]),
        ({7: 5.0}, ["arm_joint3 = 5", "above its joint limit 4.71239"]),
        ({5: -4.0}, ["arm_joint1", "below"]),
        ({0: 0.7, 1: 0.4}, ["inside obstacle 0", "platform", "clearance"]),  # platform on the first cylinder
        ({0: 2e3}, ["beyond 1000 m"]),
        ({3: float("inf")}, ["not finite"]),
    ],
)
def test_impossible_starts_are_refused_with_the_numbers(law, scene, change, words):
    q = Q0.copy()
    for i, v in change.items():
        q[i] = v
    reason = check_start(law, q, scene[1])
    assert reason is not None and "\n" not in reason
    for word in words:
        assert word in reason


def test_the_papers_task_is_feasible_and_checked_fast(law, scene):
    s, obstacles = scene
    law.model.end_effector_height_range()  # cached after the first call
    start = time.perf_counter()
    for _ in range(20):
        assert check_task(law, np.array(s.start_q), s.goal, obstacles) is None
    assert (time.perf_counter() - start) / 20 < 0.05
    assert check_task(law, Q0, (3.5, 2.0, 0.05), obstacles).startswith("goal height")
    bad = Q0.copy()
    bad[6] = 0.0
    assert check_task(law, bad, (3.5, 2.0, 0.05), obstacles).startswith("start arm_joint2")


def test_the_search_refines_a_coarse_grid(robot):
    """With 4 samples per joint the grid misses q3 = pi/2 (lowest grid height 0.4 m); the
    projected-gradient search from the best sample still finds 0.3 m."""
    from mobmanip_planner.core.model.robot_model import _height_range

    z_min, z_max = _height_range(robot, grid_points=16)
    assert z_min == pytest.approx(0.3, abs=1e-6) and z_max == pytest.approx(2.2, abs=1e-6)


@pytest.mark.parametrize("height, refused", [(1.0, True), (1.099, True), (1.101, False)])
def test_a_goal_closer_than_the_surface_clearance_is_refused_with_distance_and_obstacle(
    law, scene, height, refused
):
    """0.15 m (GOAL_SURFACE_CLEARANCE_M) from every surface: the sphere's top is at z = 0.95."""
    from mobmanip_planner.core.planning.feasibility import GOAL_SURFACE_CLEARANCE_M

    assert GOAL_SURFACE_CLEARANCE_M == 0.15
    reason = check_goal(law, (0.5, 1.3, height), scene[1])
    if not refused:
        assert reason is None
        return
    assert f"{height - 0.95:.3g} m from the surface of obstacle 4 (sphere at [0.5, 1.3, 0.7])" in reason
    assert "closer than the 0.15 m" in reason
    assert check_goal(law, (0.5, 1.3, height), scene[1], surface_clearance_m=0.0) is None
