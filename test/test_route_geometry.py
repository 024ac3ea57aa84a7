"""Route geometry: box-to-rectangle and box-to-disc distances against an independent library
(shapely), the scalar index twin against the vectorised form, the index's candidate lists."""

import math

import numpy as np
import pytest

from mobmanip_planner.core.planning.route_geometry import (
    FREE_M,
    Disc,
    FloorIndex,
    Rect,
    box_clearance,
    box_core_distances,
    cores,
    point_item_distance,
)
from mobmanip_planner.core.planning.route_search import Footprint

BOX = Footprint((-0.18, 0.38), (-0.2, 0.2), 0.3, 0.585, (0.3, 2.2))


def _shapely_box(pose):
    from shapely.geometry import Polygon

    x, y, h = pose
    c, s = math.cos(h), math.sin(h)
    (x0, x1), (y0, y1) = BOX.box_x_m, BOX.box_y_m
    return Polygon(
        [(x + c * u - s * v, y + s * u + c * v) for u, v in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
    )


def _shapely_rect(row):
    from shapely.geometry import Point, Polygon

    x, y, hx, hy, yaw = row
    if hx == 0 and hy == 0:
        return Point(x, y)
    c, s = math.cos(yaw), math.sin(yaw)
    return Polygon(
        [(x + c * u - s * v, y + s * u + c * v) for u, v in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]
    )


def test_box_to_rectangle_and_point_distances_match_shapely():
    rng = np.random.default_rng(0)
    poses = np.column_stack(
        [rng.uniform(-1, 1, 60), rng.uniform(-1, 1, 60), rng.uniform(-math.pi, math.pi, 60)]
    )
    rows = np.column_stack(
        [
            rng.uniform(-1.5, 1.5, 40),
            rng.uniform(-1.5, 1.5, 40),
            np.where(np.arange(40) % 4 == 0, 0.0, rng.uniform(0.01, 0.6, 40)),
            np.where(np.arange(40) % 4 == 0, 0.0, rng.uniform(0.0, 0.4, 40)),
            rng.uniform(-math.pi, math.pi, 40),
        ]
    )
    ours = box_core_distances(BOX, poses, rows)
    checked = 0
    for k, pose in enumerate(poses):
        box = _shapely_box(pose)
        for i, row in enumerate(rows):
            other = _shapely_rect(row)
            if box.intersects(other):
                assert ours[k, i] <= 1e-12, (pose, row)
            else:
                assert ours[k, i] == pytest.approx(box.distance(other), abs=1e-9), (pose, row)
                checked += 1
    assert checked > 1000


def test_the_scalar_index_clearance_equals_the_vectorised_distance():
    rng = np.random.default_rng(1)
    items = [Disc(*rng.uniform(-2, 2, 2), 0.2) for _ in range(15)]
    items += [Rect(*rng.uniform(-2, 2, 2), *rng.uniform(0.02, 1.5, 2), rng.uniform(-3, 3)) for _ in range(10)]
    radii = np.array([item.radius_m for item in items]) + 0.1
    index = FloorIndex(BOX, cores(items), radii)
    for _ in range(500):
        pose = (*rng.uniform(-2.5, 2.5, 2), rng.uniform(-math.pi, math.pi))
        exact = box_clearance(BOX, pose, items, radii)
        if exact > 0:  # clear: exact (capped); overlapping: the sign (pieces' depths differ)
            assert index.clearance(*pose) == pytest.approx(min(exact, FREE_M), abs=1e-9)
        else:
            assert index.clearance(*pose) <= 0


def test_a_box_obstacle_lying_across_the_way_is_a_rectangle_not_its_circle():
    wall = Rect(1.0, 0.0, 0.05, 1.0, 0.0)  # a thin wall 1 m ahead: its circumcircle would be 1 m wide
    assert box_clearance(BOX, (0.0, 0.0, 0.0), [wall], [0.0]) == pytest.approx(1.0 - 0.05 - 0.38)
    assert box_clearance(BOX, (0.0, 1.5, 0.0), [wall], [0.0]) > 0.4


def test_point_to_prism_distance():
    item = Disc(0.0, 0.0, 0.25, (0.0, 0.2))
    d = point_item_distance([(0.0, 0.0, 1.0), (1.0, 0.0, 0.1), (0.5, 0.0, 0.6)], item)
    np.testing.assert_allclose(d, [0.8, 0.75, math.hypot(0.25, 0.4)])
