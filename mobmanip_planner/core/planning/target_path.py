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
and when the robot falls behind the target), and it stops at the end of the path at rest in
finite time: the last stretch is a quintic in time from the filter's state to (L, 0, 0), so
the hand-over to the goal is the target P(L) = goal at rest with no jump in P, its velocity or
its acceleration. This is the online form of the
trajectory scaling of Sec. 3.3, applied to the route's time scale instead of the gains.

**Routes that reverse or turn in place** (issue 16; ``PathTarget(..., platform_poses=...,
directions=...)``): where the platform changes between driving forward, reversing and turning
in place it stops, and the end-effector path has a cusp or a corner there. The path is cut at
those poses into :class:`PathSegment` s, each timed as above from rest to rest, so the target
stops with the platform and no spline smooths a cusp away. On a stretch that reverses or turns
in place the segment also gives the route's platform pose X_r(s(t)) with its derivatives
(:meth:`PathTarget.platform_target`), which ``LawController.advance(..., platform_target=...)``
puts into the index (``law/platform_task.py``): reversing, the end-effector trails the
platform, and law (26) alone does not hold the heading. Forward stretches are timed and
tracked as before, by (26) alone.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline

#: spacing of the spline's knots along the path (m): denser waypoints are thinned to this; 0.5 m
#: smooths the route's corners (0.25 m: paper-scene online_scaling 16.5 s, T/T_TOPP 3.14; 0.5 m: 13.6 s, 2.97)
KNOT_SPACING_M = 0.5
#: the same, on the stretches of a route where the platform reverses or turns in place (cut at
#: the platform's stops, so no corner is left to smooth): a turn in place moves the end-effector
#: on a circle of radius ``reach`` (0.59 m), which knots 0.5 m apart with natural ends cut
#: short; the platform then left the route by 59 mm and 0.086 rad, with knots 0.1 m apart by
#: 2 mm and 0.004 rad. Forward stretches keep ``KNOT_SPACING_M``: with 0.1 m there the
#: paper-scene sim2 took 23.3 s instead of 12.3 s (the spline follows the 0.3 m Dubins arcs)
POSE_KNOT_SPACING_M = 0.1


def thin_waypoints(points: np.ndarray, spacing_m: float = KNOT_SPACING_M) -> np.ndarray:
    """Keep the first and last point and points at least ``spacing_m`` apart (arc length)."""
    points = np.asarray(points, dtype=float)
    return points[thinned_indices(points, spacing_m)]


def thinned_indices(points: np.ndarray, spacing_m: float = KNOT_SPACING_M) -> list[int]:
    """The indices :func:`thin_waypoints` keeps."""
    rows = np.asarray(points, dtype=float).tolist()  # plain floats: this runs in the control step
    kept = [0]
    for i in range(1, len(rows) - 1):
        if math.dist(rows[i], rows[kept[-1]]) >= spacing_m:
            kept.append(i)
    if len(kept) > 1 and math.dist(rows[-1], rows[kept[-1]]) < 0.5 * spacing_m:
        kept.pop()
    kept.append(len(rows) - 1)
    return kept


