"""The planner node's parts without DDS: parameters -> settings, measurements -> the step's input,
the step's output -> messages, the status schedule (ros/planner_params.py, measurement.py,
conversions.py, control_loop.py). The node itself over DDS: test_ros_nodes.py."""

from types import SimpleNamespace

import numpy as np
import pytest
from conftest import Q0
from contract import command_of

from mobmanip_planner.core.planning.command import State
from mobmanip_planner.core.planning.step_io import Status, StepInput, StepOutput
from mobmanip_planner.ros.control_loop import ControlLoop, StatusSchedule
from mobmanip_planner.ros.conversions import (
    JOINT_NAMES,
    command_msgs,
    obstacle_input,
    planner_status_values,
    safe_controls,
    status_msgs,
)
from mobmanip_planner.ros.measurement import MeasurementStream
from mobmanip_planner.ros.params import ParameterError
from mobmanip_planner.ros.planner_params import (
    NUMBER_PARAMETERS,
    PlannerNodeSettings,
    declare_planner_parameters,
)


class FakeNode:
    """``declare_parameter`` as rclpy's, the value from ``overrides`` or the default."""

    def __init__(self, **overrides):
        self.overrides, self.declared = overrides, []

    def declare_parameter(self, name, default, descriptor):
        self.declared.append(name)
        return SimpleNamespace(value=self.overrides.get(name, default))


# --- parameters -> settings -------------------------------------------------------------------
def test_the_declared_defaults_are_the_settings_defaults():
    node = FakeNode()
    settings = declare_planner_parameters(node)
    assert settings == PlannerNodeSettings()
    for name, default, *_ in NUMBER_PARAMETERS:
        assert getattr(settings, name) == default
    assert {"scenario", "case", "robot", "world_frame", "base_from_odom", "max_obstacles"} <= set(
        node.declared
    )


def test_parameters_reach_the_supervision_and_the_plausibility(law):
    settings = declare_planner_parameters(
        FakeNode(state_timeout_s=0.5, resume_after_s=1.0, base_from_odom=True, control_rate_hz=50)
    )
    assert settings.control_rate_hz == 50.0 and settings.period_s == 0.02
    supervision = settings.supervision
    assert supervision.state_timeout_s == 0.5 and supervision.resume_after_s == 1.0
    assert supervision.source == "odom and joint_states"
    plausibility = settings.plausibility(law.model)
    assert plausibility.fresh_s == 0.5 and plausibility.max_speed == settings.max_speed


def test_a_parameter_out_of_range_is_refused_by_name():
    with pytest.raises(ParameterError, match="state_timeout_s"):
        declare_planner_parameters(FakeNode(state_timeout_s=50.0))


# --- measurements -> StepInput ----------------------------------------------------------------
@pytest.fixture
def stream(law):
    return MeasurementStream(PlannerNodeSettings().plausibility(law.model))


def test_no_measurement_yet_gives_none(stream):
    inp = StepInput(0.0, **stream.inputs(10.0))
    assert inp.measured is None and inp.stream_period_s is None and inp.refused == ""


def test_a_measurement_ages_and_the_stream_rate_is_measured_after_five(stream):
    for k in range(6):
        stream.joints(Q0, np.zeros(8), 1.0 + 0.1 * k, None)
    inputs = stream.inputs(1.8)
    assert inputs["measured"].age_s == pytest.approx(0.3)
    assert inputs["stream_period_s"] == pytest.approx(0.1)


def test_an_implausible_measurement_is_refused_and_the_last_good_one_kept(stream):
    stream.joints(Q0, np.zeros(8), 1.0, None)
    bad = Q0.copy()
    bad[6] = 99.0  # the prismatic joint far beyond its limit
    stream.joints(bad, np.zeros(8), 1.01, None)
    inputs = stream.inputs(1.02)
    np.testing.assert_array_equal(inputs["measured"].q, Q0)
    assert "implausible measurement: arm_joint2" in inputs["refused"]
    assert inputs["refused_age_s"] == pytest.approx(0.01)
    values = stream.values(1.02)
    assert values["measurements_ignored"] == "1" and "arm_joint2" in values["measurement_error"]
    assert stream.values(5.0)["measurement_error"] == ""  # shown for ERROR_SHOWN_S only


