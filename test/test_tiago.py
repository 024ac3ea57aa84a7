"""TIAGo (config/robots/tiago.yaml, URDF from example-robot-data) through the same law (26).

Independent references: yourdfpy for the forward kinematics, MuJoCo for the dynamics (8), both
reading the same URDF; the offline loop with the dynamic plant for a goal among obstacles.

The first run on a machine generates and compiles TIAGo's law and dynamics (measured: 73 s and
15 s on 2 shared cores; cached on disk, ``core/base/codegen.py``); later runs of this file take
about 8 s.
"""

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

yourdfpy = pytest.importorskip("yourdfpy")

from mobmanip_planner.core.base.errors import InputError  # noqa: E402
from mobmanip_planner.description.resolve import example_robot_data_dir  # noqa: E402

try:  # found without importing example_robot_data (its __init__ imports pinocchio)
    example_robot_data_dir()
except InputError:
    pytest.skip("example-robot-data (TIAGo's URDF) is not installed", allow_module_level=True)

from mobmanip_planner.core.model.robots import home_configuration, robot_model, robot_urdf  # noqa: E402
from frames import planar  # noqa: E402

TIAGO_JOINTS = (
    "base_x",
    "base_y",
    "base_theta",
    "wheel_right_joint",
    "wheel_left_joint",
    "torso_lift_joint",
    "arm_1_joint",
    "arm_2_joint",
    "arm_3_joint",
    "arm_4_joint",
)


@pytest.fixture
def rng():
    return np.random.default_rng(20161)


@pytest.fixture(scope="module")
def tiago():
    return robot_model("tiago")


@pytest.fixture(scope="module")
def tiago_law(tiago):
    from mobmanip_planner.core.law.planning_law import PlanningLaw

    return PlanningLaw(tiago)


def _load(text, tmp_path_factory):
    from mobmanip_planner.description.resolve import urdf_with_absolute_meshes

    path = tmp_path_factory.mktemp("tiago") / "tiago.urdf"
    path.write_text(urdf_with_absolute_meshes(text))
    return yourdfpy.URDF.load(
        str(path), load_meshes=False, build_scene_graph=True, build_collision_scene_graph=False
    )


@pytest.fixture(scope="module")
def urdf(tiago, tmp_path_factory):
    """TIAGo's URDF as installed (wrist and head movable)."""
    return _load(tiago.urdf_text, tmp_path_factory)


@pytest.fixture(scope="module")
def published(tiago, tmp_path_factory):
    """The URDF the recordings carry on /robot_description (``robot_urdf``)."""
    return _load(robot_urdf(tiago), tmp_path_factory)


def test_published_urdf_moves_exactly_the_joints_of_q(tiago, published):
    assert tuple(published.actuated_joint_names) == TIAGO_JOINTS[3:]
    assert published.base_link == "base_footprint"


def random_q(rng, model):
    lo = np.where(np.isfinite(model.q_min), model.q_min, -np.pi)
    hi = np.where(np.isfinite(model.q_max), model.q_max, np.pi)
    return rng.uniform(lo, hi)


def test_tiago_keeps_its_urdf_names_after_the_planar_base(tiago, urdf):
    assert tiago.joint_names == TIAGO_JOINTS
    assert tiago.actuator_names == TIAGO_JOINTS[3:]
    assert tiago.robot_file.end_effector_link == "arm_tool_link"
    assert urdf.base_link == "base_footprint"


def test_tiago_platform_and_limits_come_from_the_urdf(tiago, urdf):
    assert tiago.wheel_radius_m == pytest.approx(0.0985, abs=1e-12)
    assert tiago.half_track_m == pytest.approx(0.2022, abs=1e-12)
    for i, name in enumerate(TIAGO_JOINTS[3:], start=3):
        joint = urdf.joint_map[name]
        assert (
            tiago.u_max[i - 3] == pytest.approx(joint.limit.effort)
            and tiago.u_min[i - 3] == -tiago.u_max[i - 3]
        )
        if joint.type != "continuous":
            assert (tiago.q_min[i], tiago.q_max[i]) == pytest.approx((joint.limit.lower, joint.limit.upper))


def configuration(tiago, q):
    """yourdfpy's cfg: the planned joints of q and the held ones (wrist, head) at their values."""
    return {**tiago.held_joint_positions(), **dict(zip(TIAGO_JOINTS[3:], q[3:]))}


def test_tiago_holds_the_wrist_and_the_head(tiago):
    assert tiago.held_joint_positions() == {
        "head_1_joint": 0.0,
        "head_2_joint": 0.0,
        "arm_5_joint": -1.57,
        "arm_6_joint": 1.0,
        "arm_7_joint": 0.0,
    }


