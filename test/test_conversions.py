"""ros/conversions.py: messages <-> core types, and a StepOutput -> messages, without DDS."""

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("rclpy")

from builtin_interfaces.msg import Time  # noqa: E402
from geometry_msgs.msg import PointStamped  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from mobmanip_planner.core.planning.command import State  # noqa: E402
from mobmanip_planner.ros import conversions as cv  # noqa: E402


def test_time_msg_splits_seconds_and_never_goes_negative():
    assert (cv.time_msg(1.25).sec, cv.time_msg(1.25).nanosec) == (1, 250_000_000)
    assert (cv.time_msg(-3.0).sec, cv.time_msg(-3.0).nanosec) == (0, 0)
    assert cv.point_stamped_msg([1, 2, 3], "world", Time(sec=7)).header.stamp.sec == 7


def test_a_joint_state_is_read_in_the_contract_order_whatever_its_own():
    msg = cv.joint_state_msg(["b", "x", "a"], [2.0, 9.0, 1.0], [20.0, 90.0, 10.0], stamp=2.5)
    assert msg.header.stamp.sec == 2 and len(msg.effort) == 0
    q, q_dot = cv.measurement_from_joint_state(msg, ("a", "b"))
    np.testing.assert_array_equal(q, [1.0, 2.0])
    np.testing.assert_array_equal(q_dot, [10.0, 20.0])


@pytest.mark.parametrize(
    "names, position, velocity, words",
    [
        (["a", "a"], [1.0, 1.0], [0.0, 0.0], "joint 'a' is listed twice"),
        (["a"], [1.0], [0.0], "missing joint(s) b"),
        (["a", "b"], [1.0], [0.0, 0.0], "1 positions for 2 names"),
        (["a", "b"], [1.0, 2.0], [], "0 velocities for 2 names (velocity is required)"),
        (["a", "b"], [1.0, float("nan")], [0.0, 0.0], "non-finite position of b"),
    ],
)
def test_a_bad_joint_state_is_refused_with_the_field(names, position, velocity, words):
    msg = JointState(name=names, position=position, velocity=velocity)
    with pytest.raises(cv.InputError) as err:
        cv.measurement_from_joint_state(msg, ("a", "b"))
    assert words in str(err.value)


def test_a_goal_is_taken_in_the_world_frame_or_an_empty_one_only():
    np.testing.assert_array_equal(
        cv.goal_from_point_stamped(cv.point_stamped_msg([1, 2, 3], "world"), "world"), [1.0, 2.0, 3.0]
    )
    assert cv.goal_from_point_stamped(cv.point_stamped_msg([4, 5, 6], ""), "world")[2] == 6.0
    with pytest.raises(cv.InputError, match="goal frame 'map' is not the world frame 'world'"):
        cv.goal_from_point_stamped(cv.point_stamped_msg([1, 2, 3], "map"), "world")
    msg = PointStamped()
    msg.header.frame_id, msg.point.z = "world", float("inf")
    with pytest.raises(cv.InputError, match="is not finite"):
        cv.goal_from_point_stamped(msg, "world")


def test_a_command_must_have_one_finite_value_per_control():
    np.testing.assert_array_equal(
        cv.controls_from_float64_array(Float64MultiArray(data=[1.0, 2.0]), 2), [1, 2]
    )
    with pytest.raises(cv.InputError, match="command has 1 values, expected 2"):
        cv.controls_from_float64_array(Float64MultiArray(data=[1.0]), 2)
    with pytest.raises(cv.InputError, match=r"non-finite value\(s\) at index \[1\]"):
        cv.controls_from_float64_array(Float64MultiArray(data=[1.0, float("nan")]), 2)


def test_message_classes_are_found_by_name_and_named_back():
    assert cv.message_class("sensor_msgs/JointState") is JointState
    assert cv.type_name(cv.message_class("sensor_msgs/msg/JointState")) == "sensor_msgs/msg/JointState"
    with pytest.raises(ValueError, match="expected 'package/msg/Name'"):
        cv.message_class("JointState")
    with pytest.raises(ValueError, match="is not installed"):
        cv.message_class("no_such_pkg/msg/Thing")


def _out(q_ref, q_dot_ref):
    return SimpleNamespace(command=SimpleNamespace(q_ref=np.asarray(q_ref), q_dot_ref=np.asarray(q_dot_ref)))


def test_a_step_output_becomes_the_command_and_the_reference():
    names = ("x", "y", "j1", "j2")
    command, reference = cv.command_msgs(_out([1, 2, 3, 4], [0, 0, 0.5, 0]), names, np.array([7.0, 8.0]), 1.5)
    assert list(command.data) == [7.0, 8.0]
    assert list(reference.name) == list(names) and list(reference.position) == [1, 2, 3, 4]
    assert list(reference.effort) == [0.0, 0.0, 7.0, 8.0] and reference.header.stamp.nanosec == 500_000_000
    command, reference = cv.command_msgs(_out([np.nan] * 4, [0] * 4), names, np.array([7.0, 8.0]), 1.5)
    assert reference is None and list(command.data) == [7.0, 8.0]  # no reference of a broken plan


@pytest.mark.parametrize("state, level", [(State.MOVING, 0), (State.STUCK, 1), (State.FAULT, 2), ("odd", 2)])
def test_status_messages_carry_the_level_of_the_state(state, level):
    status, array = cv.status_msgs(state, {"state": str(state)}, ("planner", "diag"), "hw", 3.0)
    assert status.level == bytes([level]) and array.status[0].level == bytes([level])
    assert (status.name, array.status[0].name, status.hardware_id) == ("planner", "diag", "hw")
    assert [(kv.key, kv.value) for kv in status.values] == [("state", str(state))]
    assert array.header.stamp.sec == 3


def test_published_controls_are_finite_and_within_the_limits():
    lo, hi = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    u, repaired, clipped = cv.safe_controls(np.array([0.5, 3.0]), None, lo, hi)
    np.testing.assert_array_equal(u, [0.5, 1.0])
    assert (repaired, clipped) == (False, True)
    u, repaired, clipped = cv.safe_controls(np.array([np.nan, 0.2]), np.array([0.7, 0.0]), lo, hi)
    np.testing.assert_array_equal(u, [0.7, 0.2])
    assert (repaired, clipped) == (True, False)
    u, repaired, _ = cv.safe_controls(np.array([1.0, 2.0, 3.0]), None, lo, hi)  # wrong size: zero
    np.testing.assert_array_equal(u, [0.0, 0.0])
    assert repaired


def test_the_status_values_add_the_intake_and_fill_an_empty_reason_with_its_error():
    update = SimpleNamespace(
        error="bad marker",
        specs=[1, 2],
        received=3,
        culled=1,
        capped=0,
        seconds=0.0123,
        skipped=[("ns", 4, "too thin")],
    )
    values = cv.planner_status_values({"reason": ""}, update, {"stream": "s"}, True, {"loop": "l"})
    assert values["reason"] == "bad marker" and values["obstacles"] == "2"
    assert values["obstacles_processing_ms"] == "12.3" and values["obstacles_skipped"] == "ns/4: too thin"
    assert (values["controls_clipped"], values["stream"], values["loop"]) == ("true", "s", "l")
    none = cv.planner_status_values({"reason": "kept"}, None, {}, False, {})
    assert none["reason"] == "kept" and none["obstacles"] == "0" and none["controls_clipped"] == "false"