class PathSegment:
    """P(s(t)) through ``waypoints`` (K, 3), from the first to the last point, at rest at both
    ends; ``max_speed_m_s``, ``max_accel_m_s2`` bound s_dot and s_ddot, ``jerk_m_s3`` bounds
    the change of s_ddot. ``platform_poses`` (K, 3), the route's (x, y, theta) beside each
    waypoint, for a stretch that reverses or turns in place (``kind`` -1 or 0, see
    :func:`motion_kinds`), are splined on the same knots (:meth:`platform_target`); a forward
    stretch (``kind`` +1) needs none: there the end-effector leads the platform, and law (26)
    alone keeps its heading (a heading 0.1 rad off the route fell to 0.004 rad in 1.5 m)."""

    def __init__(
        self,
        waypoints: np.ndarray,
        max_speed_m_s: float,
        max_accel_m_s2: float,
        jerk_m_s3: float | None = None,
        platform_poses: np.ndarray | None = None,
        directions=None,
    ):
        kinds = (
            motion_kinds(platform_poses, directions) if platform_poses is not None else np.ones(1, dtype=int)
        )
        self.kind = int(kinds[0]) if len(kinds) else 1
        kept = thinned_indices(waypoints, KNOT_SPACING_M if self.kind == 1 else POSE_KNOT_SPACING_M)
        points = np.asarray(waypoints, dtype=float)[kept]
        if len(points) < 2:
            points, kept = np.vstack([points[0], points[0]]), [kept[0], kept[0]]
        chord = np.linalg.norm(np.diff(points, axis=0), axis=1)
        knots = np.concatenate([[0.0], np.cumsum(np.maximum(chord, 1e-6))])
        self._spline = CubicSpline(knots, points, bc_type="natural")
        self._d1, self._d2 = self._spline.derivative(1), self._spline.derivative(2)
        self._platform = None
        if platform_poses is not None:
            poses = np.array(platform_poses, dtype=float)[kept]
            poses[:, 2] = np.unwrap(poses[:, 2])
            spline = CubicSpline(knots, poses, bc_type="natural")
            self._platform = (spline, spline.derivative(1), spline.derivative(2))
        self.length_m = float(knots[-1])
        self.goal = points[-1]
        self.max_speed = float(max_speed_m_s)
        self.max_accel = float(max_accel_m_s2)
        self.jerk = float(jerk_m_s3) if jerk_m_s3 is not None else 10.0 * self.max_accel
        self.s = self.s_dot = self.s_ddot = 0.0
        self.finished = self.length_m < 1e-6
        self._stop = None  # the final stop, once begun (``_final_stop``)
        self._grid, self._speed_limit = self._speed_profile()

    def platform_target(self):
        """:meth:`route_pose` where the law needs it (reversing, turning in place), else None."""
        return self.route_pose() if self.kind != 1 else None

    def route_pose(self):
        """The route's platform pose X_r = (x, y, theta) now, with X_r_dot and X_r_ddot by the
        chain rule of the time law (as :meth:`target`); None without platform poses."""
        if self._platform is None:
            return None
        X, dX, ddX = (c(self.s) for c in self._platform)
        if self.finished:
            return X, np.zeros(3), np.zeros(3)
        return X, dX * self.s_dot, ddX * self.s_dot**2 + dX * self.s_ddot

    #: spacing of the speed profile's samples along the path (m)
    PROFILE_SPACING_M = 0.02
    #: width of the smoothing of the speed profile (m): the speed changes over this length at
    #: least, so the accelerations (and the controls) change gradually
    SMOOTHING_M = 0.4

    def _speed_profile(self) -> tuple[np.ndarray, np.ndarray]:
        """The largest speed along the path at which the target's acceleration stays within
        ``max_accel``: |P''| s_dot^2 <= max_accel on curves (a preview, so the route slows
        before a turn, not in it), and a backward pass so that each speed can be braked to the
        next at half ``max_accel`` (the time-optimal profile of a point on a curve); then
        smoothed from below over ``SMOOTHING_M`` (:func:`smooth_below`): the kinks of the
        time-optimal profile made the accelerations, and the controls, ripple (paper scene,
        online_scaling with ceilings 1.1 m/s and 0.8 m/s^2: ripple 1.3 % unsmoothed, 0.75 %
        smoothed, T 12.0 s; the ceilings 0.8 and 0.6 unsmoothed: 0.75 %, 12.4 s)."""
        grid = np.linspace(0.0, self.length_m, max(int(self.length_m / self.PROFILE_SPACING_M), 1) + 1)
        curvature = np.linalg.norm(self._d2(grid), axis=1)
        limit = np.minimum(self.max_speed, np.sqrt(self.max_accel / np.maximum(curvature, 1e-9)))
        brake = 0.5 * self.max_accel
        v, s = limit.tolist(), grid.tolist()  # plain floats: this runs in the control step
        for i in range(len(s) - 2, -1, -1):
            v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2 * brake * (s[i + 1] - s[i])))
        for i in range(1, len(s)):
            v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2 * brake * (s[i] - s[i - 1])) + 1e-3)
        return grid, smooth_below(np.array(v), max(int(round(self.SMOOTHING_M / self.PROFILE_SPACING_M)), 1))

    #: the speed limit at s is the profile's least over the next this much (the filter's lag;
    #: the smoothing already slows the speed ahead of a dip)
    PREVIEW_M = 0.15

    def speed_limit(self, s: float) -> float:
        """The profile's speed at s, the least over the next ``PREVIEW_M`` (the filter's lag)."""
        window = (self._grid >= s) & (self._grid <= s + self.PREVIEW_M)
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
    #: the final stop's distance over v^2 / max_accel: a stop of the quintic below from speed v
    #: (no acceleration) takes 2 d / v and peaks at 0.9375 v^2 / d deceleration
    STOP_SHAPE = 0.9375
    #: durations tried for the final stop, as multiples of 2 d / v (the first within the bounds wins)
    STOP_STRETCH = tuple(0.7 * 1.05**k for k in range(60))

    def _stopping_speed(self, remaining_m: float) -> float:
        """The speed from which the final stop (:meth:`_final_stop`) within ``remaining_m``
        peaks at ``max_accel``."""
        return math.sqrt(max(remaining_m, 0.0) * self.max_accel / self.STOP_SHAPE)

    def _final_stop(self) -> None:
        r"""Commit to the stop at the end of the path: s(\tau) the quintic from the current
        (s, \dot s, \ddot s) to (L, 0, 0) in the shortest of the tried durations T for which
        s stays monotone and within the acceleration and jerk bounds. It reaches the goal at
        rest in finite time with \ddot s continuous at both ends: the hand-over to the goal
        is C^2 (no jump in the target's acceleration, none in the controls)."""
        d, v0, a0 = self.length_m - self.s, self.s_dot, self.s_ddot
        base = 2.0 * d / max(v0, 1e-9)
        if base <= 1e-9:  # at the end already (a crawl's last step reached L): at rest there
            self.s, self.s_dot, self.s_ddot, self.finished = self.length_m, 0.0, 0.0, True
            return
        for stretch in self.STOP_STRETCH:
            coeffs = quintic_to_rest(d, v0, a0, stretch * base)
            tau = np.linspace(0.0, stretch * base, 41)
            v, a, j = (np.polyval(np.polyder(coeffs, k), tau) for k in (1, 2, 3))
            if np.min(v) >= -1e-9 and np.max(np.abs(a)) <= self.max_accel and np.max(np.abs(j)) <= self.jerk:
                break
        self._stop = (self.s, coeffs, stretch * base, 0.0)

    def advance(self, period_s: float, speed_cap_m_s: float):
        """Move along the path by one period with the speed at most ``speed_cap_m_s`` (the
        final stop, once begun, ends at the goal whatever the cap); return the target there
        (see :meth:`target`)."""
        if self.finished:
            return self.target()
        h = period_s
        if self._stop is None:
            remaining = self.length_m - self.s
            stop_speed = self._stopping_speed(remaining)
            if remaining <= 1e-9 or (self.s_dot > 0.0 and self.s_dot >= stop_speed):
                self._final_stop()
        if self.finished:
            return self.target()
        if self._stop is not None:
            return self._advance_stop(h)
        wanted = min(max(speed_cap_m_s, 0.0), self.speed_limit(self.s), stop_speed)
        accel_wanted = float(
            np.clip((wanted - self.s_dot) / self.SPEED_RESPONSE_S, -self.max_accel, self.max_accel)
        )
        step = self.jerk * h
        self.s_ddot += float(np.clip(accel_wanted - self.s_ddot, -step, step))
        self.s_dot = max(self.s_dot + self.s_ddot * h, 0.0)
        if self.s_dot == 0.0 and self.s_ddot < 0.0:
            self.s_ddot = 0.0
        self.s = min(self.s + self.s_dot * h, self.length_m)
        return self.target()

    def _advance_stop(self, h: float):
        s0, coeffs, duration, tau = self._stop
        tau = min(tau + h, duration)
        self._stop = (s0, coeffs, duration, tau)
        if tau >= duration:
            self.s, self.s_dot, self.s_ddot, self.finished = self.length_m, 0.0, 0.0, True
            return self.target()
        self.s = min(s0 + float(np.polyval(coeffs, tau)), self.length_m)
        self.s_dot = max(float(np.polyval(np.polyder(coeffs, 1), tau)), 0.0)
        self.s_ddot = float(np.polyval(np.polyder(coeffs, 2), tau))
        return self.target()


