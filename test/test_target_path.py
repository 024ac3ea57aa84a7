"""The route's moving target: C^2, at rest at both ends, time law within its bounds."""

import numpy as np

from mobmanip_planner.core.planning.target_path import (
    motion_kinds,
    stop_indices,
    PathSegment,
    PathTarget,
    quintic_to_rest,
    smooth_below,
    thin_waypoints,
)

WAYPOINTS = np.array([[0, 0, 0.4], [1, 0.5, 0.6], [2, 0.2, 0.8], [3, 1.0, 1.0]], dtype=float)


def walk(target, cap=1.0, h=0.01, steps=4000):
    rows = []
    for _ in range(steps):
        P, Pd, Pdd = target.advance(h, cap)
        rows.append((target.s, target.s_dot, target.s_ddot, *P, *Pd, *Pdd))
        if target.finished:
            break
    return np.array(rows)


def test_path_starts_at_rest_ends_at_the_goal_at_rest():
    target = PathTarget(WAYPOINTS, max_speed_m_s=0.5, max_accel_m_s2=0.4)
    P, Pd, Pdd = target.target()
    np.testing.assert_allclose(P, WAYPOINTS[0], atol=1e-12)
    np.testing.assert_allclose(Pd, 0, atol=1e-12)
    rows = walk(target)
    assert target.finished
    P, Pd, Pdd = target.target()
    np.testing.assert_allclose(P, WAYPOINTS[-1], atol=1e-12)
    np.testing.assert_allclose(Pd, 0) and np.testing.assert_allclose(Pdd, 0)
    assert rows[-1, 0] == target.length_m


def test_time_law_keeps_its_speed_acceleration_and_jerk_bounds():
    target = PathTarget(WAYPOINTS, max_speed_m_s=0.5, max_accel_m_s2=0.4)
    rows = walk(target)
    s_dot, s_ddot = rows[:, 1], rows[:, 2]
    assert np.max(s_dot) <= 0.5 + 1e-12 and np.min(s_dot) >= 0.0
    assert np.max(np.abs(s_ddot)) <= 0.4 + 1e-12
    assert np.max(np.abs(np.diff(s_ddot[:-1]))) <= target.jerk * 0.01 + 1e-12
    assert abs(s_ddot[-2]) < 0.1  # the hand-over at the end: nearly at rest already


def test_target_is_c2_no_jump_in_its_acceleration():
    """P_ddot = P'' s_dot^2 + P' s_ddot changes by at most O(h) per period: no jump in the controls."""
    target = PathTarget(WAYPOINTS, max_speed_m_s=0.5, max_accel_m_s2=0.4)
    rows = walk(target)
    P, Pd, Pdd = rows[:, 3:6], rows[:, 6:9], rows[:, 9:12]
    # m/s^2 per 10 ms: 0.1 m/s^2 is 9.4 N on the 94 kg platform, 0.35 N m at a wheel (0.7 % of its range)
    assert np.max(np.linalg.norm(np.diff(Pdd, axis=0), axis=1)) < 0.1
    # and P_dot is the derivative of P (finite differences, test only)
    np.testing.assert_allclose(np.diff(P[:-1], axis=0) / 0.01, 0.5 * (Pd[1:-1] + Pd[:-2]), atol=5e-3)
    # the hand-over to the goal: the last step moves the target no more than its speed allows,
    # and the target arrives at rest (the final stop ends at (L, 0, 0), no snap)
    assert np.linalg.norm(P[-1] - P[-2]) <= 1.5 * rows[-2, 1] * 0.01 + 1e-12
    assert rows[-2, 1] < 1e-3 and abs(rows[-2, 2]) < 0.05


def test_speed_cap_slows_the_target_down_and_zero_stops_it():
    target = PathTarget(WAYPOINTS, max_speed_m_s=0.5, max_accel_m_s2=0.4)
    walk(target, cap=0.5, steps=300)
    assert target.s_dot > 0.4
    rows = walk(target, cap=0.0, steps=400)
    assert rows[-1, 1] < 1e-4 and not target.finished


def test_thinning_keeps_the_ends():
    dense = np.linspace([0, 0, 0], [1, 0, 0], 101)
    thin = thin_waypoints(dense, 0.25)
    np.testing.assert_allclose(thin[0], dense[0]) and np.testing.assert_allclose(thin[-1], dense[-1])
    assert np.all(np.linalg.norm(np.diff(thin, axis=0), axis=1) >= 0.25 - 1e-9)


def test_quintic_to_rest_meets_its_six_boundary_conditions():
    d, v0, a0, T = 0.3, 0.45, -0.2, 1.4
    c = quintic_to_rest(d, v0, a0, T)
    values = [np.polyval(np.polyder(c, k), t) for t in (0.0, T) for k in range(3)]
    np.testing.assert_allclose(values, [0.0, v0, a0, d, 0.0, 0.0], atol=1e-12)


