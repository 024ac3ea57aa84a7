"""``mobmanip-plant``: the simulated robot of ``core/sim/plant.py`` as a ROS 2 node, in wall time.

The plant starts at rest in the scenario's ``start_q``. A wall-clock timer at ``rate_hz``
integrates the dynamics (8) over the wall time elapsed since the previous tick (at most
``max_step_s`` per tick, so a stalled process slows the simulation instead of making it jump),
holding the latest valid command of ``/effort_controller/commands`` (zero-order hold), and
publishes ``/joint_states``: all 8 joints of the contract, position and velocity as measured
(the case's measurement noise, e.g. sim3), effort = the applied controls (0 for the base).

Commands of the wrong size or with a non-finite value are ignored with a warning; the last
valid one stays in force. Without any valid command (before the first one, or for more than
``command_timeout_s``) the plant is *braked* by default: it stops, its state is frozen at
rest and simulated time pauses, as a robot whose brakes engage when its controller goes
silent (``on_command_timeout: zero`` applies zero torques instead: the arm then falls under
gravity and the plant has no joint limits, so use it only for short tests).
"""
from __future__ import annotations

import sys
import time
from dataclasses import replace

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from ..core.assemble import build_plant, paper_robot_law
from ..core.io.scenario import load_scenario
from . import qos
from .conversions import ACTUATOR_NAMES, JOINT_NAMES, InputError, controls_from_float64_array, joint_state_msg
from .params import declare_number, declare_string
from .runtime import guarded_setup, run_node

BRAKE, ZERO = "brake", "zero"


class PlantNode(Node):
    """Simulated plant on ``/effort_controller/commands`` -> ``/joint_states``."""

    def __init__(self, **kwargs):
        super().__init__("mobmanip_plant", **kwargs)
        guarded_setup(self, self._setup)

    def _setup(self) -> None:
        scenario_path = declare_string(
            self, "scenario", "", "scenario YAML file (start_q); empty: the paper's scenario shipped in config/")
        case_name = declare_string(self, "case", "sim2", "case of the scenario (disturbance, noise, saturation)")
        self.rate_hz = declare_number(self, "rate_hz", 100.0, "rate of integration ticks and /joint_states",
                                      1.0, 1000.0, "Hz")
        plant_step_s = declare_number(self, "plant_step_s", 0.0, "RK4 sub-step of the dynamics; 0: the case's "
                                      "plant_step_s (0.002 s in the paper's cases)", 0.0, 0.01, "s")
        self.command_timeout_s = declare_number(
            self, "command_timeout_s", 0.5, "age after which the last valid command is no longer applied",
            0.001, 60.0, "s")
        self.on_command_timeout = declare_string(
            self, "on_command_timeout", BRAKE, "what the plant does without a valid command", choices=(BRAKE, ZERO))
        self.max_step_s = declare_number(
            self, "max_step_s", 0.1, "largest wall-time interval integrated in one tick", 0.001, 1.0, "s")

        self.scenario = load_scenario(scenario_path or None)
        case = self.scenario.case(case_name)
        if plant_step_s > 0.0:
            case = replace(case, plant_step_s=plant_step_s)
        self.case = case
        self.law = paper_robot_law()
        model = self.law.model
        if tuple(model.joint_names) != JOINT_NAMES:
            raise ValueError(f"robot model joint order {model.joint_names} differs from the contract")
        self.plant = build_plant(case, self.law)
        self.plant.reset(np.asarray(self.scenario.start_q, dtype=float))
        self._nu = len(ACTUATOR_NAMES)
        self._effort = np.zeros(model.n)
        self._actuated = slice(model.n - self._nu, model.n)
        self._u = None                      # latest valid command
        self._u_time = -np.inf              # its receive time (time.monotonic)
        self._mode = BRAKE                  # "command", BRAKE or ZERO
        self._braked = True                 # at rest in start_q
        self._last_tick = time.monotonic()
        self.lag_s = 0.0                    # wall time not simulated because a tick exceeded max_step_s

        self._pub = self.create_publisher(JointState, "/joint_states", qos.RELIABLE)
        self._sub = self.create_subscription(Float64MultiArray, "/effort_controller/commands", self._on_command,
                                             qos.LATEST)
        self._timer = self.create_timer(1.0 / self.rate_hz, self._on_timer)
        self.get_logger().info(
            f"plant up: case {case.name} (disturbance {case.disturbance}, noise {case.noise}, "
            f"saturation {case.control_limits}), step {case.plant_step_s:g} s, {self.rate_hz:g} Hz; "
            f"braked until the first command")

    def _on_command(self, msg: Float64MultiArray) -> None:
        try:
            u = controls_from_float64_array(msg, self._nu)
        except InputError as exc:
            self.get_logger().warn(f"command ignored, the last valid one stays: {exc}", throttle_duration_sec=1.0)
            return
        self._u = u
        self._u_time = time.monotonic()

    def _command(self, now: float):
        if self._u is not None and now - self._u_time <= self.command_timeout_s:
            return "command", self._u
        if self.on_command_timeout == ZERO and self._u is not None:
            return ZERO, np.zeros(self._nu)
        return BRAKE, None

    def _on_timer(self) -> None:
        now = time.monotonic()
        dt = now - self._last_tick
        self._last_tick = now
        mode, u = self._command(now)
        if dt > self.max_step_s and mode != BRAKE:
            self.lag_s += dt - self.max_step_s
            self.get_logger().warn(f"tick of {dt:.3f} s: integrating {self.max_step_s:g} s only "
                                   f"(simulation {self.lag_s:.2f} s behind the wall clock)", throttle_duration_sec=5.0)
            dt = self.max_step_s
        if mode != self._mode:
            self._log_mode(mode)
            self._mode = mode
        if mode == BRAKE:
            if not self._braked:
                state = self.plant.state
                self.plant.reset(state.q, t_s=state.t_s)       # at rest where it is
                self._braked = True
            self._effort[self._actuated] = 0.0
        else:
            self._braked = False
            try:
                self.plant.step(u, dt)
                self._effort[self._actuated] = self.plant.last_u_applied
            except (FloatingPointError, ValueError) as exc:
                self.get_logger().error(f"plant step failed ({exc}); braking until the next command")
                self._u = None
        q, q_dot = self.plant.measure()
        self._pub.publish(joint_state_msg(JOINT_NAMES, q, q_dot, self._effort, self.get_clock().now().to_msg()))

    def _log_mode(self, mode: str) -> None:
        log = self.get_logger()
        if mode == "command":
            log.info("commands arriving: simulating")
        elif mode == BRAKE:
            log.warn(f"no valid command for {self.command_timeout_s:g} s: braked (state frozen at rest)")
        else:
            log.warn(f"no valid command for {self.command_timeout_s:g} s: zero torques")


def main(args=None) -> int:
    return run_node(PlantNode, "mobmanip_plant", args)


if __name__ == "__main__":
    sys.exit(main())