#: a platform step that turns on a radius below this is a turn in place (m): Reeds-Shepp routes
#: of a 5 mm turning radius turn "in place" moving the axle 0.6 mm per 0.125 rad
SPIN_RADIUS_M = 0.05


def motion_kinds(poses: np.ndarray, directions=None) -> np.ndarray:
    """Per step of a platform route (K - 1): +1 forward, -1 reverse, 0 turn in place (or still);
    the route's own ``directions`` (K,), per pose as ``route_search.Route.directions``, if given."""
    if directions is not None:
        return np.asarray(directions, dtype=int)[:-1]
    poses = np.asarray(poses, dtype=float)
    step = np.diff(poses[:, :2], axis=0)
    forward = step[:, 0] * np.cos(poses[:-1, 2]) + step[:, 1] * np.sin(poses[:-1, 2])
    turn = np.abs(np.remainder(np.diff(poses[:, 2]) + np.pi, 2 * np.pi) - np.pi)
    kinds = np.sign(forward).astype(int)
    kinds[np.abs(forward) <= SPIN_RADIUS_M * turn + 1e-9] = 0
    return kinds


def stop_indices(poses: np.ndarray, directions=None) -> list[int]:
    """Poses where the platform must come to rest: where it changes between driving forward,
    reversing and turning in place (a cusp of a Reeds-Shepp route, the ends of a spin). There
    the end-effector path has a cusp or a corner, so its target stops there too."""
    kinds = motion_kinds(poses, directions)
    return [i for i in range(1, len(kinds)) if kinds[i] != kinds[i - 1]]


