"""The global layer (paper, end of Sec. 3.2): leave saddle points, route around local minima.

The local law (26) with the perturbation (21) can stop short of the goal. The paper names the
remedy and leaves it out of scope; this module is this package's version of it:

1. :class:`StallDetector` notices a stop short of the goal: the planned end-effector error has
   not decreased by ``min_progress_m`` within ``window_s``.
2. First the paper's remedy for saddle points: a small random acceleration (``kick``) for
   ``kick_duration_s``, projected like q_ddot_o so the constraints keep holding.
3. If the stop persists it is a true local minimum: :func:`route_platform` searches (A* on a
   grid) a path of the platform among the obstacles it can hit, inflated by the platform's
   half-width plus a margin, to a place from which the arm reaches the goal.
4. :class:`TargetTrajectory` turns that path into a smooth (C^2) moving target for the
   end-effector, from where the end-effector is to the goal, with zero speed at both ends.
   The law (26) tracks it with the target's velocity and acceleration as feed-forward, so the
   hand-over is continuous: no jump in accelerations and hence none in the controls.
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline


@dataclass
class StallDetector:
    """True when the error has not improved over the last ``window_s`` by ``min_progress_m``
    (or by ``min_progress_ratio`` of itself when that is less: near the goal the error is small
    and converging, which is not a stop)."""

    window_s: float = 1.5
    min_progress_m: float = 0.02
    min_progress_ratio: float = 0.25

    def __post_init__(self):
        self.reset(0.0, float("inf"))

    def reset(self, t_s: float, error_m: float) -> None:
        self._best = error_m
        self._best_t = t_s

    def update(self, t_s: float, error_m: float) -> bool:
        if error_m < self._best - min(self.min_progress_m, self.min_progress_ratio * self._best):
            self._best, self._best_t = error_m, t_s
            return False
        return t_s - self._best_t > self.window_s


@dataclass(frozen=True)
class Disc:
    """An obstacle's footprint on the floor: centre (x, y) and radius (m)."""

    x: float
    y: float
    radius_m: float


def floor_discs(obstacles, platform_top_m: float) -> list[Disc]:
    """Footprints of the obstacles (ObstacleSpec or shapes: their ``floor_footprint``) that reach
    down to the platform's height."""
    footprints = (obstacle.floor_footprint(platform_top_m) for obstacle in obstacles)
    return [Disc(*footprint) for footprint in footprints if footprint is not None]


def route_platform(start_xy, goal_xy, reach_m: float, discs: list[Disc], inflation_m: float,
                   hard_inflation_m: float | None = None, cell_m: float = 0.05, border_m: float = 1.5,
                   inflated_cost: float = 20.0) -> np.ndarray | None:
    """A* path (K, 2) of the platform centre from ``start_xy`` to a free cell at about
    ``reach_m`` from ``goal_xy`` (where the arm reaches the goal), or None if none exists.

    Cells within ``hard_inflation_m`` of a disc (the platform's half-width: it would touch the
    obstacle) are forbidden; cells within ``inflation_m`` (the radius of its footprint plus a
    margin: it may touch, depending on its heading) cost ``inflated_cost`` times their length,
    so that a robot that stopped close to an obstacle can still leave, and routes keep away
    from obstacles where they can. The goal cells must be fully free.
    """
    hard_inflation_m = inflation_m if hard_inflation_m is None else hard_inflation_m
    start, goal = np.asarray(start_xy, float), np.asarray(goal_xy, float)
    lo = np.minimum(start, goal) - border_m
    hi = np.maximum(start, goal) + border_m
    shape = tuple(np.ceil((hi - lo) / cell_m).astype(int) + 1)
    xs = lo[0] + cell_m * np.arange(shape[0])
    ys = lo[1] + cell_m * np.arange(shape[1])
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    occupied = np.zeros(shape, dtype=bool)
    inflated = np.zeros(shape, dtype=bool)
    for d in discs:
        r2 = (X - d.x) ** 2 + (Y - d.y) ** 2
        occupied |= r2 < (d.radius_m + hard_inflation_m) ** 2
        inflated |= r2 < (d.radius_m + inflation_m) ** 2
    weight = np.where(inflated, inflated_cost, 1.0)
    to_goal = np.hypot(X - goal[0], Y - goal[1])
    target = (~inflated) & (np.abs(to_goal - reach_m) <= max(0.1, cell_m))
    if not target.any():
        return None
    s = tuple(np.clip(np.round((start - lo) / cell_m).astype(int), 0, np.array(shape) - 1))
    heuristic = np.maximum(to_goal - reach_m, 0.0)
    steps = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]
    cost = {s: 0.0}
    parent = {s: None}
    frontier = [(heuristic[s], s)]
    reached = None
    while frontier:
        _, cell = heapq.heappop(frontier)
        if target[cell]:
            reached = cell
            break
        for dx, dy in steps:
            nxt = (cell[0] + dx, cell[1] + dy)
            if not (0 <= nxt[0] < shape[0] and 0 <= nxt[1] < shape[1]) or occupied[nxt]:
                continue
            new_cost = cost[cell] + cell_m * np.hypot(dx, dy) * weight[nxt]
            if new_cost < cost.get(nxt, np.inf):
                cost[nxt], parent[nxt] = new_cost, cell
                heapq.heappush(frontier, (new_cost + heuristic[nxt], nxt))
    if reached is None:
        return None
    path = []
    while reached is not None:
        path.append((xs[reached[0]], ys[reached[1]]))
        reached = parent[reached]
    return np.array(path[::-1])


