"""The plant node in this process (no other node, no goal): the robot chosen by ``robot`` alone, every
non-fixed URDF joint on ``/joint_states``, the ``engine`` parameter, a clear error for another robot's
commands, and no WARNING for the short pauses of a normal start."""

from __future__ import annotations

import os

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="rclpy (ROS 2 Jazzy) is not installed")

from std_msgs.msg import Float64MultiArray  # noqa: E402
from dds_context import dds_context  # noqa: E402

DOMAIN_ID = 200 + os.getpid() % 30


@pytest.fixture(scope="module")
def ros_context():
    yield from dds_context(DOMAIN_ID)


class Capture:
    """Stands in for a publisher or a logger: keeps what it is given."""

    def __init__(self):
        self.messages, self.lines = [], []

    def publish(self, msg):
        self.messages.append(msg)

    def _log(self, level):
        return lambda text, **kwargs: self.lines.append((level, text))

    def __getattr__(self, name):
        if name in ("debug", "info", "warn", "warning", "error"):
            return self._log(name)
        raise AttributeError(name)


def _plant(ros_context, **params):
    from mobmanip_planner.ros.plant_node import PlantNode

    args = ["--ros-args"] + [a for k, v in params.items() for a in ("-p", f"{k}:={v}")]
    return PlantNode(context=ros_context, cli_args=args)


def _tiago_or_skip():
    from mobmanip_planner.core.base.errors import InputError
    from mobmanip_planner.description.resolve import example_robot_data_dir

    try:
        example_robot_data_dir()
    except InputError:
        pytest.skip("example-robot-data (TIAGo's URDF) is not installed")


def test_tiago_by_the_robot_parameter_alone_is_complete(ros_context):
    """``robot:=tiago`` with the default (paper) scenario: TIAGo's home at the origin, its 7 controls,
    and /joint_states with every non-fixed joint of its URDF, the held ones at their held value."""
    _tiago_or_skip()
    from mobmanip_planner.core.assemble import law_of
    from mobmanip_planner.core.model.robots import home_configuration

    model = law_of("tiago").model
    node = _plant(ros_context, robot="tiago")
    try:
        np.testing.assert_array_equal(node.plant.state.q, home_configuration(model))
        assert node.plant.nu == 7 and node.names == tuple(model.joint_names)
        held = model.held_joint_positions()
        assert set(held) >= {"arm_5_joint", "arm_6_joint", "arm_7_joint", "head_1_joint", "head_2_joint"}
        node._pub = capture = Capture()
        node._on_timer()
        msg = capture.messages[-1]
        assert tuple(msg.name) == tuple(model.joint_names) + tuple(held)
        assert len(msg.position) == len(msg.velocity) == len(msg.effort) == len(msg.name)
        positions = dict(zip(msg.name, msg.position))
        assert all(positions[name] == value for name, value in held.items())
        assert positions["arm_6_joint"] == 1.0  # a held value other than 0
    finally:
        node.destroy_node()


def test_commands_of_another_robot_are_one_clear_error(ros_context):
    _tiago_or_skip()
    node = _plant(ros_context, robot="tiago")
    try:
        node.get_logger = lambda: log
        log = Capture()
        for _ in range(3):
            node._on_command(Float64MultiArray(data=[0.0] * 5))  # the paper robot's 5 controls
        errors = [text for level, text in log.lines if level == "error"]
        assert len(errors) == 1, log.lines
        assert "5 values" in errors[0] and "tiago takes 7" in errors[0] and "same robot" in errors[0]
        assert node._u is None and node._commands_ignored == 3
    finally:
        node.destroy_node()


def test_the_paper_robot_publishes_its_8_joints_and_the_engine_parameter_picks_mujoco(ros_context):
    pytest.importorskip("mujoco")
    from mobmanip_planner.core.sim.mujoco_plant import MujocoPlant
    from mobmanip_planner.core.sim.plant import Plant

    node = _plant(ros_context)
    try:
        assert isinstance(node.plant, Plant) and node.engine == "builtin"
        node._pub = capture = Capture()
        node._on_timer()
        assert len(capture.messages[-1].name) == 8
    finally:
        node.destroy_node()
    node = _plant(ros_context, engine="mujoco")
    try:
        assert isinstance(node.plant, MujocoPlant) and node.engine == "mujoco"
        node._pub = Capture()
        node._on_command(Float64MultiArray(data=[1.0, 1.0, 0.0, 0.0, 0.0]))
        t0 = node.plant.t_s
        node._last_tick -= 0.01
        node._on_timer()
        assert node.plant.t_s > t0 and node.plant.max_constraint_residual < 1e-9
    finally:
        node.destroy_node()


def test_short_pauses_are_counted_not_warned_and_a_stall_is_a_warning(ros_context):
    node = _plant(ros_context)
    try:
        node.get_logger = lambda: log
        log = Capture()
        node._u_time, node._last_tick = 100.0, 100.0
        # a tick 10 ms late under a command 30 ms old: 10 ms paused (the jitter of a busy machine)
        node._u_time = 99.99
        assert node._held_interval(100.02) == pytest.approx(0.01)
        assert node.pauses == 1 and not [line for line in log.lines if line[0] == "warn"]
        # a stall: the planner silent for 0.3 s
        node._last_tick = 100.02
        assert node._held_interval(100.32) == pytest.approx(0.0)
        assert node.pauses == 2 and [line for line in log.lines if line[0] == "warn"]
        assert node.lag_s == pytest.approx(0.31)
    finally:
        node.destroy_node()


def test_a_bad_engine_is_refused(ros_context):
    from mobmanip_planner.ros.params import ParameterError

    with pytest.raises(ParameterError, match="engine"):
        _plant(ros_context, engine="ode")