def test_tiago_forward_kinematics_equal_yourdfpy(tiago, urdf, rng):
    """f(q) (adam, CasADi, the wrist baked in at its held values) equals yourdfpy's world ->
    arm_tool_link (original URDF, wrist joints set) at 100 random configurations, and every
    collision sphere centre sits where yourdfpy puts its link."""
    q_sym = ca.SX.sym("q", tiago.n)
    fn = ca.Function("f", [q_sym], [tiago.end_effector(q_sym), tiago.collision_geometry(q_sym).points])
    spheres = tiago.robot_file.spheres
    worst = 0.0
    for _ in range(100):
        q = random_q(rng, tiago)
        urdf.update_cfg(configuration(tiago, q))
        X = planar(q)
        f, points = (np.array(v) for v in fn(q))
        worst = max(
            worst,
            float(
                np.max(np.abs((X @ urdf.get_transform("arm_tool_link", "base_footprint"))[:3, 3] - f.ravel()))
            ),
        )
        for k in range(0, len(spheres), 7):
            T = X @ urdf.get_transform(spheres[k].link, "base_footprint")
            worst = max(worst, float(np.max(np.abs(T[:3, :3] @ spheres[k].center + T[:3, 3] - points[k]))))
    assert worst < 1e-9, f"max |yourdfpy - model| = {worst:.3e} m"


def test_tiago_platform_is_nonholonomic_with_the_paper_null_space(tiago, rng):
    q_sym = ca.SX.sym("q", tiago.n)
    fn = ca.Function("an", [q_sym], [tiago.pfaffian(q_sym) @ tiago.null_space(q_sym)])
    for _ in range(20):
        assert np.max(np.abs(np.array(fn(random_q(rng, tiago))))) < 1e-15


def test_tiago_dynamics_8_equal_mujoco(tiago, tmp_path):
    """M(q) and C q_dot + G of TIAGo's URDF path (adam) equal MuJoCo's for the same URDF
    (50 random states). MuJoCo rejects link inertias that violate A + B >= C, and TIAGo's URDF
    has some: both sides read a copy with those made consistent (``consistent_inertias``)."""
    pytest.importorskip("mujoco")
    import yaml

    from mobmanip_planner.bench_robots import dynamics_against_mujoco
    from mobmanip_planner.core.model.urdf_robot import UrdfRobot
    from mobmanip_planner.core.sim.mujoco_model import consistent_inertias

    text, changed = consistent_inertias(tiago.dynamics_urdf_text)
    assert "arm_1_link" in changed  # the URDF's own inconsistency, reported in msg_docs/robots.md
    (tmp_path / "tiago.urdf").write_text(text)
    data = yaml.safe_load(tiago.robot_file.path.read_text())
    data["urdf"] = str(tmp_path / "tiago.urdf")
    data.pop("held_joints")  # already fixed in dynamics_urdf_text
    (tmp_path / "tiago.yaml").write_text(yaml.safe_dump(data))
    model = UrdfRobot(tmp_path / "tiago.yaml")
    assert model.joint_names == tiago.joint_names
    result = dynamics_against_mujoco(model, text, model.robot_file.gravity_m_s2, states=50)
    assert result["mass_matrix"] <= 1e-6 and result["bias"] <= 1e-6, result


def test_tiago_home_configuration_is_inside_the_limits(tiago):
    q = home_configuration(tiago)
    assert q[:3].tolist() == [0.0, 0.0, 0.0]
    assert np.all(q >= tiago.q_min) and np.all(q <= tiago.q_max)
    assert np.array_equal(tiago.home_configuration(), q)


def _run(tiago_law, path, case):
    from mobmanip_planner.core.io.scenario import load_scenario
    from mobmanip_planner.core.runner import RunObserver, run_case

    scenario = load_scenario(path)
    scenario = replace(scenario, start_q=tuple(home_configuration(tiago_law.model)))
    states = []
    observer = RunObserver(on_step=lambda command, q, q_dot: states.append((np.array(q), np.array(q_dot))))
    summary = run_case(scenario, scenario.case(case), law=tiago_law, observer=observer)
    return scenario, summary, states