class TargetTrajectory:
    """A C^2 end-effector target through waypoints, at rest at both ends.

    ``waypoints`` (K, 3) from the current end-effector position to the goal; the curve is a
    clamped cubic spline in path time, with knot times from the chord lengths at ``speed_m_s``.
    :meth:`advance` walks along it; after the end it holds the goal at rest.
    """

    def __init__(self, waypoints: np.ndarray, speed_m_s: float = 0.15):
        waypoints = np.asarray(waypoints, dtype=float)
        keep = np.concatenate([[True], np.linalg.norm(np.diff(waypoints, axis=0), axis=1) > 1e-6])
        waypoints = waypoints[keep]
        if len(waypoints) < 2:
            waypoints = np.vstack([waypoints[0], waypoints[-1] + 1e-6])
        chord = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
        knots = np.concatenate([[0.0], np.cumsum(chord / speed_m_s)])
        # the first and last segments take twice as long: they hold the accelerations of the
        # start and the stop from rest
        knots[1:] += chord[0] / speed_m_s
        knots[-1] += chord[-1] / speed_m_s
        self.duration_s = float(knots[-1])
        self.goal = waypoints[-1]
        spline = CubicSpline(knots, waypoints, bc_type="clamped")
        self._knots, self._coefficients = spline.x, spline.c     # (K,), (4, K - 1, 3)

        self.tau = 0.0

    def at(self, tau: float, rate: float = 1.0):
        """(P, dP/dt, d2P/dt2) at path time ``tau`` traversed at ``rate`` (path seconds per
        second); the goal at rest after the end."""
        if tau >= self.duration_s:
            z = np.zeros(3)
            return self.goal, z, z
        tau = max(tau, 0.0)
        # the spline's own piecewise cubic, evaluated directly (scipy's call costs ~30 us)
        i = min(max(int(np.searchsorted(self._knots, tau, side="right")) - 1, 0), len(self._knots) - 2)
        h = tau - self._knots[i]
        c0, c1, c2, c3 = self._coefficients[:, i, :]
        P = ((c0 * h + c1) * h + c2) * h + c3
        dP = (3 * c0 * h + 2 * c1) * h + c2
        ddP = 6 * c0 * h + 2 * c1
        return P, rate * dP, rate * rate * ddP

    def advance(self, period_s: float, rate: float = 1.0):
        """Move along the path by ``rate * period_s`` of path time; return the target there.

        A time scale ``rate`` < 1 slows the route down exactly as the gains of the law are
        slowed down by the control scaling (Sec. 3.3), so routes keep to the control limits."""
        self.tau += rate * period_s
        return self.at(self.tau, rate)

    @property
    def finished(self) -> bool:
        return self.tau >= self.duration_s


def end_effector_waypoints(platform_path: np.ndarray, ee_start: np.ndarray, goal: np.ndarray,
                           reach_m: float, spacing_m: float = 0.4) -> np.ndarray:
    """End-effector waypoints that lead the platform along ``platform_path``.

    At rest the law puts the end-effector ``reach_m`` ahead of the platform centre (arm in
    front, q3 at the manipulability optimum); so each waypoint is the path point moved
    ``reach_m`` along the path direction, at a height blended from the start to the goal's.
    """
    path = np.asarray(platform_path, dtype=float)
    if len(path) < 2:
        return np.vstack([ee_start, goal])
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    count = max(int(s[-1] / spacing_m), 1)
    samples = np.linspace(0, s[-1], count + 1)[1:-1]
    points = []
    for si in samples:
        p = np.array([np.interp(si, s, path[:, 0]), np.interp(si, s, path[:, 1])])
        ahead = np.array([np.interp(min(si + 0.2, s[-1]), s, path[:, 0]), np.interp(min(si + 0.2, s[-1]), s, path[:, 1])])
        direction = ahead - p
        direction /= max(np.linalg.norm(direction), 1e-9)
        z = ee_start[2] + (goal[2] - ee_start[2]) * si / s[-1]
        points.append([*(p + reach_m * direction), z])
    return np.vstack([ee_start, *points, goal]) if points else np.vstack([ee_start, goal])
