"""core/model/paper_urdf.py: the paper robot's URDF from config/paper_robot.yaml (its forward
kinematics against yourdfpy: test_urdf.py; its dynamics against MuJoCo: test_mujoco_dynamics.py)."""

import xml.etree.ElementTree as ET

import pytest

from mobmanip_planner.core.model.paper_robot import PaperRobotParameters
from mobmanip_planner.core.model.paper_urdf import paper_robot_urdf, wheel_mass_kg
from mobmanip_planner.description.paper_urdf import installed_urdf_path


def test_installed_urdf_is_the_generated_one():
    assert installed_urdf_path().read_text() == paper_robot_urdf(), (
        "urdf/paper_robot.urdf is stale: python -m mobmanip_planner.description"
    )


def test_urdf_masses_add_up_to_the_models():
    p = PaperRobotParameters.from_yaml()
    total = sum(float(m.get("value")) for m in ET.fromstring(paper_robot_urdf(p)).iter("mass"))
    assert total == pytest.approx(p.platform_kg + p.link2_kg + p.link3_kg, abs=1e-12)


def test_wheel_disc_has_the_models_spin_inertia():
    p = PaperRobotParameters.from_yaml()
    assert wheel_mass_kg(p) * p.r**2 / 2 == pytest.approx(p.wheel_spin_kgm2, rel=1e-15)


def test_urdf_has_the_contract_names():
    root = ET.fromstring(paper_robot_urdf())
    movable = [j.get("name") for j in root.findall("joint") if j.get("type") != "fixed"]
    assert movable == ["wheel_right", "wheel_left", "arm_joint1", "arm_joint2", "arm_joint3"]
    assert {link.get("name") for link in root.findall("link")} >= {"base_link", "end_effector"}


def test_too_heavy_wheels_are_refused():
    from dataclasses import replace

    p = PaperRobotParameters.from_yaml()
    with pytest.raises(ValueError, match="wheels"):
        paper_robot_urdf(replace(p, platform_yaw_kgm2=0.01))
