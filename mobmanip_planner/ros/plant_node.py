"""``mobmanip-plant``: the simulated robot of ``core/sim/plant.py`` as a ROS 2 node, in wall time.

The plant starts at rest in the scenario's ``start_q`` (or its robot's home configuration); a robot
chosen by the ``robot`` parameter alone (another than the scenario's) starts in its own home
configuration at the world origin, heading +x. ``engine`` picks what integrates: ``builtin``, the
hand-written (8) of ``core/sim/plant.py`` (the default), or ``mujoco`` (``core/sim/mujoco_plant.py``);
empty: the case's ``plant.engine``. A wall-clock timer at ``rate_hz``
integrates the dynamics (8) over the wall time elapsed since the previous tick, holding the
latest valid command of ``/effort_controller/commands`` (zero-order hold), but never a command
for more than ``max_step_s`` of simulated time beyond its arrival, nor more than ``max_step_s``
in one tick: when this process or the controller stalls, simulated time pauses (the state keeps
its velocity) instead of integrating a long hold of an old command. A closed loop with the
planner's feedback (Kd = 40 1/s) is unstable under a hold of 50 ms or more: live on a loaded
machine, plant ticks of 0.1 s made the robot run away (README). The plant
publishes ``joint_states``: all 8 joints of the contract, position and velocity as measured
(the case's measurement noise, e.g. sim3), effort = the applied controls (0 for the base); for a
URDF robot then every other non-fixed joint of its URDF at the value the model holds it at
(velocity and effort 0), so that robot_state_publisher places every link (TIAGo's arm_5..7, head).
A pause of the simulation (a command older than ``max_step_s``) is a WARNING only from
``STALL_WARNING_S`` (0.1 s) on; shorter ones are counted in ``diagnostics`` (``pauses``, ``lag_s``).
Commands of another robot's size are one ERROR naming both robots (then ignored as below).
It also publishes the base as ``nav_msgs/Odometry`` on ``odom`` (``world`` -> ``base_link``),
``/tf`` ``world`` -> ``base_link`` at the measured base pose where ``tf2_msgs`` is importable,
the robot's URDF on ``robot_description`` (transient-local, depth 1) and its state on
``diagnostics``. Every topic name is relative (namespaces move them all).
Commands are clipped to the control limits before they are applied, whatever the case says.

Commands of the wrong size or with a non-finite value are ignored with a warning; the last
valid one stays in force. Without any valid command (before the first one, or for more than
``command_timeout_s``) the plant is *braked* by default: it stops, its state is frozen at
rest and simulated time pauses, as a robot whose brakes engage when its controller goes
silent (``on_command_timeout: zero`` applies zero torques instead: the arm then falls under
gravity and the plant has no joint limits, so use it only for short tests).
"""

from __future__ import annotations

import dataclasses

import math
import sys
import time
from dataclasses import replace

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from ..core.assemble import build_plant, law_of
from ..core.io.case_sections import PLANT_ENGINES
from ..core.model.robots import urdf_root_link
from ..core.io.scenario import load_scenario
from . import qos
from .conversions import InputError, controls_from_float64_array, joint_state_msg, status_msg
from .params import declare_bool, declare_number, declare_string
from .robot_choice import start_configuration
from .runtime import guarded_setup, run_node

BRAKE, ZERO = "brake", "zero"
#: a pause of the simulation this long or longer (a command older than ``max_step_s``) is logged as a
#: WARNING; shorter ones (a late command on a busy machine) are counted (diagnostics ``pauses``,
#: ``lag_s``) and logged at DEBUG
STALL_WARNING_S = 0.1
#: speed (m/s or rad/s, any joint) above which the brake engaging on silence is a WARNING
MOVING_SPEED = 1e-3
DIAGNOSTIC_NAME = "mobmanip_plant: simulation"


def _tf_message_class():
    """tf2_msgs/msg/TFMessage where installed (a real Jazzy install), else None."""
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        return None
    return TFMessage


def held_interval(last_tick_s: float, now_s: float, command_time_s: float, max_step_s: float) -> float:
    """Simulated time to integrate at a tick at ``now_s`` (previous tick at ``last_tick_s``) under
    the command received at ``command_time_s``: the wall time elapsed, but at most ``max_step_s``,
    and never beyond ``max_step_s`` after the command's arrival (all times time.monotonic())."""
    return max(0.0, min(now_s - last_tick_s, max_step_s, command_time_s + max_step_s - last_tick_s))


