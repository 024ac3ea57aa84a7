"""Which obstacle updates really change the plan (issue 17, item 4) — one of the planner's parts.

Perception republishes its obstacles at 10-30 Hz, in any order and with jitter; a repeating
``ros2 topic pub`` republishes the same set. :class:`WorldChange` tracks them by key across
updates (``core/sensing/tracks.py``): the caller's keys (``ObstacleUpdate.keys``, e.g. a marker's
``(ns, id)``), else a scenario obstacle's ``id``, else a key of its geometry (type and rounded
parameters: the same obstacle in another order has the same key). Re-sorting the same obstacles,
or moving them by less than the tracks' tolerance, is no change.

A real change (added, moved or resized obstacles) touches the plan when one of those obstacles
comes within the margin of the plan's swept path: the rest of the route's platform poses (grown by
the platform's half diagonal and the safety zone) and end-effector points (grown by the zone), or,
for the direct motion, the straight segments from the planned platform and end-effector to the goal.
A removal never blocks the plan; it matters only while waiting for a free way (the planner then
searches again).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..sensing.tracks import Change, ObstacleTracks

#: spacing of the samples of a swept segment (m)
SAMPLE_M = 0.1
#: rounding of a geometry key's numbers (m, rad): finer than any real change
GEOMETRY_DECIMALS = 3


def geometry_key(spec) -> tuple:
    """A key of an obstacle without an id: its type and rounded parameters."""
    values = []
    for name in ("center", "radius", "height", "size", "yaw", "profile"):
        value = getattr(spec, name, None)
        if value is not None:
            values.append(tuple(np.round(np.asarray(value, dtype=float).ravel(), GEOMETRY_DECIMALS).tolist()))
    return ("geometry", getattr(spec, "type", type(spec).__name__), *values)


def keys_of(specs, keys=None) -> list:
    """One key per spec: ``keys`` when given for each, else the spec's ``id``, else its geometry."""
    specs = list(specs)
    if keys is not None and len(keys) == len(specs) and len(set(keys)) == len(keys):
        return list(keys)
    out, seen = [], set()
    for spec in specs:
        key = getattr(spec, "id", "") or geometry_key(spec)
        while key in seen:  # two identical obstacles without ids: still two
            key = (key, "again")
        seen.add(key)
        out.append(key)
    return out


def _shape(spec):
    return getattr(spec, "shape", spec)


@dataclass
class SweptPath:
    """The plan's swept path: platform points (x, y) and end-effector points (x, y, z)."""

    platform_xy: np.ndarray
    end_effector: np.ndarray

    @classmethod
    def between(cls, platform_xy, end_effector, goal) -> "SweptPath":
        """The direct motion: straight from where the plan is to the goal."""
        goal = np.asarray(goal, dtype=float)
        ee = _segment(np.asarray(end_effector, dtype=float), goal)
        return cls(_segment(np.asarray(platform_xy, dtype=float), goal[:2]), ee)

    @classmethod
    def of_route(cls, platform_path, end_effector_path, end_effector_now) -> "SweptPath":
        """The rest of a route: from its point nearest the planned end-effector on."""
        ee_path = np.asarray(end_effector_path, dtype=float)
        if not len(ee_path):
            return cls(np.zeros((0, 2)), np.zeros((0, 3)))
        i = int(np.argmin(np.linalg.norm(ee_path - np.asarray(end_effector_now, dtype=float), axis=1)))
        ee = _polyline(np.vstack([end_effector_now, ee_path[i:]]))
        poses = np.asarray(platform_path, dtype=float)
        xy = _polyline(poses[min(i, len(poses) - 1) :, :2]) if len(poses) else np.zeros((0, 2))
        return cls(xy, ee)


def swept_path(q, end_effector, goal, route_paths=None) -> SweptPath:
    """The swept path of a plan at ``q``: the rest of its route (``route_paths``: the route's
    platform poses and end-effector points), or without one the direct motion to ``goal``."""
    if route_paths is not None:
        return SweptPath.of_route(*route_paths, end_effector)
    return SweptPath.between(np.asarray(q, dtype=float)[:2], end_effector, goal)


def described(change: Change) -> str:
    """'1 added, 2 moved' and the like."""
    kinds = (("added", change.added), ("moved", change.moved), ("removed", change.removed))
    return ", ".join(f"{len(keys)} {what}" for what, keys in kinds if keys)


def _segment(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    n = max(2, int(math.ceil(np.linalg.norm(b - a) / SAMPLE_M)) + 1)
    return a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)


def _polyline(points: np.ndarray) -> np.ndarray:
    if len(points) < 2:
        return points
    return np.vstack([_segment(a, b)[:-1] for a, b in zip(points[:-1], points[1:])] + [points[-1:]])


class WorldChange:
    """Obstacle updates judged against the plan (module docstring)."""

    def __init__(self, position_tolerance_m: float = 0.02, size_tolerance_m: float = 0.01):
        self.tracks = ObstacleTracks(position_tolerance_m, size_tolerance_m)
        self.shapes: dict = {}  # key -> spec of the latest update

    def update(self, specs, t_s: float, keys=None) -> Change:
        """Take the full current set; returns what really changed (keys)."""
        keyed = dict(zip(keys_of(specs, keys), specs))
        change = self.tracks.update({k: _shape(s) for k, s in keyed.items()}, t_s)
        self.shapes = keyed
        return change

    def touches(self, change: Change, swept: SweptPath | None, zone_m: float, footprint) -> bool:
        """An added or moved obstacle of ``change`` comes within the margin of ``swept`` (None:
        the plan is not known, every change touches it); ``footprint`` the route search's
        ``Footprint`` (the platform's box and height)."""
        changed = [self.shapes[k] for k in (*change.added, *change.moved) if k in self.shapes]
        if not changed:
            return False
        if swept is None:
            return True
        (x0, x1), (y0, y1) = footprint.box_x_m, footprint.box_y_m
        radius = math.hypot(max(abs(x0), abs(x1)), max(abs(y0), abs(y1)))
        xy = swept.platform_xy
        platform = np.vstack(
            [np.column_stack([xy, np.full(len(xy), z)]) for z in (0.02, 0.5 * footprint.platform_top_m,
                                                               footprint.platform_top_m)]
        ) if len(xy) else np.zeros((0, 3))  # fmt: skip
        for spec in changed:
            shape = _shape(spec)
            if len(swept.end_effector) and np.min(shape.signed_distance(swept.end_effector)[0]) < zone_m:
                return True
            if len(platform) and np.min(shape.signed_distance(platform)[0]) < zone_m + radius:
                return True
        return False