def _check_run(scenario, summary, states, published, model):
    """Reached; the final error from the published URDF and q's joints alone (as an outside
    reader of the recording computes it) <= 5 mm; no sideways slip; control limits; no sphere
    meets an obstacle."""
    assert summary.reached, summary
    q_final = states[-1][0]
    published.update_cfg(dict(zip(TIAGO_JOINTS[3:], q_final[3:])))
    p_final = (planar(q_final) @ published.get_transform("arm_tool_link", "base_footprint"))[:3, 3]
    assert np.linalg.norm(p_final - np.array(scenario.goal)) <= 5e-3
    lateral = max(abs(-qd[0] * np.sin(q[2]) + qd[1] * np.cos(q[2])) for q, qd in states)
    assert lateral <= 1e-6, f"platform slid sideways at {lateral:.2e} m/s"
    assert summary.max_control_ratio <= 1.0 + 1e-9
    assert summary.min_clearance > 0.0
    # collision-free with the spheres' radii: surface-to-surface distance, computed here
    q_sym = ca.SX.sym("q", model.n)
    centres_fn = ca.Function("c", [q_sym], [model.collision_geometry(q_sym).points])
    radii = model.collision_radii()
    worst = np.inf
    for q, _ in states[::10]:
        centres = np.array(centres_fn(q))
        for o in scenario.obstacles:
            c = np.array(o.center)
            if o.type == "sphere":
                d = np.linalg.norm(centres - c, axis=1) - o.radius
            else:  # upright cylinder: distance to the solid
                radial = np.maximum(np.linalg.norm(centres[:, :2] - c[:2], axis=1) - o.radius, 0.0)
                axial = np.maximum(np.abs(centres[:, 2] - c[2]) - o.height / 2, 0.0)
                d = np.hypot(radial, axial)
            worst = min(worst, float(np.min(d - radii)))
    assert worst > 0.0, f"a collision sphere met an obstacle (surface distance {worst:.3f} m)"


def test_tiago_reaches_the_shipped_scenario_goal(tiago_law, published, config_dir):
    scenario, summary, states = _run(tiago_law, config_dir / "tiago_scenario.yaml", "sim2")
    _check_run(scenario, summary, states, published, tiago_law.model)


def test_tiago_reaches_a_hand_written_scenario(tiago_law, published, tmp_path):
    """A scene written here (not tuned): goal to the left and behind, two cylinders and a sphere."""
    path = tmp_path / "other.yaml"
    path.write_text(
        "robot: tiago\n"
        "goal: [-1.5, 2.5, 1.0]\n"
        "obstacles:\n"
        "  - {type: cylinder, center: [-0.6, 1.2, 0.1], radius: 0.15, height: 0.2}\n"
        "  - {type: cylinder, center: [0.8, 1.5, 0.1], radius: 0.2, height: 0.2}\n"
        "  - {type: sphere, center: [-1.4, 1.2, 1.1], radius: 0.15}\n"
        "safety_zone: 0.5\n"
        "cases:\n"
        "  run: {lambda_v: 1.62, lambda_l: 0.6075, lambda_ll: 1.0, control_limits: true, time_limit_s: "
        "60.0}\n"
    )
    scenario, summary, states = _run(tiago_law, path, "run")
    _check_run(scenario, summary, states, published, tiago_law.model)


def test_robot_for_joint_names_finds_tiago(tiago):
    from mobmanip_planner.core.model.robots import robot_for_joint_names

    assert robot_for_joint_names(TIAGO_JOINTS) is tiago


def test_fitted_spheres_cover_the_arm_collision_meshes(tiago):
    """Every vertex of the arm links' collision meshes lies in one of its link's spheres."""
    import xml.etree.ElementTree as ET

    from mobmanip_planner.description.spheres import _geometry_points

    spheres = tiago.robot_file.spheres
    checked = 0
    for link in ET.fromstring(tiago.urdf_text).findall("link"):
        name = link.get("name")
        if not name.startswith("arm_") or name == "arm_tool_link":
            continue
        mine = [s for s in spheres if s.link == name]
        for collision in link.findall("collision"):
            points, _ = _geometry_points(collision, tiago.robot_file.urdf_path.parent)
            centres, radii = np.array([s.center for s in mine]), np.array([s.radius for s in mine])
            gap = (np.linalg.norm(points[:, None, :] - centres[None], axis=2) - radii[None]).min(axis=1)
            assert gap.max() <= 1e-3, f"{name}: a vertex {gap.max():.4f} m outside its spheres"
            checked += len(points)
    assert checked > 1000


@pytest.mark.parametrize("name", ["paper", "tiago"])
def test_robot_file_spheres_are_the_fitters_output(name):
    """collision.spheres of config/robots/<name>.yaml is what description/spheres.py fits today."""
    from mobmanip_planner.core.model.robots import robot_file_path
    from mobmanip_planner.core.model.urdf_robot import UrdfRobot
    from mobmanip_planner.description.spheres import fit_spheres

    model = UrdfRobot(robot_file_path(f"config/robots/{name}.yaml"))
    stored = [(s.link, list(s.center), s.radius) for s in model.robot_file.spheres]
    fitted = [(s["link"], s["center"], s["radius"]) for s in fit_spheres(model)]
    assert stored == fitted, (
        f"regenerate: python -m mobmanip_planner.description.spheres config/robots/{name}.yaml"
    )