class PathTarget:
    """The moving target of a route: its end-effector path ``waypoints`` (K, 3) as one
    :class:`PathSegment`, or, given the route's ``platform_poses`` (K, 3), one segment per
    stretch between the poses where the platform stops (:func:`stop_indices`; from the route's
    own ``directions`` (K,) +1 / -1 / 0 per pose, when given, else from the poses): the target
    comes to rest at each, C^2 (the quintic stop of ``PathSegment``), and leaves it along the
    next stretch, so the end-effector leads the platform forward and trails it in reverse. The
    arc length s, its rates and ``length_m`` run over the whole path."""

    def __init__(
        self,
        waypoints: np.ndarray,
        max_speed_m_s: float,
        max_accel_m_s2: float,
        jerk_m_s3: float | None = None,
        *,
        platform_poses: np.ndarray | None = None,
        directions=None,
    ):
        waypoints = np.asarray(waypoints, dtype=float)
        ends = [0, len(waypoints) - 1]
        if platform_poses is not None:
            platform_poses = np.asarray(platform_poses, dtype=float)
            if platform_poses.shape != (len(waypoints), 3):
                raise ValueError(
                    f"platform_poses must be ({len(waypoints)}, 3) like the waypoints, "
                    f"got {platform_poses.shape}"
                )
            if directions is not None and len(directions) != len(waypoints):
                raise ValueError(f"directions must have {len(waypoints)} entries, got {len(directions)}")
            ends = [0, *stop_indices(platform_poses, directions), len(waypoints) - 1]
        self.segments = []
        for a, b in zip(ends[:-1], ends[1:]):
            poses = platform_poses[a : b + 1] if platform_poses is not None else None
            kinds = directions[a : b + 1] if directions is not None else None
            segment = PathSegment(
                waypoints[a : b + 1], max_speed_m_s, max_accel_m_s2, jerk_m_s3, poses, kinds
            )
            if segment.length_m >= 1e-6 or not self.segments:
                self.segments.append(segment)
        self._index, self._done_m = 0, 0.0
        self.length_m = float(sum(segment.length_m for segment in self.segments))
        self.goal = self.segments[-1].goal
        first = self.segments[0]
        self.max_speed, self.max_accel, self.jerk = first.max_speed, first.max_accel, first.jerk

    @property
    def segment(self) -> PathSegment:
        """The segment being followed."""
        return self.segments[self._index]

    @property
    def s(self) -> float:
        return self._done_m + self.segment.s

    @property
    def s_dot(self) -> float:
        return self.segment.s_dot

    @property
    def s_ddot(self) -> float:
        return self.segment.s_ddot

    @property
    def finished(self) -> bool:
        return self._index == len(self.segments) - 1 and self.segment.finished

    def at(self, s: float):
        """P, dP/ds, d2P/ds2 at arc length s of the whole path (clamped to it)."""
        for segment in self.segments[:-1]:
            if s <= segment.length_m:
                return segment.at(s)
            s -= segment.length_m
        return self.segments[-1].at(s)

    def target(self):
        """(P, P_dot, P_ddot) now; the goal at rest once finished."""
        return self.segment.target()

    def platform_target(self):
        """(X_r, X_r_dot, X_r_ddot) of the route's platform pose now where the platform reverses
        or turns in place, else None: what ``LawController.advance(..., platform_target=...)``
        takes."""
        return self.segment.platform_target()

    def route_pose(self):
        """(X_r, X_r_dot, X_r_ddot) of the route's platform pose now (None without poses)."""
        return self.segment.route_pose()

    def advance(self, period_s: float, speed_cap_m_s: float):
        """Move along the path by one period, the speed at most ``speed_cap_m_s``; at the end of
        a segment the next begins from rest. Returns the target there (see :meth:`target`)."""
        if self.segment.finished and self._index < len(self.segments) - 1:
            self._done_m += self.segment.length_m
            self._index += 1
        return self.segment.advance(period_s, speed_cap_m_s)


