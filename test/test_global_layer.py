"""Global layer: A* routes, the C^2 moving target, stall detection."""
import numpy as np

from mobmanip_planner.core.planning.global_layer import (Disc, StallDetector, TargetTrajectory, end_effector_waypoints,
                                                floor_discs, route_platform)
from mobmanip_planner.core.io.scenario import ObstacleSpec


def test_route_avoids_inflated_discs_and_ends_within_reach_of_the_goal():
    wall = [Disc(1.0, y, 0.2) for y in np.arange(-1.5, 1.6, 0.3) if abs(y) > 0.8]
    path = route_platform((0.0, 0.0), (2.5, 0.0), 0.5, wall, inflation_m=0.25)
    assert path is not None
    for d in wall:
        assert np.min(np.hypot(path[:, 0] - d.x, path[:, 1] - d.y)) >= d.radius_m + 0.25 - 1e-9
    assert abs(np.hypot(*(path[-1] - (2.5, 0.0))) - 0.5) <= 0.1 + 1e-9
    assert np.all(np.linalg.norm(np.diff(path, axis=0), axis=1) <= 0.05 * np.sqrt(2) + 1e-9)


def test_no_route_when_the_goal_is_walled_in():
    ring = [Disc(2.5 + 1.0 * np.cos(a), 1.0 * np.sin(a), 0.3) for a in np.linspace(0, 2 * np.pi, 24, endpoint=False)]
    assert route_platform((0.0, 0.0), (2.5, 0.0), 0.3, ring, inflation_m=0.2) is None


def test_only_obstacles_at_platform_height_are_routed_around():
    specs = [ObstacleSpec("cylinder", (0.7, 0.4, 0.1), 0.25, 0.2), ObstacleSpec("sphere", (0.5, 1.3, 0.7), 0.25)]
    discs = floor_discs(specs, platform_top_m=0.3)
    assert discs == [Disc(0.7, 0.4, 0.25)]


def test_moving_target_is_c2_and_at_rest_at_both_ends():
    waypoints = np.array([[0, 0, 0.4], [1, 0.5, 0.6], [2, 0.2, 0.8], [3, 1.0, 1.0]])
    traj = TargetTrajectory(waypoints, speed_m_s=0.2)
    P, Pd, Pdd = traj.at(0.0)
    np.testing.assert_allclose(P, waypoints[0], atol=1e-12)
    np.testing.assert_allclose(Pd, 0, atol=1e-12)
    P, Pd, Pdd = traj.at(traj.duration_s + 1)
    np.testing.assert_allclose(P, waypoints[-1]) and np.testing.assert_allclose(Pd, 0)
    t = np.linspace(0.0, traj.duration_s - 1e-6, 4000)
    samples = np.array([traj.at(ti)[0] for ti in t])
    h = t[1] - t[0]
    fd_velocity = np.gradient(samples, h, axis=0)
    velocity = np.array([traj.at(ti)[1] for ti in t])
    np.testing.assert_allclose(fd_velocity[2:-2], velocity[2:-2], atol=1e-3)
    acceleration = np.array([traj.at(ti)[2] for ti in t])
    assert np.max(np.abs(np.diff(acceleration, axis=0))) < 1e-2     # continuous accelerations


def test_walking_the_target_at_half_rate_halves_its_speed():
    waypoints = np.array([[0, 0, 0.4], [1, 0.5, 0.6], [2, 0.2, 0.8]])
    slow, fast = TargetTrajectory(waypoints, 0.2), TargetTrajectory(waypoints, 0.2)
    for _ in range(300):
        P_slow, v_slow, _ = slow.advance(0.01, 0.5)
    for _ in range(150):
        P_fast, v_fast, _ = fast.advance(0.01, 1.0)
    np.testing.assert_allclose(P_slow, P_fast, atol=1e-12)
    np.testing.assert_allclose(v_slow, 0.5 * v_fast, atol=1e-12)
    assert not slow.finished and slow.advance(1e3)[1].tolist() == [0, 0, 0] and slow.finished


def test_waypoints_lead_the_platform_by_the_arm_reach():
    path = np.column_stack([np.linspace(0, 2, 41), np.zeros(41)])
    wp = end_effector_waypoints(path, np.array([0.5, 0, 0.4]), np.array([2.6, 0, 1.0]), reach_m=0.6)
    assert np.allclose(wp[1:-1, 1], 0) and np.all(np.diff(wp[:, 0]) > 0)
    assert np.all(np.diff(wp[:, 2]) >= 0)


def test_stall_detector_ignores_converging_small_errors_but_catches_a_stop():
    detector = StallDetector(window_s=2.0, min_progress_m=0.02)
    detector.reset(0.0, np.inf)
    stalled = [detector.update(t, 0.01 * np.exp(-t)) for t in np.arange(0, 10, 0.1)]
    assert not any(stalled)
    detector.reset(0.0, np.inf)
    stalled = [detector.update(t, 1.0) for t in np.arange(0, 3, 0.1)]
    assert stalled[-1] and not stalled[5]
