"""core/model/robot_file.py: robot files are checked key by key; held joints are baked into the URDF."""

import numpy as np
import pytest
import yaml

from mobmanip_planner.core.base.errors import InputError
from mobmanip_planner.core.model.paper_urdf import paper_robot_urdf
from mobmanip_planner.core.model.robot_file import RobotFile, hold_joints, parse_urdf_joints, urdf_for_adam

MINIMAL = {
    "urdf": "robot.urdf",
    "end_effector_link": "end_effector",
    "wheels": {"right": "wheel_right", "left": "wheel_left"},
    "joints": ["arm_joint1", "arm_joint2", "arm_joint3"],
}


def write(tmp_path, data):
    (tmp_path / "robot.urdf").write_text(paper_robot_urdf())
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_minimal_robot_file_is_read(tmp_path):
    rf = RobotFile.load(write(tmp_path, MINIMAL))
    assert rf.urdf_path == tmp_path / "robot.urdf"
    assert rf.task_joints == ("arm_joint1", "arm_joint2", "arm_joint3")
    assert rf.manipulability_joints == rf.joints


@pytest.mark.parametrize(
    "change, message",
    [
        ({"colour": "red"}, "unknown key"),
        ({"wheels": {"right": "wheel_right"}}, "wheels"),
        ({"task_joints": ["arm_joint1"]}, "task_joints"),
        ({"manipulability_joints": ["nope"]}, "manipulability_joints"),
        ({"collision": {"spheres": [{"link": "base_link"}]}}, "collision.spheres"),
    ],
)
def test_bad_robot_files_name_the_key(tmp_path, change, message):
    with pytest.raises(InputError, match=message):
        RobotFile.load(write(tmp_path, {**MINIMAL, **change}))


def test_missing_key_is_named(tmp_path):
    data = dict(MINIMAL)
    del data["end_effector_link"]
    with pytest.raises(InputError, match="end_effector_link"):
        RobotFile.load(write(tmp_path, data))


def test_held_revolute_joint_is_baked_into_its_origin():
    """arm_joint3 (about +y at (l2, 0, 0)) held at 0.4: a fixed joint whose origin rotation is
    R_y(0.4), the rest unchanged."""
    from mobmanip_planner.core.model.robot_file import floats, rpy_matrix

    held = hold_joints(paper_robot_urdf(), {"arm_joint3": 0.4})
    joint = parse_urdf_joints(held)["arm_joint3"]
    assert joint.kind == "fixed"
    import xml.etree.ElementTree as ET

    origin = next(j for j in ET.fromstring(held).findall("joint") if j.get("name") == "arm_joint3").find(
        "origin"
    )
    c, s = np.cos(0.4), np.sin(0.4)
    np.testing.assert_allclose(
        rpy_matrix(floats(origin.get("rpy"), (0, 0, 0))), [[c, 0, s], [0, 1, 0], [-s, 0, c]], atol=1e-15
    )
    assert parse_urdf_joints(held)["arm_joint1"].kind == "revolute"
    with pytest.raises(InputError, match="no joint"):
        hold_joints(paper_robot_urdf(), {"no_such_joint": 0.0})


def test_urdf_for_adam_drops_transmissions_and_completes_inertials():
    text = (
        '<robot name="r"><link name="a"><inertial><mass value="1"/>'
        '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
        '<transmission name="t"/></robot>'
    )
    out = urdf_for_adam(text)
    assert "transmission" not in out and '<origin xyz="0 0 0" rpy="0 0 0"' in out
