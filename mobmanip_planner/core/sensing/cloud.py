"""A sensed world beside the markers: a point cloud voxelised into obstacles (issue 17, item 6).

A depth camera or a lidar gives points, not shapes. :func:`voxelise` keeps one cell per occupied
voxel of edge ``resolution_m`` (a cell counts once it holds ``min_points`` points, so that single
stray returns do not become obstacles); :class:`CloudObstacles` turns the cells into spheres that
circumscribe them (radius ``resolution_m * sqrt(3) / 2``: every sensed point lies inside its
sphere, so a clearance to the spheres is a lower bound of the clearance to the points) and
forgets a cloud older than ``max_age_s``.

Cost: one ``np.unique`` over integer voxel keys, O(N log N); 100,000 points take a few
milliseconds (``bench``: ``cloud_to_plan_ms_p95``). It runs beside the control step, never in it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..obstacles.shapes import Sphere

#: default voxel edge (m): the paper robot's collision points are a few centimetres apart
DEFAULT_RESOLUTION_M = 0.1
#: default age after which a cloud no longer counts (s)
DEFAULT_MAX_AGE_S = 1.0


def voxelise(points, resolution_m: float, min_points: int = 1) -> np.ndarray:
    """Centres (K, 3) of the voxels of edge ``resolution_m`` that hold at least ``min_points``
    finite points of ``points`` (N, 3), in the points' frame, sorted by voxel key."""
    if not (math.isfinite(resolution_m) and resolution_m > 0):
        raise ValueError(f"resolution_m must be a positive number, got {resolution_m!r}")
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    P = P[np.all(np.isfinite(P), axis=1)]
    if not len(P):
        return np.zeros((0, 3))
    cells = np.floor(P / resolution_m).astype(np.int64)
    low = cells.min(axis=0)
    span = cells.max(axis=0) - low + 1
    # one integer key per voxel (a 1-D unique is ten times faster than np.unique(axis=0))
    keys = ((cells[:, 0] - low[0]) * span[1] + (cells[:, 1] - low[1])) * span[2] + (cells[:, 2] - low[2])
    unique, counts = np.unique(keys, return_counts=True)
    unique = unique[counts >= min_points]
    iz = unique % span[2]
    iy = (unique // span[2]) % span[1]
    ix = unique // (span[2] * span[1])
    return (np.column_stack((ix, iy, iz)) + low + 0.5) * resolution_m


def base_to_world(points, base_pose) -> np.ndarray:
    """Points (N, 3) in the platform frame -> world, for the planar base pose (x, y, heading)."""
    x, y, heading = (float(v) for v in base_pose)
    c, s = math.cos(heading), math.sin(heading)
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    return np.column_stack((x + c * P[:, 0] - s * P[:, 1], y + s * P[:, 0] + c * P[:, 1], P[:, 2]))


@dataclass(frozen=True)
class CloudObstacles:
    """The obstacles of the latest cloud: voxel spheres in the world frame, with the cloud's stamp.

    ``floor_z_m``: points at or below it are the floor, not obstacles (a cloud of a room sees it).
    """

    resolution_m: float = DEFAULT_RESOLUTION_M
    max_age_s: float = DEFAULT_MAX_AGE_S
    min_points: int = 1
    floor_z_m: float = 0.02

    def spheres(self, points_world, stamp_s: float) -> "SensedCloud":
        """The cloud's voxel spheres (world frame) taken at ``stamp_s``."""
        P = np.asarray(points_world, dtype=float).reshape(-1, 3)
        P = P[P[:, 2] > self.floor_z_m]
        centres = voxelise(P, self.resolution_m, self.min_points)
        radius = 0.5 * math.sqrt(3.0) * self.resolution_m
        return SensedCloud(tuple(Sphere(tuple(c), radius) for c in centres.tolist()), float(stamp_s), self)


@dataclass(frozen=True)
class SensedCloud:
    """Voxel spheres of one cloud; :meth:`current` drops them once they are too old."""

    obstacles: tuple[Sphere, ...]
    stamp_s: float
    settings: CloudObstacles

    def current(self, now_s: float) -> tuple[Sphere, ...]:
        """The spheres while the cloud is at most ``max_age_s`` old, else none."""
        return self.obstacles if now_s - self.stamp_s <= self.settings.max_age_s else ()
