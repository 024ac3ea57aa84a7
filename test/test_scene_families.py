"""core/io/scene_families.py: the families are seeded and feasible by construction, checked with
an independent distance computation (scene_families.surface_distance, itself checked here)."""

import math

import numpy as np
import pytest

from mobmanip_planner.core.io import scene_families as sf
from mobmanip_planner.core.io.scenario import parse_scenario

SCENES = 40  # per family (geometry only: quick)


@pytest.fixture(scope="module")
def scenes():
    return {family: sf.family_scenes(family, SCENES, seed=3) for family in sf.FAMILIES}


def _floor(obstacles):
    """Obstacles the platform meets (bottom below its top)."""
    out = []
    for o in obstacles:
        half = o["radius"] if o["type"] == "sphere" else (o.get("height") or o.get("size", [0, 0, 0])[2]) / 2
        if o["center"][2] - half < sf.PLATFORM_TOP_M:
            out.append(o)
    return out


def _start(scene):
    x, y, heading = scene.data["start_q"][:3]
    return x, y, heading


def test_same_seed_family_index_same_scene_and_seeds_differ():
    a, b = sf.family_scene("dense", 5, 2), sf.family_scene("dense", 5, 2)
    assert a.data == b.data and a.name == "dense-5-0002"
    assert sf.family_scene("dense", 6, 2).data != a.data
    assert sf.family_scene("dense", 5, 3).data != a.data
    # a scene does not depend on the scenes drawn before it
    assert sf.family_scenes("between", 4, seed=5)[3].data == sf.family_scene("between", 5, 3).data


def test_surface_distance_against_closed_forms():
    sphere = {"type": "sphere", "center": [1, 0, 1], "radius": 0.2}
    assert sf.surface_distance(sphere, [[1, 0, 1.5]])[0] == pytest.approx(0.3)
    cyl = {"type": "cylinder", "center": [0, 0, 0.1], "radius": 0.2, "height": 0.2}
    d = sf.surface_distance(cyl, [[0.5, 0, 0.1], [0, 0, 0.5], [0.5, 0, 0.6], [0, 0, 0.1]])
    assert d == pytest.approx([0.3, 0.3, math.hypot(0.3, 0.4), -0.1])
    box = {"type": "box", "center": [0, 0, 0.5], "size": [2.0, 0.4, 1.0], "yaw": math.pi / 2}
    # turned a quarter: 0.2 m half-extent along x, 1 m along y
    d = sf.surface_distance(box, [[0.5, 0, 0.5], [0, 1.5, 0.5], [0.5, 1.5, 1.5], [0, 0, 0.5]])
    assert d == pytest.approx([0.3, 0.5, math.sqrt(0.3**2 + 0.5**2 + 0.5**2), -0.2])


@pytest.mark.parametrize("family", list(sf.FAMILIES))
def test_goal_clears_every_surface_and_start_box_is_clear(scenes, family):
    for scene in scenes[family]:
        obstacles = scene.data["obstacles"]
        assert sf.min_surface_distance(obstacles, [scene.data["goal"]]) >= sf.GOAL_CLEARANCE_M, scene.name
        assert sf.min_surface_distance(obstacles, sf.platform_points(*_start(scene))) >= 0.1, scene.name
        assert 0.5 <= scene.data["goal"][2] <= 2.0  # the arm's band with the arm horizontal


@pytest.mark.parametrize("family", ["doorway", "wall_ahead", "dense", "between", "shelf", "corridor"])
def test_robot_can_turn_in_place_at_the_start(scenes, family):
    """Families whose docstring promises it: the 0.43 m turning disc clears the floor obstacles
    at the start by >= 0.1 m (wall_ahead: by the 0.12 m its construction states)."""
    for scene in scenes[family]:
        x, y, _ = _start(scene)
        clearance = sf.min_surface_distance(_floor(scene.data["obstacles"]), sf.turning_circle_points(x, y))
        assert clearance >= (0.12 - 1e-6 if family == "wall_ahead" else 0.1), scene.name


def test_scenes_without_boxes_are_valid_scenarios(scenes):
    for family, items in scenes.items():
        for scene in items:
            if not sf.uses_boxes(scene.data):
                parsed = parse_scenario(scene.data, source=scene.name)
                case = parsed.case("sweep")
                assert case.control_limits and case.online_scaling and case.disturbance and case.noise
            elif sf.boxes_supported():
                parse_scenario(scene.data, source=scene.name)


def test_doorway_width_and_no_other_way_through(scenes):
    for scene in scenes["doorway"]:
        posts = np.array([o["center"][:2] for o in scene.data["obstacles"]])
        axis = np.linalg.svd(posts - posts.mean(0))[2][0]  # the wall's direction
        along = np.sort(posts @ axis)
        gaps = np.diff(along) - 2 * sf.POST_RADIUS_M
        door = gaps.max()
        assert 0.85 - 1e-6 <= door <= 1.1 + 1e-6 and door == pytest.approx(scene.info["door_width_m"])
        assert np.sort(gaps)[-2] < 0.4 - 0.2  # every other gap is far narrower than the box


def test_wall_ahead_is_055_m_ahead_and_the_goal_behind(scenes):
    for scene in scenes["wall_ahead"]:
        x, y, heading = _start(scene)
        ahead = np.array([math.cos(heading), math.sin(heading), 0.0])
        ray = np.array([x, y, 0.1]) + np.outer(np.linspace(0.0, 1.0, 1001), ahead)
        hits = [sf.min_surface_distance(scene.data["obstacles"], p) <= 1e-3 for p in ray]
        assert np.linspace(0.0, 1.0, 1001)[hits.index(True)] == pytest.approx(0.55, abs=2e-3)
        behind = -(np.array(scene.data["goal"][:2]) - (x, y)) @ ahead[:2]
        assert 2.0 - 0.5 <= behind <= 3.0 + 1e-9


