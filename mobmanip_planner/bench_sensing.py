"""Bench figures of the sensed world (``core/sensing``): a 100,000-point cloud to obstacles.

``cloud_to_obstacles_ms_p50`` / ``_p95``: from the points of one cloud (world frame) to the
voxel spheres and the core's obstacle set built from them (the part of "cloud to plan" that the
core does; the node's hand-over to the control step comes on top). ``cloud_voxels``: how many
obstacles such a cloud gives at the default resolution.
"""

from __future__ import annotations

import time

import numpy as np

from .core.obstacles.obstacle_set import ObstacleSet
from .core.sensing.cloud import CloudObstacles


def _room_cloud(points: int, seed: int = 0) -> np.ndarray:
    """A sensed room: walls of a 6 x 6 m room and a few boxes, as a depth sensor returns them."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(0.0, 1.0, (points, 3))
    wall = rng.integers(0, 4, points)
    x = np.where(wall < 2, np.where(wall == 0, -3.0, 3.0), -3.0 + 6.0 * u[:, 0])
    y = np.where(wall >= 2, np.where(wall == 2, -3.0, 3.0), -3.0 + 6.0 * u[:, 1])
    return np.column_stack((x, y, 2.0 * u[:, 2]))


def figures(reps: int = 10, points: int = 100_000) -> list[dict]:
    cloud = _room_cloud(points)
    settings = CloudObstacles()
    samples, count = [], 0
    for _ in range(reps):
        start = time.perf_counter()
        sensed = settings.spheres(cloud, stamp_s=0.0)
        ObstacleSet(sensed.obstacles, safety_zone_m=settings.resolution_m + 0.25)
        samples.append(time.perf_counter() - start)
        count = len(sensed.obstacles)
    ms = 1e3 * np.array(samples)
    return [
        {"name": "cloud_to_obstacles_ms_p50", "value": float(np.median(ms)), "unit": "ms", "points": points},
        {"name": "cloud_to_obstacles_ms_p95", "value": float(np.percentile(ms, 95)), "unit": "ms"},
        {"name": "cloud_voxels", "value": float(count), "unit": "count"},
    ]


if __name__ == "__main__":
    import json

    for record in figures():
        print(json.dumps(record))
