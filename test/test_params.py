"""ros/params.py: each declared parameter has one range in its descriptor, and every value
outside it (whatever its type) is refused with the parameter's name."""

import math

import pytest

pytest.importorskip("rclpy")

from fake_node import FakeNode  # noqa: E402

from mobmanip_planner.ros.params import (  # noqa: E402
    ParameterError,
    declare_bool,
    declare_int,
    declare_number,
    declare_string,
)


def test_a_number_has_one_floating_point_range_and_accepts_an_integer():
    node = FakeNode(rate=50)
    value = declare_number(node, "rate", 100.0, "loop rate", 1.0, 1000.0, "Hz")
    assert value == 50.0 and isinstance(value, float)
    d = node.descriptors["rate"]
    assert d.description == "loop rate [1, 1000] Hz" and d.read_only and d.dynamic_typing
    assert [(r.from_value, r.to_value) for r in d.floating_point_range] == [(1.0, 1000.0)]
    assert len(d.integer_range) == 0
    assert declare_number(FakeNode(), "rate", 100.0, "loop rate", 1.0, 1000.0) == 100.0


@pytest.mark.parametrize(
    "value, words",
    [
        (0.5, "parameter 'rate' = 0.5 is outside [1, 1000]"),
        (math.nan, "parameter 'rate' must be a number in [1, 1000], got nan"),
        ("fast", "must be a number in [1, 1000], got 'fast'"),
        (True, "must be a number in [1, 1000], got True"),
    ],
)
def test_a_bad_number_is_refused_with_its_name(value, words):
    with pytest.raises(ParameterError) as err:
        declare_number(FakeNode(rate=value), "rate", 100.0, "loop rate", 1.0, 1000.0)
    assert words in str(err.value)


def test_an_integer_has_one_integer_range_and_refuses_floats_and_bools():
    node = FakeNode()
    assert declare_int(node, "cap", 10, "obstacles kept", 0, 100) == 10
    d = node.descriptors["cap"]
    assert d.description == "obstacles kept [0, 100]" and len(d.floating_point_range) == 0
    assert [(r.from_value, r.to_value, r.step) for r in d.integer_range] == [(0, 100, 1)]
    for bad in (101, 2.0, False):
        with pytest.raises(ParameterError, match=r"parameter 'cap' must be an integer in \[0, 100\]"):
            declare_int(FakeNode(cap=bad), "cap", 10, "obstacles kept", 0, 100)


def test_a_string_may_be_limited_to_choices():
    node = FakeNode(engine="mujoco")
    assert declare_string(node, "engine", "builtin", "plant", ("builtin", "mujoco")) == "mujoco"
    assert node.descriptors["engine"].description == "plant (one of: builtin, mujoco)"
    with pytest.raises(ParameterError, match="'engine' = 'ode': expected one of builtin, mujoco"):
        declare_string(FakeNode(engine="ode"), "engine", "builtin", "plant", ("builtin", "mujoco"))
    with pytest.raises(ParameterError, match="parameter 'engine' must be a string, got 3"):
        declare_string(FakeNode(engine=3), "engine", "builtin", "plant")


def test_a_bool_must_be_true_or_false():
    assert declare_bool(FakeNode(odom=True), "odom", False, "from odom") is True
    assert declare_bool(FakeNode(), "odom", False, "from odom") is False
    with pytest.raises(ParameterError, match="parameter 'odom' must be true or false, got 1"):
        declare_bool(FakeNode(odom=1), "odom", False, "from odom")