def robot_description(model) -> str:
    """The robot's URDF ('' when it cannot be built: the plant still runs without it)."""
    try:
        from ..core.model.robots import robot_urdf

        return robot_urdf(model)
    except Exception:  # noqa: BLE001 - the plant still runs without a description
        return ""


class PlantNode(Node):
    """Simulated plant on ``/effort_controller/commands`` -> ``/joint_states``."""

    def __init__(self, **kwargs):
        super().__init__("mobmanip_plant", **kwargs)
        guarded_setup(self, self._setup)

    def _setup(self) -> None:
        scenario_path = declare_string(
            self,
            "scenario",
            "",
            "scenario YAML file (start_q); empty: the paper's scenario shipped in config/",
        )
        robot = declare_string(
            self, "robot", "", "robot: paper, tiago or a robot file; empty: the scenario's"
        )
        case_name = declare_string(
            self, "case", "sim2", "case of the scenario (disturbance, noise, saturation)"
        )
        self.rate_hz = declare_number(
            self, "rate_hz", 100.0, "rate of integration ticks and /joint_states", 1.0, 1000.0, "Hz"
        )
        plant_step_s = declare_number(
            self,
            "plant_step_s",
            0.0,
            "RK4 sub-step of the dynamics; 0: the case's plant_step_s (0.002 s in the paper's cases)",
            0.0,
            0.01,
            "s",
        )
        self.command_timeout_s = declare_number(
            self,
            "command_timeout_s",
            0.5,
            "age after which the last valid command is no longer applied",
            0.001,
            60.0,
            "s",
        )
        self.on_command_timeout = declare_string(
            self,
            "on_command_timeout",
            BRAKE,
            "what the plant does without a valid command",
            choices=(BRAKE, ZERO),
        )
        self.max_step_s = declare_number(
            self,
            "max_step_s",
            0.02,
            "longest simulated time a command is held for: per tick, and beyond its "
            "arrival (a stall pauses the simulation)",
            0.001,
            1.0,
            "s",
        )
        self.world_frame = declare_string(self, "world_frame", "world", "parent frame of odom and /tf")
        base_frame = declare_string(
            self,
            "base_frame",
            "",
            "the platform frame; empty: the URDF's root link "
            "(base_link for the paper robot, base_footprint for TIAGo)",
        )
        publish_tf = declare_bool(self, "publish_tf", True, "publish /tf world -> base_link (needs tf2_msgs)")
        engine = declare_string(
            self,
            "engine",
            "",
            "what integrates the dynamics: builtin (the hand-written (8)) or mujoco; empty: the case's "
            "plant.engine (builtin by default)",
            choices=("", *PLANT_ENGINES),
        )

        self.scenario = load_scenario(scenario_path or None)
        case = self.scenario.case(case_name)
        if plant_step_s > 0.0:
            case = replace(case, plant_step_s=plant_step_s)
        self.case = case
        self.law = law_of(robot or self.scenario)
        model = self.law.model
        self.robot_name = robot or self.scenario.robot
        self.names = tuple(model.joint_names)  # the contract's for the paper robot
        self.engine = engine or case.plant_engine
        self.plant = self._build_plant(case)
        self.plant.reset(start_configuration(self.scenario, robot, model))
        # every other non-fixed joint of the URDF, at the value the model holds it at
        held = getattr(model, "held_joint_positions", dict)()
        self._all_names = self.names + tuple(held)
        self._held = np.array(list(held.values()), dtype=float)
        self._zeros_held = np.zeros(len(held))
        self._nu = model.n - model.k
        self._u_min = np.asarray(model.u_min, dtype=float)
        self._u_max = np.asarray(model.u_max, dtype=float)
        self._effort = np.zeros(model.n)
        self._actuated = slice(model.n - self._nu, model.n)
        self._u = None  # latest valid command
        self._u_time = -np.inf  # its receive time (time.monotonic)
        self._mode = BRAKE  # "command", BRAKE or ZERO
        self._braked = True  # at rest in start_q
        self._last_tick = time.monotonic()
        self.lag_s = 0.0  # wall time not simulated: paused holds (max_step_s)
        self.pauses = 0  # ticks that paused the simulation (a command older than max_step_s)
        self._size_error_logged = False

        self._commands_received = 0
        self._commands_ignored = 0
        self._next_diag = 0.0

        ticks = MutuallyExclusiveCallbackGroup()
        inputs = MutuallyExclusiveCallbackGroup()
        self._pub = self.create_publisher(JointState, "joint_states", qos.RELIABLE)
        self._pub_odom = self.create_publisher(Odometry, "odom", qos.RELIABLE)
        self._pub_diag = self.create_publisher(DiagnosticArray, "diagnostics", qos.RELIABLE)
        self.urdf = robot_description(model)
        self.base_frame = base_frame or urdf_root_link(self.urdf)
        self._pub_description = self.create_publisher(String, "robot_description", qos.LATCHED)
        if self.urdf:
            self._pub_description.publish(String(data=self.urdf))
        else:
            self.get_logger().warn("no robot description: robot_description not published")
        tf_class = _tf_message_class() if publish_tf else None
        self._tf_class = tf_class
        self._pub_tf = self.create_publisher(tf_class, "tf", qos.RELIABLE) if tf_class is not None else None
        self._sub = qos.subscribe(
            self,
            Float64MultiArray,
            "effort_controller/commands",
            self._on_command,
            qos.STREAM_INPUT,
            callback_group=inputs,
        )
        self._timer = self.create_timer(1.0 / self.rate_hz, self._on_timer, callback_group=ticks)
        self.get_logger().info(
            f"plant up: robot {self.robot_name} ({model.n} joints, {self._nu} controls"
            f"{f', {len(held)} held' if held else ''}), {self.engine} engine, "
            f"case {case.name} (disturbance {case.disturbance}, noise {case.noise}, "
            f"saturation {case.control_limits}), step {case.plant_step_s:g} s, {self.rate_hz:g} Hz; "
            f"braked until the first command; /tf {'on' if self._pub_tf else 'off (no tf2_msgs)'}"
        )

    def _build_plant(self, case):
        """The built-in plant (8) or MuJoCo's (``engine``)."""
        return build_plant(dataclasses.replace(case, plant_engine=self.engine), self.law)

    def _on_command(self, msg: Float64MultiArray) -> None:
        try:
            u = controls_from_float64_array(msg, self._nu)
        except InputError as exc:
            self._commands_ignored += 1
            if len(msg.data) != self._nu and not self._size_error_logged:
                self._size_error_logged = True  # another robot's planner: say so once, clearly
                self.get_logger().error(
                    f"commands of {len(msg.data)} values, but this plant's robot {self.robot_name} takes "
                    f"{self._nu} ({', '.join(self.law.model.actuator_names)}): the planner drives another "
                    "robot; start plant and planner with the same robot parameter"
                )
                return
            self.get_logger().warn(
                f"command ignored, the last valid one stays: {exc}", throttle_duration_sec=1.0
            )
            return
        self._commands_received += 1
        self._u = np.clip(u, self._u_min, self._u_max)
        self._u_time = time.monotonic()

    def _command(self, now: float):
        if self._u is not None and now - self._u_time <= self.command_timeout_s:
            return "command", self._u
        if self.on_command_timeout == ZERO and self._u is not None:
            return ZERO, np.zeros(self._nu)
        return BRAKE, None

    def _held_interval(self, now: float) -> float:
        elapsed = now - self._last_tick
        dt = held_interval(self._last_tick, now, self._u_time, self.max_step_s)
        paused = elapsed - dt
        if paused > 0.5 / self.rate_hz:
            self.lag_s += paused
            self.pauses += 1
            text = (
                f"tick after {elapsed:.3f} s, command {now - self._u_time:.3f} s old: simulating "
                f"{dt:.3f} s of it (simulation {self.lag_s:.2f} s behind the wall clock, "
                f"{self.pauses} pauses)"
            )
            if paused >= STALL_WARNING_S:  # a stall, not the jitter of a busy machine
                self.get_logger().warn(text, throttle_duration_sec=5.0)
            else:
                self.get_logger().debug(text, throttle_duration_sec=5.0)
        return dt

    def _on_timer(self) -> None:
        now = time.monotonic()
        mode, u = self._command(now)
        dt = self._held_interval(now) if mode == "command" else now - self._last_tick
        self._last_tick = now
        if mode != self._mode:
            self._log_mode(mode)
            self._mode = mode
        if mode == BRAKE:
            if not self._braked:
                state = self.plant.state
                self.plant.reset(state.q, t_s=state.t_s)  # at rest where it is
                self._braked = True
            self._effort[self._actuated] = 0.0
        else:
            self._braked = False
            try:
                self.plant.step(u, dt)
                self._effort[self._actuated] = self.plant.last_u_applied
            except (FloatingPointError, ValueError, RuntimeError) as exc:
                self.get_logger().error(f"plant step failed ({exc}); braking until the next command")
                self._u = None
        q, q_dot = self.plant.measure()
        stamp = self.get_clock().now().to_msg()
        if not self.context.ok():
            return
        if self._held.size:
            q, q_dot, effort = (
                np.concatenate([q, self._held]),
                np.concatenate([q_dot, self._zeros_held]),
                np.concatenate([self._effort, self._zeros_held]),
            )
            self._pub.publish(joint_state_msg(self._all_names, q, q_dot, effort, stamp))
        else:
            self._pub.publish(joint_state_msg(self.names, q, q_dot, self._effort, stamp))
        self._publish_base(q, q_dot, stamp)
        if now >= self._next_diag:
            self._next_diag = now + 1.0
            self._publish_diagnostics(mode, stamp)

    def _publish_base(self, q, q_dot, stamp) -> None:
        """odom and /tf: the platform frame at (x_c, y_c, theta) in the world frame."""
        x, y, theta = (float(v) for v in q[:3])
        qz, qw = math.sin(0.5 * theta), math.cos(0.5 * theta)
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = (
            stamp,
            self.world_frame,
            self.base_frame,
        )
        odom.pose.pose.position.x, odom.pose.pose.position.y = x, y
        odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = qz, qw
        c, s = math.cos(theta), math.sin(theta)
        odom.twist.twist.linear.x = float(c * q_dot[0] + s * q_dot[1])  # in base_link
        odom.twist.twist.linear.y = float(-s * q_dot[0] + c * q_dot[1])
        odom.twist.twist.angular.z = float(q_dot[2])
        self._pub_odom.publish(odom)
        if self._pub_tf is not None:
            from geometry_msgs.msg import TransformStamped

            tf = TransformStamped()
            tf.header.stamp, tf.header.frame_id, tf.child_frame_id = stamp, self.world_frame, self.base_frame
            tf.transform.translation.x, tf.transform.translation.y = x, y
            tf.transform.rotation.z, tf.transform.rotation.w = qz, qw
            self._pub_tf.publish(self._tf_class(transforms=[tf]))

    def _publish_diagnostics(self, mode: str, stamp) -> None:
        level = 0 if mode == "command" else 1
        values = {
            "mode": mode,
            "simulated_time_s": f"{self.plant.state.t_s:.3f}",
            "lag_s": f"{self.lag_s:.3f}",
            "pauses": str(self.pauses),
            "robot": str(self.robot_name),
            "engine": self.engine,
            "commands_received": str(self._commands_received),
            "commands_ignored": str(self._commands_ignored),
            "case": self.case.name,
        }
        diag = DiagnosticArray(
            status=[
                status_msg(level, DIAGNOSTIC_NAME, mode, values, hardware_id=self.get_fully_qualified_name())
            ]
        )
        diag.header.stamp = stamp
        self._pub_diag.publish(diag)

    def _log_mode(self, mode: str) -> None:
        log = self.get_logger()
        if mode == "command":
            log.info("commands arriving: simulating")
        elif mode == BRAKE:
            text = f"no valid command for {self.command_timeout_s:g} s: braked (state frozen at rest)"
            speed = float(np.max(np.abs(self.plant.state.q_dot)))
            if speed > MOVING_SPEED:  # the controller went silent while the robot moved
                log.warn(f"{text}; it was moving at up to {speed:.3g} m/s or rad/s")
            else:  # a controller that stops with the robot at rest: a normal stop
                log.info(text)
        else:
            log.warn(f"no valid command for {self.command_timeout_s:g} s: zero torques")


def main(args=None) -> int:
    return run_node(PlantNode, "mobmanip_plant", args)


if __name__ == "__main__":
    sys.exit(main())