def smooth_below(values: np.ndarray, width: int, passes: int = 2) -> np.ndarray:
    """A smooth profile nowhere above ``values``: a moving minimum over ``width`` samples, then
    a moving average over the same width (at every sample the average is over values that are
    each at most the original there), ``passes`` times."""
    out = np.asarray(values, dtype=float)
    half = width // 2
    for _ in range(passes):
        padded = np.pad(out, half, mode="edge")
        windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 1)
        eroded = np.pad(windows.min(axis=1), half, mode="edge")
        out = np.lib.stride_tricks.sliding_window_view(eroded, 2 * half + 1).mean(axis=1)
    return out


def quintic_to_rest(distance: float, v0: float, a0: float, duration: float) -> np.ndarray:
    """Coefficients (``np.polyval`` order) of the quintic x(t) with x(0) = 0, x'(0) = v0,
    x''(0) = a0 and x(T) = distance, x'(T) = x''(T) = 0 for T = ``duration``."""
    T, d = duration, distance
    c3 = (20 * d - 12 * v0 * T - 3 * a0 * T**2) / (2 * T**3)
    c4 = (-30 * d + 16 * v0 * T + 3 * a0 * T**2) / (2 * T**4)
    c5 = (12 * d - 6 * v0 * T - a0 * T**2) / (2 * T**5)
    return np.array([c5, c4, c3, 0.5 * a0, v0, 0.0])
