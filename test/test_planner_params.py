"""ros/planner_params.py: the planner node's parameters read once into settings, and what the
node builds from them (its case, supervision and plausibility checks)."""

import numpy as np
import pytest

pytest.importorskip("rclpy")

from fake_node import FakeNode  # noqa: E402

from mobmanip_planner.core.io.scenario import load_scenario  # noqa: E402
from mobmanip_planner.ros.params import ParameterError  # noqa: E402
from mobmanip_planner.ros.planner_params import (  # noqa: E402
    NUMBER_PARAMETERS,
    PlannerNodeSettings,
    StatusFields,
    declare_planner_parameters,
    node_case,
)


def test_without_parameters_the_settings_are_the_declared_defaults():
    node = FakeNode()
    assert declare_planner_parameters(node) == PlannerNodeSettings()
    numbers = {name for name, *_ in NUMBER_PARAMETERS}
    assert numbers | {"scenario", "case", "robot", "world_frame"} <= set(node.descriptors)
    assert node.descriptors["control_rate_hz"].description.endswith("[1, 1000] Hz")
    assert [(r.from_value, r.to_value) for r in node.descriptors["realtime_priority"].integer_range] == [
        (0, 99)
    ]


def test_parameters_given_replace_the_defaults_and_a_bad_one_is_refused():
    node = FakeNode(case="sim3", control_rate_hz=50, base_from_odom=True, max_obstacles=7)
    settings = declare_planner_parameters(node)
    assert (settings.case_name, settings.control_rate_hz, settings.max_obstacles) == ("sim3", 50.0, 7)
    assert settings.period_s == pytest.approx(0.02)
    with pytest.raises(ParameterError, match="'state_timeout_s' = 20 is outside"):
        declare_planner_parameters(FakeNode(state_timeout_s=20.0))


def test_the_supervision_names_the_measured_source():
    settings = PlannerNodeSettings(state_timeout_s=0.5, resume_after_s=1.0)
    assert (settings.supervision.state_timeout_s, settings.supervision.resume_after_s) == (0.5, 1.0)
    assert settings.supervision.source == "/joint_states"
    assert PlannerNodeSettings(base_from_odom=True).supervision.source == "odom and joint_states"


def test_the_plausibility_checks_use_the_models_limits_with_the_margin(robot):
    check = PlannerNodeSettings(limit_margin=0.2, max_speed=3.0, state_timeout_s=0.1).plausibility(robot)
    assert check.names == tuple(robot.joint_names) and check.max_speed == 3.0
    assert check.fresh_s == 0.5  # never fresher than half a second
    finite = np.isfinite(robot.q_min)
    np.testing.assert_allclose(check.lo[finite], np.asarray(robot.q_min)[finite] - 0.2)


def test_the_node_runs_the_case_at_its_own_rate_with_a_plant_step_of_at_most_one_period():
    case = load_scenario(None).case("sim2")
    fast = node_case(PlannerNodeSettings(control_rate_hz=1000.0), case)
    assert fast.control_rate_hz == 1000.0 and fast.plant_step_s == min(case.plant_step_s, 1e-3)
    slow = node_case(PlannerNodeSettings(control_rate_hz=1.0), case)
    assert slow.plant_step_s == case.plant_step_s and slow.name == case.name


def test_status_fields_before_a_first_command_are_unknown():
    fields = StatusFields("idle")
    assert fields.reason == "" and np.isnan(fields.error_norm) and np.isnan(fields.gains[1])
    assert fields.state == "idle" and np.isnan(fields.min_clearance)
