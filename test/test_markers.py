"""Markers: obstacle encoding round trip through MCAP, validation, DELETE/DELETEALL, robot geometry."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import GOAL, Q0

from mobmanip_planner.core.io.scenario import ObstacleSpec, load_scenario
from mobmanip_planner.recording import MarkerSpec, RunRecorder, read_run
from mobmanip_planner.visual.robot_markers import robot_markers, sphere_robot_markers
from mobmanip_planner.visual.markers import (
    COLORS,
    ROBOT_IDS,
    _rotate,
    apply_marker_array,
    obstacle_markers,
    obstacles_from_markers,
    read_obstacle_markers,
)

REVOLUTION = ObstacleSpec(
    type="revolution", center=(3.0, -1.0, 0.0), profile=((0.0, 0.2), (0.5, 0.1), (1.0, 0.3))
)


@pytest.fixture(scope="module")
def paper(config_dir):
    return load_scenario(config_dir / "paper_scenario.yaml")


def by_key(markers):
    return {(m.ns, m.id): m for m in markers}


def test_obstacle_markers_encode_shapes_and_zones(paper):
    ms = by_key(obstacle_markers(paper.obstacles, paper.safety_zone))
    assert len(ms) == 12
    cyl, sph = ms[("obstacles", 0)], ms[("obstacles", 4)]
    assert (
        cyl.type == "cylinder"
        and tuple(cyl.scale) == (0.5, 0.5, 0.2)
        and tuple(cyl.position) == (0.7, 0.4, 0.1)
    )
    assert tuple(cyl.orientation_xyzw) == (0.0, 0.0, 0.0, 1.0)
    assert (
        sph.type == "sphere"
        and tuple(sph.scale) == (0.5, 0.5, 0.5)
        and tuple(sph.position) == (0.5, 1.3, 0.7)
    )
    zc, zs = ms[("safety_zones", 0)], ms[("safety_zones", 4)]
    assert zc.scale[:2] == (1.0, 1.0) and zc.scale[2] == pytest.approx(0.7) and zs.scale == (1.0, 1.0, 1.0)
    assert all(m.color_rgba[3] < 1 for m in ms.values())  # translucent
    assert zc.color_rgba == COLORS["safety_zone"]


@pytest.mark.parametrize("with_revolution", [False, True])
def test_obstacles_round_trip_through_mcap(tmp_path, paper, with_revolution):
    specs = list(paper.obstacles) + ([REVOLUTION] if with_revolution else [])
    with RunRecorder(tmp_path / "obstacles.mcap") as rec:
        rec.markers("/obstacles", 0.0, obstacle_markers(specs, paper.safety_zone))
    ((_, msg),) = read_run(tmp_path / "obstacles.mcap")["/obstacles"]
    assert msg.markers[0].header.frame_id == "world"
    back, zone = obstacles_from_markers(msg, world_frame="world")
    assert back == specs and zone == paper.safety_zone


def test_robot_markers_round_trip_and_keep_their_ids(tmp_path, law, paper):
    q1 = Q0.copy()
    q2 = np.array([1.0, 2.0, 0.3, 5.0, -2.0, 0.7, 1.2, 0.9])
    a = robot_markers(law, q1, GOAL, paper.obstacles, paper.safety_zone)
    b = robot_markers(law, q2, GOAL, paper.obstacles, paper.safety_zone, collision_points=True)
    keys_a = [(m.ns, m.id) for m in a]
    assert len(set(keys_a)) == len(keys_a)
    assert keys_a == [(m.ns, m.id) for m in b if m.ns != "collision_points"]
    with RunRecorder(tmp_path / "robot.mcap") as rec:
        rec.markers("/planner/robot_markers", 0.0, a)
        rec.markers("/planner/robot_markers", 0.1, b)
    msgs = read_run(tmp_path / "robot.mcap")["/planner/robot_markers"]
    assert [t for t, _ in msgs] == [0.0, 0.1]
    back, zone = obstacles_from_markers(msgs[1][1], namespaces=("obstacles", "safety_zones"))
    assert back == list(paper.obstacles) and zone == paper.safety_zone
    decoded = {(m.ns, m.id): m for m in msgs[1][1].markers}
    ee = decoded[("robot", ROBOT_IDS["end_effector"])].pose.position
    np.testing.assert_allclose([ee.x, ee.y, ee.z], law.kinematics(q2)[0], atol=1e-12)
    points = decoded[("collision_points", 0)].points
    assert len(points) == law.n_collision_points


def test_robot_geometry(law):
    q = np.array([0.5, -0.2, 0.8, 0.0, 0.0, -0.6, 1.1, 0.4])
    ms = by_key(robot_markers(law, q, None))
    p = law.model.params
    body = ms[("robot", ROBOT_IDS["platform"])]
    assert body.type == "cube" and body.scale == pytest.approx((0.56, 0.40, 0.25))
    assert _rotate(body.orientation_xyzw, (1, 0, 0)) == pytest.approx([np.cos(0.8), np.sin(0.8), 0])
    y_axis = np.array([-np.sin(0.8), np.cos(0.8), 0.0])
    for name, side in (("wheel_right", -1), ("wheel_left", 1)):
        w = ms[("robot", ROBOT_IDS[name])]
        axis = _rotate(w.orientation_xyzw, (0, 0, 1))
        assert abs(axis @ y_axis) == pytest.approx(1.0) and axis[2] == pytest.approx(0.0, abs=1e-12)
        assert np.asarray(w.position) == pytest.approx(
            [0.5 + side * p.a * y_axis[0], -0.2 + side * p.a * y_axis[1], p.r]
        )
        assert w.scale[:2] == pytest.approx((2 * p.r, 2 * p.r))
    f = law.kinematics(q)[0]
    link3 = ms[("robot", ROBOT_IDS["link3"])]
    tip = np.asarray(link3.position) + 0.5 * link3.scale[2] * _rotate(link3.orientation_xyzw, (0, 0, 1))
    assert tip == pytest.approx(f, abs=1e-12)
    assert link3.scale[2] == pytest.approx(p.l3)
    assert ms[("robot", ROBOT_IDS["link2"])].scale[2] == pytest.approx(p.l2)
    column = ms[("robot", ROBOT_IDS["column"])]
    assert column.scale[2] == pytest.approx(1.1 - p.body_z_m[1])
    assert np.asarray(ms[("robot", ROBOT_IDS["end_effector"])].position) == pytest.approx(f)
    # no goal: its marker is deleted so a viewer drops the old one
    assert ms[("goal", 0)].action == "delete"
    with_goal = by_key(robot_markers(law, q, GOAL))[("goal", 0)]
    assert tuple(with_goal.position) == tuple(GOAL) and with_goal.color_rgba != body.color_rgba


def _bad(marker, match):
    with pytest.raises(ValueError, match=match):
        obstacles_from_markers([marker])


@pytest.mark.parametrize(
    "change, reason",
    [
        (dict(type="sphere", scale=(0.5, 0.5, 0.4)), "equal x, y, z"),
        (dict(type="cylinder", scale=(0.5, 0.4, 0.2)), r"scale.x 0.5 != scale.y 0.4"),
        (dict(type="cylinder", scale=(-0.5, -0.5, 0.2)), "must be positive"),
        (dict(type="cylinder", scale=(0.5, 0.5, 0.0)), "height"),
        (dict(type="sphere", scale=(np.inf,) * 3), "not finite"),
        (dict(position=(0.0, np.nan, 0.0)), "not finite"),
        (dict(orientation_xyzw=(np.sin(0.2), 0.0, 0.0, np.cos(0.2))), "must be vertical"),
        (dict(type="arrow"), "ARROW is not an obstacle"),
        (dict(type="triangle_list", text="no profile"), "profile"),
        (dict(type="triangle_list", text='{"profile": [[0.1, 0.2], [0.5, 0.2]]}'), "start at h = 0"),
    ],
)
def test_malformed_markers_raise_with_their_id(change, reason):
    base = MarkerSpec(ns="obstacles", id=7, type="cylinder", position=(1.0, 2.0, 0.1), scale=(0.5, 0.5, 0.2))
    _bad(replace(base, **change), f"marker obstacles/7: .*{reason}")


def test_vertical_cylinders_may_be_yawed_and_zero_quaternions_are_identity():
    yawed = MarkerSpec(
        ns="o", id=1, type="cylinder", scale=(0.5, 0.5, 0.2), orientation_xyzw=(0, 0, 0.6, 0.8)
    )
    zero = replace(yawed, id=2, orientation_xyzw=(0, 0, 0, 0))
    specs, zone = obstacles_from_markers([yawed, zero])
    assert [s.type for s in specs] == ["cylinder", "cylinder"] and zone is None


def test_zone_validation(paper):
    ms = obstacle_markers(paper.obstacles, paper.safety_zone)
    ms[7] = replace(ms[7], scale=(1.2, 1.2, 1.2))  # the zone of obstacle 3, radius 0.6 instead of 0.5
    with pytest.raises(ValueError, match=r"marker safety_zones/\d: safety-zone radius .* differs"):
        obstacles_from_markers(ms)
    small = obstacle_markers(paper.obstacles[:1], 0.5)
    small[1] = replace(small[1], scale=(0.4, 0.4, 0.2))
    with pytest.raises(ValueError, match="does not exceed the radius 0.25"):
        obstacles_from_markers(small)
    other_frame = replace(obstacle_markers(paper.obstacles[:1], None)[0], frame_id="map")
    with pytest.raises(ValueError, match="marker obstacles/0: frame 'map'"):
        obstacles_from_markers([other_frame], world_frame="world")
    assert obstacles_from_markers([other_frame])[0] == [paper.obstacles[0]]


def test_delete_and_deleteall():
    def sphere(ns, i):
        return MarkerSpec(ns=ns, id=i, type="sphere", position=(i, 0, 0), scale=(0.2, 0.2, 0.2))

    state = apply_marker_array({}, [sphere("a", 0), sphere("a", 1), sphere("b", 0)])
    assert sorted(state) == [("a", 0), ("a", 1), ("b", 0)]
    after = apply_marker_array(state, [MarkerSpec(ns="a", id=1, type="sphere", action="delete")])
    assert sorted(after) == [("a", 0), ("b", 0)] and sorted(state) == [("a", 0), ("a", 1), ("b", 0)]
    # DELETEALL of a namespace, then new markers in the same array
    after = apply_marker_array(state, [MarkerSpec(ns="a", id=0, type="delete_all"), sphere("a", 5)])
    assert sorted(after) == [("a", 5), ("b", 0)]
    # DELETEALL with an empty ns clears everything
    assert apply_marker_array(state, [MarkerSpec(ns="", id=0, type="sphere", action="delete_all")]) == {}
    # deleting an unknown key is harmless; a modify replaces
    moved = replace(sphere("b", 0), position=(9, 9, 9))
    after = apply_marker_array(state, [MarkerSpec(ns="z", id=3, type="sphere", action=2), moved])
    specs, _ = obstacles_from_markers(after)
    assert [s.center for s in specs] == [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (9.0, 9.0, 9.0)]
    with pytest.raises(ValueError, match="marker a/0: unknown action 7"):
        apply_marker_array(state, [replace(sphere("a", 0), action=7)])


def test_replace_clears_an_earlier_set(paper, tmp_path):
    with RunRecorder(tmp_path / "o.mcap") as rec:
        rec.markers("/obstacles", 0.0, obstacle_markers(paper.obstacles, paper.safety_zone))
        rec.markers("/obstacles", 1.0, obstacle_markers(paper.obstacles[4:5], 0.6, replace=True))
    state = {}
    for _, msg in read_run(tmp_path / "o.mcap")["/obstacles"]:
        state = apply_marker_array(state, msg)
    assert sorted(state) == [("obstacles", 0), ("safety_zones", 0)]
    assert obstacles_from_markers(state) == ([paper.obstacles[4]], 0.6)


def test_rclpy_like_messages_are_read_by_duck_typing():
    def v3(x, y, z):
        return SimpleNamespace(x=x, y=y, z=z)

    def marker(ns, mid, mtype, pos, scale, action=0):
        return SimpleNamespace(
            header=SimpleNamespace(frame_id="world"),
            ns=ns,
            id=mid,
            type=mtype,
            action=action,
            pose=SimpleNamespace(position=v3(*pos), orientation=SimpleNamespace(x=0.0, y=0.0, z=0.0, w=1.0)),
            scale=v3(*scale),
            text="",
        )

    array = SimpleNamespace(
        markers=[
            marker("", 0, 3, (1.0, 1.0, 0.25), (0.6, 0.6, 0.5)),
            marker("", 1, 2, (2.0, 0.0, 1.0), (0.4, 0.4, 0.4)),
            marker("", 1, 2, (0, 0, 0), (0, 0, 0), action=2),
            marker("labels", 0, 9, (0, 0, 0), (0.1, 0.1, 0.1)),  # a TEXT label: ignored
        ]
    )
    specs, zone = obstacles_from_markers(array, world_frame="world")
    assert specs == [ObstacleSpec(type="cylinder", center=(1.0, 1.0, 0.25), radius=0.3, height=0.5)]
    assert zone is None
    with pytest.raises(ValueError, match="marker /4: .*equal x, y, z"):
        obstacles_from_markers([marker("", 4, 2, (0, 0, 0), (0.1, 0.2, 0.1))])


def test_revolution_solid_is_a_mesh_with_its_profile_and_a_cylinder_zone():
    ms = by_key(obstacle_markers([REVOLUTION], 0.5))
    mesh, zone = ms[("obstacles", 0)], ms[("safety_zones", 0)]
    assert mesh.type == "triangle_list" and tuple(mesh.position) == (3.0, -1.0, 0.0)
    assert mesh.text == '{"profile": [[0.0, 0.2], [0.5, 0.1], [1.0, 0.3]]}'
    assert len(mesh.points) % 3 == 0 and max(p[2] for p in mesh.points) == 1.0
    # the zone: bounding cylinder of the 0.2 m thick zone about the axis, centred at mid-height
    assert zone.type == "cylinder" and tuple(zone.position) == (3.0, -1.0, 0.5)
    assert zone.scale == pytest.approx((1.0, 1.0, 1.4))


def test_a_urdf_robot_is_drawn_by_its_box_and_collision_spheres(law):
    """Robots without the paper's stick drawing: the platform box and every collision point."""
    from types import SimpleNamespace

    import numpy as np

    q = np.array([1.0, 2.0, 0.3, 0.0, 0.0, 0.0, 0.8, 1.0])
    markers = sphere_robot_markers(law, q, (3.5, 2.0, 1.0))
    box = markers[0]
    assert box.type == "cube" and box.position[2] == law.model.platform_top_m() / 2
    spheres = [m for m in markers if m.type == "sphere_list"]
    assert sum(len(m.points) for m in spheres) == law.n_collision_points
    np.testing.assert_allclose(
        [m.position for m in markers if m.id == ROBOT_IDS["end_effector"]][0],
        law.kinematics(q)[0],
        atol=1e-12,
    )
    # robot_markers draws a model without paper parameters this way
    urdf_like = SimpleNamespace(
        **{
            k: getattr(law, k)
            for k in ("kinematics", "collision_points_only", "collision_body", "points_and_jacobians")
        }
    )
    urdf_like.model = SimpleNamespace(
        platform_box_m=law.model.platform_box_m, platform_top_m=law.model.platform_top_m
    )
    assert [m.type for m in robot_markers(urdf_like, q, None)][:1] == ["cube"]