def test_with_odometry_the_base_comes_from_the_odometry_of_the_same_stamp(law):
    stream = MeasurementStream(PlannerNodeSettings().plausibility(law.model), base_from_odom=True)
    stream.joints(Q0[3:], np.zeros(5), 1.0, 10.0)
    assert stream.latest is None  # no odometry yet
    stream.odometry([1.0, 2.0, 0.5], [0.0, 0.0, 0.0], 1.0, 10.0)
    stream.odometry([1.1, 2.0, 0.5], [0.0, 0.0, 0.0], 1.05, 10.05)
    stream.joints(Q0[3:], np.zeros(5), 1.06, 10.0)
    np.testing.assert_array_equal(stream.latest.q[:3], [1.0, 2.0, 0.5])
    assert stream.age(1.2) == pytest.approx(0.15)  # the odometry's age when it is older


# --- StepOutput -> messages -------------------------------------------------------------------
def output(state=State.MOVING, reason="", q_ref=Q0):
    command = command_of(state, reason, u=np.arange(5.0), q_ref=q_ref)
    return StepOutput(command, Status(state, reason), goal=np.array([1.0, 2.0, 3.0]))


def test_the_commands_and_the_reference_of_a_step():
    u = np.arange(5.0)
    command, reference = command_msgs(output(), JOINT_NAMES, u, None)
    assert list(command.data) == list(u)
    assert list(reference.name) == list(JOINT_NAMES) and list(reference.position) == list(Q0)
    assert list(reference.effort) == [0.0, 0.0, 0.0, *u]  # no effort for the base coordinates
    nan_plan = np.full(8, np.nan)
    assert command_msgs(output(q_ref=nan_plan), JOINT_NAMES, u, None)[1] is None


def test_the_status_and_diagnostics_of_a_step():
    update = SimpleNamespace(
        specs=(1, 2),
        received=5,
        culled=2,
        capped=1,
        seconds=0.002,
        error="bad marker",
        skipped=(("a", 3, "CUBE"),),
    )
    values = planner_status_values(output().diagnostics, update, {"measurements_ignored": "0"}, True, {})
    assert values["reason"] == "bad marker"  # the obstacle error fills an empty reason
    assert values["obstacles_skipped"] == "a/3: CUBE"
    assert (
        values["obstacles"] == "2"
        and values["obstacles_culled"] == "2"
        and values["controls_clipped"] == "true"
    )
    status, array = status_msgs(State.FAULT, values, ("planner", "planner: diag"), "/ns/node", 1.5)
    assert status.message == "fault" and status.level == bytes([2]) and status.hardware_id == "/ns/node"
    assert array.status[0].name == "planner: diag" and array.header.stamp.sec == 1
    assert {kv.key: kv.value for kv in array.status[0].values} == values


def test_published_controls_are_finite_and_within_the_limits(law):
    lo, hi = law.model.u_min, law.model.u_max
    u, repaired, clipped = safe_controls([np.nan, 1e9, 0.0, 10.0, 0.0], np.ones(5), lo, hi)
    assert repaired and clipped and u[0] == 1.0 and u[1] == hi[1]
    u, repaired, clipped = safe_controls(None, None, lo, hi)
    assert repaired and np.all(u == np.clip(np.zeros(5), lo, hi))


def test_an_obstacle_update_becomes_the_steps_obstacles_keyed_by_marker():
    update = SimpleNamespace(specs=["a", "b"], obstacle_set="set", zone=0.4, keys=(("o", 1), ("o", 2)))
    inp = obstacle_input(update)
    assert inp.specs == ("a", "b") and inp.obstacle_set == "set" and inp.safety_zone_m == 0.4
    assert inp.keys == (("o", 1), ("o", 2))
    inp = obstacle_input(SimpleNamespace(specs=["a"], obstacle_set="set", zone=0.4, keys=()))
    assert inp.keys is None  # no keys: the planner tracks the obstacles by their geometry


# --- timing -----------------------------------------------------------------------------------
def test_the_status_is_due_on_a_change_when_forced_and_every_period():
    schedule = StatusSchedule(0.1)
    assert schedule.due(("moving", ""), 0.0)
    assert not schedule.due(("moving", ""), 0.05)
    assert schedule.due(("moving", ""), 0.05, force=True)
    assert schedule.due(("fault", "stale"), 0.06)
    assert schedule.due(("fault", "stale"), 0.2)
    schedule.changed()
    assert schedule.due(("fault", "stale"), 0.21)


def test_the_control_loop_says_when_it_is_stopping():
    loop = ControlLoop(0.01, lambda: None, SimpleNamespace(ok=lambda: True))
    assert not loop.stopping
    loop.stop()
    assert loop.stopping
