"""The paper robot's URDF (generated from config/paper_robot.yaml) against the model, read by
an independent URDF library (yourdfpy): forward kinematics equal f(q) of Sec. 4."""

import casadi as ca
import numpy as np
import pytest

yourdfpy = pytest.importorskip("yourdfpy")

from mobmanip_planner.core.model.paper_robot import PaperRobot  # noqa: E402
from mobmanip_planner.core.model.paper_urdf import paper_robot_urdf  # noqa: E402
from frames import planar  # noqa: E402

ARM_JOINTS = ("wheel_right", "wheel_left", "arm_joint1", "arm_joint2", "arm_joint3")


@pytest.fixture
def rng():
    return np.random.default_rng(20161)


@pytest.fixture(scope="module")
def urdf(tmp_path_factory):
    path = tmp_path_factory.mktemp("urdf") / "paper_robot.urdf"
    path.write_text(paper_robot_urdf())
    return yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)


def test_urdf_root_names_and_end_effector_link(urdf):
    assert urdf.base_link == "base_link"
    assert tuple(urdf.actuated_joint_names) == ARM_JOINTS
    assert "end_effector" in urdf.link_map


def test_urdf_forward_kinematics_equals_f_of_q(urdf, rng):
    """At 200 random configurations (joint limits respected) yourdfpy's world -> end_effector
    (the planar base pose composed with base_link -> end_effector) equals f(q)."""
    model = PaperRobot()
    q_sym = ca.SX.sym("q", model.n)
    f_of_q = ca.Function("f", [q_sym], [model.end_effector(q_sym)])
    lo = np.where(np.isfinite(model.q_min), model.q_min, -4.0)
    hi = np.where(np.isfinite(model.q_max), model.q_max, 4.0)
    worst = 0.0
    for _ in range(200):
        q = rng.uniform(lo, hi)
        urdf.update_cfg(dict(zip(ARM_JOINTS, q[3:])))
        p_W = (planar(q) @ urdf.get_transform("end_effector", "base_link"))[:3, 3]
        f = np.array(f_of_q(q)).ravel()
        worst = max(worst, float(np.max(np.abs(p_W - f))))
    assert worst < 1e-12, f"max |FK_urdf - f(q)| = {worst:.3e} m"


def test_urdf_wheels_sit_on_the_floor_at_the_model_track(urdf):
    p = PaperRobot().params
    for name, side in (("wheel_right_link", -1), ("wheel_left_link", 1)):
        np.testing.assert_allclose(
            urdf.get_transform(name, "base_link")[:3, 3], [0.0, side * p.a, p.r], atol=1e-15
        )