BOXES = [
    ObstacleSpec(type="box", center=(1.0, 2.0, 0.75), size=(1.2, 0.8, 0.04), yaw=0.6),
    ObstacleSpec(type="box", center=(3.0, 0.0, 1.0), size=(0.1, 4.0, 2.0)),
]


def test_boxes_are_cubes_with_their_yaw_and_round_trip():
    ms = by_key(obstacle_markers(BOXES, 0.5))
    top, zone = ms[("obstacles", 0)], ms[("safety_zones", 0)]
    assert top.type == "cube" and tuple(top.scale) == (1.2, 0.8, 0.04)
    np.testing.assert_allclose(top.orientation_xyzw, (0, 0, np.sin(0.3), np.cos(0.3)))
    assert zone.type == "cube" and zone.scale == pytest.approx((1.2 + 0.96, 0.8 + 0.96, 0.04 + 0.96))
    specs, radius = obstacles_from_markers(list(ms.values()))
    assert radius == pytest.approx(0.5)
    assert [s.type for s in specs] == ["box", "box"]
    for back, spec in zip(specs, BOXES):
        np.testing.assert_allclose(back.center, spec.center)
        np.testing.assert_allclose(back.size, spec.size)
        assert back.yaw == pytest.approx(spec.yaw, abs=1e-12)


