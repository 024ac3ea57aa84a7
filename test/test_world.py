"""The world model (core/world): obstacles by key, built once per update, and its views agree
with what each consumer built itself before (ObstacleSet, footprints, markers)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from mobmanip_planner.core.io.scenario import load_scenario, obstacle_set, parse_scenario
from mobmanip_planner.core.obstacles.box import Box
from mobmanip_planner.core.obstacles.shapes import Sphere
from mobmanip_planner.core.world import World, WorldObstacle


def test_scenario_world_views_equal_the_old_builders():
    scene = load_scenario()
    world = scene.world(rho=3000.0)
    assert len(world) == len(scene.obstacles) and world.keys[0] == "obstacles[0]"
    old = obstacle_set(scene.obstacles, scene.safety_zone, scene.delta, 3000.0)
    np.testing.assert_array_equal(world.obstacle_set.kernel_table, old.kernel_table)
    assert world.obstacle_set is world.obstacle_set  # built once
    discs = world.floor_footprints(0.3)
    assert [d for _, d in discs] == [
        s.floor_footprint(0.3) for s in scene.obstacles if s.floor_footprint(0.3)
    ]
    key, body, zone = world.marker_geometries()[4]
    assert body.marker_type == "sphere" and zone.scale == (1.0, 1.0, 1.0) and key == "obstacles[4]"


def test_ids_key_the_world_and_changes_make_a_new_one():
    data = yaml.safe_load(
        """
goal: [3.0, 0.0, 1.0]
obstacles:
  - {type: box, center: [1.0, 0.0, 0.4], size: [0.6, 0.4, 0.8], yaw: 0.2, id: crate}
  - {type: sphere, center: [2.0, 1.0, 1.0], radius: 0.2, id: ball}
"""
    )
    world = parse_scenario(data).world()
    assert world.keys == ("crate", "ball") and isinstance(world["crate"].shape, Box)
    assert world.floor_rectangles(0.3)[0] == ("crate", (1.0, 0.0, 0.3, 0.2, 0.2))
    moving = WorldObstacle("cart", Sphere((0.0, 2.0, 0.5), 0.3), 0.6, velocity_m_s=(1.0, 0.0, 0.0))
    later = world.changed(added=[moving], removed=["ball"], stamp_s=1.0)
    assert later.keys == ("crate", "cart") and world.keys == ("crate", "ball")
    assert later.index_of("cart") == 1 and len(later.obstacle_set) == 2
    assert later.obstacle_set.safety_zone_m.tolist() == [0.5, 0.6]
    np.testing.assert_allclose(later.at(2.5)["cart"].shape.center, (2.5, 2.0, 0.5))
    with pytest.raises(KeyError, match="no obstacle 'ball'"):
        later.changed(removed=["ball"])
    data["obstacles"][1]["id"] = "crate"
    with pytest.raises(ValueError, match="obstacle id 'crate' is given to more than one"):
        parse_scenario(data)
    with pytest.raises(ValueError, match="keys must be unique"):
        World([moving, moving])


def test_for_goal_view_shrinks_the_zones_about_the_goal():
    world = World.of_shapes([Sphere((0.0, 0.3, 1.0), 0.1), Sphere((5.0, 0.0, 1.0), 0.1)], 0.5, rho=10.0)
    near_goal = world.for_goal((0.0, 0.0, 1.0))
    assert near_goal.safety_zone_m[0] < 0.5 and near_goal.safety_zone_m[1] == 0.5
    assert not near_goal.in_zone((0.0, 0.0, 1.0)).any()


def test_keys_near_segment_finds_the_obstacles_by_the_way_and_only_those(rng):
    centres = rng.uniform([-50, -50, 0.2], [50, 50, 1.8], (5000, 3))
    shapes = [Sphere(tuple(c), 0.1) for c in centres] + [Box((2.0, 3.0, 0.5), (0.2, 4.0, 1.0), 1.2)]
    world = World.of_shapes(shapes, 0.5)
    keys = world.keys_near_segment((0.0, 0.0), (6.0, 2.0), 1.0)
    a, b = np.array([0.0, 0.0]), np.array([6.0, 2.0])
    t = np.clip(((centres[:, :2] - a) @ (b - a)) / ((b - a) @ (b - a)), 0, 1)
    distance = np.linalg.norm(centres[:, :2] - (a + t[:, None] * (b - a)), axis=1) - 0.1
    expected = set(np.flatnonzero(distance <= 1.0).tolist()) | {5000}  # the box crosses the way
    assert set(keys) == expected and 0 < len(keys) < 50
    assert World().keys_near_segment((0, 0), (1, 1), 1.0) == []
