"""core/model/robots.py: a scenario's ``robot`` -> a RobotModel, its home posture and URDF."""

import numpy as np
import pytest

from mobmanip_planner.core.base.errors import InputError
from mobmanip_planner.core.model.paper_robot import PaperRobot
from mobmanip_planner.core.model.robots import (
    home_configuration,
    robot_file_path,
    robot_for_joint_names,
    robot_model,
    robot_names,
    robot_urdf,
)
from mobmanip_planner.core.model.urdf_robot import UrdfRobot


def test_paper_is_the_hand_written_model_once_per_process():
    assert isinstance(robot_model("paper"), PaperRobot)
    assert robot_model("paper") is robot_model("paper")
    assert robot_file_path("paper") is None
    assert {"paper", "tiago"} <= set(robot_names())


def test_home_configurations():
    np.testing.assert_array_equal(home_configuration(PaperRobot()), [0, 0, 0, 0, 0, 0.0, 0.5, 0.3])
    model = UrdfRobot(robot_file_path("config/robots/paper.yaml"))
    np.testing.assert_array_equal(home_configuration(model), [0, 0, 0, 0, 0, 0.0, 0.5, 0.3])


def test_unknown_robot_and_missing_file_are_input_errors():
    with pytest.raises(InputError, match="unknown robot"):
        robot_model("no_such_robot")
    with pytest.raises(InputError, match="no such robot file"):
        robot_model("missing/robot.yaml")


def test_robot_for_joint_names_finds_the_paper_robot():
    assert isinstance(robot_for_joint_names(PaperRobot.joint_names), PaperRobot)
    assert robot_for_joint_names(("base_x", "no_such_joint")) is None


def test_robot_urdf_of_the_paper_robot_is_the_generated_one():
    from mobmanip_planner.core.model.paper_urdf import paper_robot_urdf

    assert robot_urdf(PaperRobot()) == paper_robot_urdf()
