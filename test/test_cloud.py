"""Point clouds voxelised into obstacles (core/sensing/cloud.py)."""

import math
import time

import numpy as np
import pytest

from mobmanip_planner.core.sensing.cloud import CloudObstacles, base_to_world, voxelise


def test_voxelise_keeps_one_centre_per_occupied_voxel():
    points = np.array([[0.01, 0.02, 0.03], [0.09, 0.01, 0.05], [0.15, 0.0, 0.0], [np.nan, 0, 0]])
    centres = voxelise(points, 0.1)
    np.testing.assert_allclose(centres, [[0.05, 0.05, 0.05], [0.15, 0.05, 0.05]])


def test_min_points_drops_stray_returns():
    points = np.array([[0.01, 0.0, 0.0]] * 3 + [[1.0, 1.0, 1.0]])
    assert voxelise(points, 0.1, min_points=2).shape == (1, 3)


def test_every_point_lies_inside_its_voxel_sphere():
    rng = np.random.default_rng(0)
    points = rng.uniform(-1, 1, (2000, 3)) + [0, 0, 1.5]
    cloud = CloudObstacles(resolution_m=0.1).spheres(points, stamp_s=0.0)
    centres = np.array([s.center for s in cloud.obstacles])
    radius = cloud.obstacles[0].radius_m
    nearest = np.min(np.linalg.norm(points[:, None, :] - centres[None], axis=2), axis=1)
    assert np.all(nearest <= radius + 1e-12)
    assert radius == pytest.approx(0.05 * math.sqrt(3))


def test_floor_points_and_old_clouds_are_not_obstacles():
    settings = CloudObstacles(resolution_m=0.1, max_age_s=0.5)
    cloud = settings.spheres([[0.5, 0.5, 0.0], [0.5, 0.5, 0.8]], stamp_s=10.0)
    assert len(cloud.obstacles) == 1
    assert cloud.current(10.4) and not cloud.current(10.6)


def test_base_frame_points_turn_with_the_heading():
    world = base_to_world([[1.0, 0.0, 0.3]], (2.0, 1.0, math.pi / 2))
    np.testing.assert_allclose(world, [[2.0, 2.0, 0.3]], atol=1e-12)


def test_bad_resolution_is_refused():
    with pytest.raises(ValueError, match="resolution_m"):
        voxelise(np.zeros((1, 3)), 0.0)


def test_100k_points_are_voxelised_beside_the_control_step():
    points = np.random.default_rng(1).uniform(-4, 4, (100_000, 3))
    start = time.perf_counter()
    voxelise(points, 0.1)
    assert time.perf_counter() - start < 1.0  # a generous bound (a few ms here); the bench times it