def test_final_stop_reaches_the_goal_in_finite_time_at_rest():
    """The stop at the end takes about 2 d / v (a min-jerk deceleration), not an exponential tail."""
    target = PathTarget(WAYPOINTS, max_speed_m_s=0.5, max_accel_m_s2=0.4)
    h, started = 0.01, None
    for i in range(4000):
        if started is None and target.segment._stop is not None:
            started, d, v = i, target.length_m - target.s, target.s_dot
        target.advance(h, 0.5)
        if target.finished:
            break
    assert target.finished and started is not None
    assert (i - started + 1) * h <= 1.3 * 2 * d / v  # the shortest duration within the bounds
    # the stop's peak deceleration stays within the bound it was planned for
    assert d >= target.segment.STOP_SHAPE * v**2 / target.max_accel - 0.01


def test_smoothed_speed_profile_stays_below_the_limit_and_changes_gradually():
    rng = np.random.default_rng(0)
    limit = 0.3 + np.repeat(rng.uniform(0.0, 1.0, 40), 10)  # steps: the worst case
    smooth = smooth_below(limit, 20)
    assert np.all(smooth <= limit + 1e-12)
    assert np.max(np.abs(np.diff(smooth))) < 0.5 * np.max(np.abs(np.diff(limit)))
    target = PathTarget(WAYPOINTS, max_speed_m_s=0.5, max_accel_m_s2=0.4)
    curvature = np.linalg.norm(target.segment._d2(target.segment._grid), axis=1)
    assert np.all(curvature * target.segment._speed_limit**2 <= 0.4 + 1e-9)  # |P''| s_dot^2 within the bound


def spin_then_reverse():
    """A platform route: turn in place by 90 deg, then back up 0.6 m, then drive forward 0.3 m."""
    spin = [(0.0, 0.0, t) for t in np.linspace(0.0, np.pi / 2, 10)]
    back = [(0.0, -s, np.pi / 2) for s in np.linspace(0.05, 0.6, 12)]
    ahead = [(0.0, -0.6 + s, np.pi / 2) for s in np.linspace(0.05, 0.3, 6)]
    return np.array(spin + back + ahead)


def test_stops_are_where_the_platform_changes_between_spinning_reversing_and_driving():
    poses = spin_then_reverse()
    np.testing.assert_array_equal(motion_kinds(poses)[[0, 8, 9, 20, 21, 26]], [0, 0, -1, -1, 1, 1])
    assert stop_indices(poses) == [9, 21]


def test_a_route_with_stops_comes_to_rest_at_each_and_follows_the_platform_poses():
    poses = spin_then_reverse()
    reach = 0.585
    waypoints = np.array([[x + reach * np.cos(t), y + reach * np.sin(t), 0.8] for x, y, t in poses])
    target = PathTarget(waypoints, 0.5, 0.4, platform_poses=poses)
    assert [segment.kind for segment in target.segments] == [0, -1, 1]
    np.testing.assert_allclose(target.length_m, sum(s.length_m for s in target.segments))
    rows, at_stop = [], []
    for _ in range(4000):
        index = target._index
        P, Pd, Pdd = target.advance(0.01, 0.5)
        X, Xd, Xdd = target.route_pose()
        rows.append((target.s, *P, *X, *Xd))
        # the law needs the route's pose where the platform spins or reverses, not forward
        assert (target.platform_target() is None) == (target.segment.kind == 1)
        if target._index != index:  # a new segment begins: the last one ended at rest
            at_stop.append(np.abs(rows[-2][7:]).max())
        if target.finished:
            break
    rows = np.array(rows)
    assert target.finished and len(at_stop) == 2 and max(at_stop) < 1e-9
    assert np.all(np.diff(rows[:, 0]) >= -1e-12)  # s only grows, over all the segments
    # the platform target is the route's pose: the end-effector reach ahead of it (spline error)
    P, X = rows[:, 1:3], rows[:, 4:7]
    ahead = X[:, :2] + reach * np.column_stack([np.cos(X[:, 2]), np.sin(X[:, 2])])
    assert np.max(np.linalg.norm(P - ahead, axis=1)) < 5e-3
    # and X_dot is the derivative of X (finite differences, test only)
    np.testing.assert_allclose(np.diff(X, axis=0) / 0.01, 0.5 * (rows[1:, 7:] + rows[:-1, 7:]), atol=5e-3)
    np.testing.assert_allclose(X[-1], poses[-1], atol=1e-9)


def test_without_platform_poses_the_path_is_one_segment_as_before():
    target = PathTarget(WAYPOINTS, max_speed_m_s=0.5, max_accel_m_s2=0.4)
    assert len(target.segments) == 1 and target.platform_target() is None and target.route_pose() is None


def test_a_crawl_that_reaches_the_end_without_its_stop_ends_at_rest_there():
    """A target crawling so slowly that one step reaches the end before the final stop began
    (the ZeroDivisionError of a corridor run) ends at the goal at rest."""
    segment = PathSegment(np.array([[0.0, 0.0, 0.5], [1.0, 0.0, 0.5]]), 1.0, 0.8)
    segment.s, segment.s_dot, segment.s_ddot = segment.length_m, 0.005, 0.0
    P, P_dot, _ = segment.advance(0.01, 1.0)
    assert segment.finished and segment.s_dot == 0.0
    assert np.allclose(P, [1.0, 0.0, 0.5]) and np.allclose(P_dot, 0.0)