def test_dense_counts_and_spacing(scenes):
    for scene in scenes["dense"]:
        obstacles = scene.data["obstacles"]
        assert 11 <= len(obstacles) <= 16
        for i, a in enumerate(obstacles):
            for b in obstacles[i + 1 :]:
                d = math.dist(a["center"][:2], b["center"][:2]) - a["radius"] - b["radius"]
                assert d >= 0.9 - 1e-9


def test_between_two_spheres_with_the_bisector_plane_clear(scenes):
    for scene in scenes["between"]:
        a, b = scene.data["obstacles"]
        goal = np.array(scene.data["goal"])
        assert a["radius"] == b["radius"] == 0.2
        gap = math.dist(a["center"], b["center"]) - 0.4
        assert 0.4 - 1e-9 <= gap <= 0.6 + 1e-9
        assert np.allclose(goal, (np.array(a["center"]) + b["center"]) / 2)
        # the bisector plane: any point of it clears both surfaces by >= gap / 2
        u = np.array(b["center"]) - a["center"]
        u /= np.linalg.norm(u)
        v = np.cross(u, [0, 0, 1.0])
        grid = [
            goal + s * v + t * np.array([0, 0, 1.0]) for s in np.linspace(-1, 1, 21) for t in (-0.4, 0, 0.4)
        ]
        assert sf.min_surface_distance([a, b], grid) >= gap / 2 - 1e-9


def test_shelf_goal_has_a_clear_horizontal_arm_and_platform_pose(scenes):
    """The construction's reaching pose: the axle 0.7 m before the goal, facing it (the yaw of
    the target piece), arm horizontal at the goal's height: arm line and platform clear."""
    for scene in scenes["shelf"]:
        goal = np.array(scene.data["goal"])
        boxes = scene.data["obstacles"]
        # the target piece's boxes are the nearest; its yaw is the approach direction
        nearest = min(boxes, key=lambda o: math.dist(o["center"][:2], goal[:2]))
        ahead = np.array([math.cos(nearest["yaw"]), math.sin(nearest["yaw"]), 0.0])
        axle = goal - sf.ARM_REACH_M * ahead
        arm = [goal - t * ahead for t in np.linspace(0.0, 0.5, 26)]  # link 3, link 2
        assert sf.min_surface_distance(boxes, arm) >= sf.GOAL_CLEARANCE_M - 1e-6, scene.name
        platform = sf.platform_points(axle[0], axle[1], nearest["yaw"])
        assert sf.min_surface_distance(boxes, platform) >= 0.1, scene.name


@pytest.mark.parametrize("family", ["doorway", "corridor", "wall_ahead"])
def test_a_disc_of_the_box_width_finds_a_way(scenes, family):
    """A 5 cm grid search: a disc of radius 0.25 m (the box's half-width + 0.05 m) goes from the
    start to within 0.6 m of the goal between the floor obstacles (posts, or a wall box's corners)."""
    from mobmanip_planner.core.io.random_scenes import _disc_route_exists

    for scene in scenes[family]:
        discs = []
        for o in _floor(scene.data["obstacles"]):
            if o["type"] == "box":  # a wall box as discs along its length (radius: half its thickness)
                c, s = math.cos(o["yaw"]), math.sin(o["yaw"])
                sx, sy = o["size"][:2]
                for t in np.linspace(-sy / 2, sy / 2, int(sy / 0.05) + 1):
                    for u in np.linspace(-sx / 2 + sx / 4, sx / 2 - sx / 4, 2):
                        discs.append((o["center"][0] + c * u - s * t, o["center"][1] + s * u + c * t, sx / 4))
            else:
                discs.append((o["center"][0], o["center"][1], o["radius"]))
        x, y, _ = _start(scene)
        goal = np.array(scene.data["goal"][:2])
        assert _disc_route_exists(np.array([x, y]), goal, discs, 0.25), scene.name


def test_corridor_turn_at_the_corner_is_clear(scenes):
    for scene in scenes["corridor"]:
        phi, l1 = scene.info["turn_rad"], scene.info["corner_x_m"]
        corner = (l1 * math.cos(phi), l1 * math.sin(phi))
        clearance = sf.min_surface_distance(scene.data["obstacles"], sf.turning_circle_points(*corner))
        assert clearance >= 0.12 - 1e-6
        assert 1.1 <= scene.info["width_m"] <= 1.3


def _corners(box):
    c, s = math.cos(box["yaw"]), math.sin(box["yaw"])
    sx, sy, _ = box["size"]
    x, y, _ = box["center"]
    return [(x + c * u - s * v, y + s * u + c * v) for u in (-sx / 2, sx / 2) for v in (-sy / 2, sy / 2)]


def test_shelf_pieces_stand_at_least_1_m_apart(scenes):
    """Horizontal distance of the table's and the shelf's footprints (rectangles: the minimum is
    at a corner of one of them), a lower bound of their distance."""
    for scene in scenes["shelf"]:
        boxes = scene.data["obstacles"]
        n = scene.info["table_boxes"]
        table, unit = boxes[:n], boxes[n:]
        gaps = [
            sf.surface_distance(b, [[x, y, b["center"][2]] for x, y in _corners(a)]).min()
            for first, second in ((table, unit), (unit, table))
            for a in first
            for b in second
        ]
        assert min(gaps) >= 1.0, scene.name
