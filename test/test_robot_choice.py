"""ros/robot_choice.py: the one rule for where the plant and the planner start."""

from types import SimpleNamespace

import numpy as np
import pytest

from mobmanip_planner.core.base.errors import InputError
from mobmanip_planner.core.io.scenario import load_scenario
from mobmanip_planner.core.model.robots import home_configuration, robot_model
from mobmanip_planner.ros.robot_choice import start_configuration


@pytest.fixture(scope="module")
def tiago():
    try:
        return robot_model("tiago")
    except InputError as exc:
        pytest.skip(f"TIAGo is not available: {exc}")


def test_the_scenarios_robot_starts_at_the_scenarios_start(robot):
    scenario = load_scenario(None)
    q = start_configuration(scenario, "", robot)
    np.testing.assert_array_equal(q, scenario.start_configuration(robot))
    np.testing.assert_array_equal(start_configuration(scenario, "paper", robot), q)  # named alike


def test_tiago_by_parameter_alone_starts_at_its_home_at_the_origin(tiago):
    scenario = load_scenario(None)  # the paper robot's scenario, 8 start values
    q = start_configuration(scenario, "tiago", tiago)
    assert q.shape == (tiago.n,) and tiago.n != len(scenario.start_q)
    np.testing.assert_array_equal(q, home_configuration(tiago))
    np.testing.assert_array_equal(q[:3], [0.0, 0.0, 0.0])  # at the world origin, heading +x


def test_a_start_of_the_wrong_size_names_both_counts():
    scenario = SimpleNamespace(robot="paper", start_configuration=lambda model: [0.0] * 8)
    model = SimpleNamespace(n=3, joint_names=("x", "y", "theta"))
    with pytest.raises(ValueError, match=r"start_q has 8 values, robot paper has 3 joints \(x, y, theta\)"):
        start_configuration(scenario, "", model)
