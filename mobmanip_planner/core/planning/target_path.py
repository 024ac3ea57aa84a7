r"""The moving target of a route: a C^2 end-effector path, timed online from the control limits.

The route's end-effector points become a cubic spline P(s) in the chord-length parameter s
(about the arc length, in metres; natural end
conditions). The law (26) tracks P(s(t)) with its velocity and acceleration as feed-forward
(``PlanningLaw``: the target may move),

.. math::  \dot P = P'(s)\,\dot s, \qquad \ddot P = P''(s)\,\dot s^2 + P'(s)\,\ddot s .

The time law s(t) is a jerk-limited filter: \dddot s is bounded, so \ddot s and hence
\ddot P are continuous (C^2 target, no jump in the accelerations of (26) and none in the
controls (29)). Its speed follows ``speed_cap``, which the planner sets from the planned
controls every step (``Planner``: the route slows down when the controls approach their limits
and when the robot falls behind the target), and it stops at the end of the path at rest:
the hand-over to the goal is the target P(L) = goal at rest. This is the online form of the
trajectory scaling of Sec. 3.3, applied to the route's time scale instead of the gains.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline

#: spacing of the spline's knots along the path (m): denser waypoints are thinned to this; 0.5 m
#: smooths the route's corners (0.25 m: paper-scene online_scaling 16.5 s, T/T_TOPP 3.14; 0.5 m: 13.6 s, 2.97)
KNOT_SPACING_M = 0.5


def thin_waypoints(points: np.ndarray, spacing_m: float = KNOT_SPACING_M) -> np.ndarray:
    """Keep the first and last point and points at least ``spacing_m`` apart (arc length)."""
    points = np.asarray(points, dtype=float)
    kept = [points[0]]
    for point in points[1:-1]:
        if np.linalg.norm(point - kept[-1]) >= spacing_m:
            kept.append(point)
    if np.linalg.norm(points[-1] - kept[-1]) < 0.5 * spacing_m and len(kept) > 1:
        kept.pop()
    kept.append(points[-1])
    return np.array(kept)


class PathTarget:
    """P(s(t)) through ``waypoints`` (K, 3), from the first to the last point, at rest at both
    ends; ``max_speed_m_s``, ``max_accel_m_s2`` bound s_dot and s_ddot, ``jerk_m_s3`` bounds
    the change of s_ddot."""

    def __init__(self, waypoints: np.ndarray, max_speed_m_s: float, max_accel_m_s2: float,
                 jerk_m_s3: float | None = None):
        points = thin_waypoints(waypoints)
        if len(points) < 2:
            points = np.vstack([points[0], points[0]])
        chord = np.linalg.norm(np.diff(points, axis=0), axis=1)
        knots = np.concatenate([[0.0], np.cumsum(np.maximum(chord, 1e-6))])
        self._spline = CubicSpline(knots, points, bc_type="natural")
        self._d1, self._d2 = self._spline.derivative(1), self._spline.derivative(2)
        self.length_m = float(knots[-1])
        self.goal = points[-1]
        self.max_speed = float(max_speed_m_s)
        self.max_accel = float(max_accel_m_s2)
        self.jerk = float(jerk_m_s3) if jerk_m_s3 is not None else 10.0 * self.max_accel
        self.s = self.s_dot = self.s_ddot = 0.0
        self.finished = self.length_m < 1e-6
        self._grid, self._speed_limit = self._speed_profile()

    #: spacing of the speed profile's samples along the path (m)
    PROFILE_SPACING_M = 0.02

    def _speed_profile(self) -> tuple[np.ndarray, np.ndarray]:
        """The largest speed along the path at which the target's acceleration stays within
        ``max_accel``: |P''| s_dot^2 <= max_accel on curves (a preview, so the route slows
        before a turn, not in it), and a backward pass so that each speed can be braked to the
        next at half ``max_accel`` (the time-optimal profile of a point on a curve)."""
        grid = np.linspace(0.0, self.length_m, max(int(self.length_m / self.PROFILE_SPACING_M), 1) + 1)
        curvature = np.linalg.norm(self._d2(grid), axis=1)
        limit = np.minimum(self.max_speed, np.sqrt(self.max_accel / np.maximum(curvature, 1e-9)))
        brake = 0.5 * self.max_accel
        for i in range(len(grid) - 2, -1, -1):
            limit[i] = min(limit[i], math.sqrt(limit[i + 1] ** 2 + 2 * brake * (grid[i + 1] - grid[i])))
        for i in range(1, len(grid)):
            limit[i] = min(limit[i], math.sqrt(limit[i - 1] ** 2 + 2 * brake * (grid[i] - grid[i - 1])) + 1e-3)
        return grid, limit

    def speed_limit(self, s: float) -> float:
        """The profile's speed at s, the least over the next 0.3 m (the filter's lag)."""
        window = (self._grid >= s) & (self._grid <= s + 0.3)
        return float(np.min(self._speed_limit[window])) if window.any() else 0.0

    def at(self, s: float):
        """P, dP/ds, d2P/ds2 at arc length s (clamped to the path)."""
        s = min(max(s, 0.0), self.length_m)
        return self._spline(s), self._d1(s), self._d2(s)

    def target(self):
        """(P, P_dot, P_ddot) now; the goal at rest once finished."""
        if self.finished:
            zero = np.zeros(3)
            return self.goal, zero, zero
        P, dP, ddP = self.at(self.s)
        return P, dP * self.s_dot, ddP * self.s_dot**2 + dP * self.s_ddot

    #: time constant with which the speed follows its wanted value
    SPEED_RESPONSE_S = 0.1
    #: time constant of the last approach: within it the speed falls in proportion to the
    #: remaining length, so speed and acceleration reach zero together (no jump at the end);
    #: at least 4 x SPEED_RESPONSE_S, so that the approach does not overshoot (damping >= 1)
    FINAL_APPROACH_S = 0.45
    #: the path ends (the target is the goal at rest) within this length and below this speed
    END_LENGTH_M = 0.002
    END_SPEED_M_S = 0.02

    def _stopping_speed(self, remaining_m: float) -> float:
        """The speed from which a stop within ``remaining_m`` is possible with half the
        acceleration bound (the other half absorbs the jerk limit's lag), and proportional to
        the remaining length in the last approach."""
        remaining_m = max(remaining_m, 0.0)
        return min(math.sqrt(remaining_m * self.max_accel), remaining_m / self.FINAL_APPROACH_S)

    def advance(self, period_s: float, speed_cap_m_s: float):
        """Move along the path by one period with the speed at most ``speed_cap_m_s``; return
        the target there (see :meth:`target`)."""
        if self.finished:
            return self.target()
        h = period_s
        remaining = self.length_m - self.s
        wanted = min(max(speed_cap_m_s, 0.0), self.speed_limit(self.s), self._stopping_speed(remaining))
        accel_wanted = float(np.clip((wanted - self.s_dot) / self.SPEED_RESPONSE_S, -self.max_accel, self.max_accel))
        step = self.jerk * h
        self.s_ddot += float(np.clip(accel_wanted - self.s_ddot, -step, step))
        self.s_dot = max(self.s_dot + self.s_ddot * h, 0.0)
        if self.s_dot == 0.0 and self.s_ddot < 0.0:
            self.s_ddot = 0.0
        self.s += self.s_dot * h
        if self.s >= self.length_m or (self.length_m - self.s < self.END_LENGTH_M and self.s_dot < self.END_SPEED_M_S):
            self.s, self.s_dot, self.s_ddot, self.finished = self.length_m, 0.0, 0.0, True
        return self.target()