def test_a_cube_lying_on_its_side_is_an_upright_box_and_a_tilted_one_is_skipped():
    half = np.sqrt(0.5)
    rolled = MarkerSpec(ns="o", id=1, type="cube", scale=(1.0, 0.5, 0.1), orientation_xyzw=(half, 0, 0, half))
    tilted = replace(rolled, id=2, orientation_xyzw=(0.2, 0.0, 0.0, 0.98))
    result = read_obstacle_markers([rolled, tilted])
    (box,) = result.specs
    np.testing.assert_allclose(box.size, (1.0, 0.1, 0.5))  # its own z (0.1) lies along -y; y (0.5) is up
    assert box.yaw == pytest.approx(0.0, abs=1e-12)
    ((ns, mid, reason),) = result.skipped
    assert (ns, mid) == ("o", 2) and "tilts the box" in reason


def test_marker_array_with_one_unusable_marker_keeps_the_others(paper):
    ms = obstacle_markers(paper.obstacles, paper.safety_zone) + obstacle_markers(BOXES, None)[:1]
    ms[-1] = replace(ms[-1], ns="boxes")
    bad = [
        MarkerSpec(ns="junk", id=1, type="arrow", scale=(1.0, 0.1, 0.1)),
        MarkerSpec(ns="junk", id=2, type="sphere", scale=(0.2, 0.3, 0.2)),
        MarkerSpec(ns="junk", id=3, type="sphere", scale=(0.2, 0.2, 0.2), action=7),
        MarkerSpec(ns="junk", id=4, type="cylinder", scale=(0.2, 0.2, 0.2), frame_id="map"),
    ]
    result = read_obstacle_markers(bad[:2] + ms + bad[2:], world_frame="world")
    assert len(result.specs) == len(paper.obstacles) + 1 and result.safety_zone_m == paper.safety_zone
    assert result.keys[0] == ("boxes", 0) and len(result.keys) == len(result.specs)
    assert sorted((ns, i) for ns, i, _ in result.skipped) == [
        ("junk", 1),
        ("junk", 2),
        ("junk", 3),
        ("junk", 4),
    ]
    reasons = {i: r for _, i, r in result.skipped}
    assert "ARROW is not an obstacle" in reasons[1] and "equal x, y, z" in reasons[2]
    assert "unknown action 7" in reasons[3] and "frame 'map'" in reasons[4]
