"""Obstacles tracked by key (core/sensing/tracks.py): only real changes count; velocities."""

import numpy as np

from mobmanip_planner.core.obstacles.shapes import Cylinder, Sphere
from mobmanip_planner.core.sensing.tracks import ObstacleTracks


def scene(dx=0.0):
    return {
        ("obstacles", 0): Cylinder((1.0 + dx, 0.0, 0.5), 0.25, 1.0),
        ("obstacles", 1): Sphere((2.0, 1.0, 0.8), 0.2),
    }


def test_the_same_obstacles_in_another_order_are_no_change():
    tracks = ObstacleTracks()
    assert tracks.update(scene(), 0.0).added
    reordered = dict(reversed(list(scene().items())))
    assert not tracks.update(reordered, 1.0).changed


def test_jitter_below_the_tolerance_is_no_change_but_a_drift_adds_up():
    tracks = ObstacleTracks(position_tolerance_m=0.02)
    tracks.update(scene(), 0.0)
    assert not tracks.update(scene(0.01), 0.1).changed
    assert not tracks.update(scene(0.015), 0.2).changed
    assert tracks.update(scene(0.025), 0.3).moved == (("obstacles", 0),)
    assert not tracks.update(scene(0.03), 0.4).changed  # measured from the reported pose


def test_resized_removed_and_added_obstacles_are_changes():
    tracks = ObstacleTracks()
    tracks.update(scene(), 0.0)
    bigger = scene()
    bigger[("obstacles", 1)] = Sphere((2.0, 1.0, 0.8), 0.3)
    assert tracks.update(bigger, 0.1).moved == (("obstacles", 1),)
    change = tracks.update({("obstacles", 2): Sphere((0, 0, 1), 0.1)}, 0.2)
    assert change.added == (("obstacles", 2),) and len(change.removed) == 2


def test_velocity_of_a_crossing_obstacle_is_estimated_from_successive_poses():
    tracks = ObstacleTracks()
    for k in range(20):  # 0.5 m/s along y, updated at 10 Hz
        t = 0.1 * k
        tracks.update({"person": Cylinder((1.0, 0.5 * t, 0.9), 0.25, 1.8)}, t)
    track = tracks.tracks["person"]
    np.testing.assert_allclose(track.velocity, [0.0, 0.5, 0.0], atol=1e-6)
    np.testing.assert_allclose(track.predicted_position(2.9), [1.0, 1.45, 0.9], atol=1e-6)


def test_a_teleport_restarts_the_estimate():
    tracks = ObstacleTracks()
    tracks.update({"a": Sphere((0, 0, 1), 0.1)}, 0.0)
    tracks.update({"a": Sphere((3, 0, 1), 0.1)}, 0.1)
    assert tracks.speed_of("a") == 0.0
