"""``mobmanip-planner``: the planner of ``core/planning/planner.py`` as a ROS 2 node.

A wall-clock timer at ``control_rate_hz`` calls ``Planner.step`` with the latest measurement
from ``/joint_states`` and publishes the controls (``/effort_controller/commands``), the
planned state (``/planner/reference``), the status (``/planner/status``, ~10 Hz and on every
change) and the robot's markers (``/planner/robot_markers``, ~10 Hz).

Bad input never stops the node (``msg_docs/nodes.md``): a goal that is not finite, not in the
world frame or inside an obstacle is ``rejected`` with a reason; a malformed ``/obstacles``
array is ignored as a whole (the previous set stays, the status says why); a missing or stale
measurement gives ``fault`` and a hold command computed without feedback. Every published
control is finite and inside [u_min, u_max].
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import replace

import numpy as np
from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from diagnostic_msgs.msg import DiagnosticStatus
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import MarkerArray

from ..core.io.scenario import obstacle_set
from ..core.obstacles.avoidance import Avoidance
from ..core.planning.planner import STATE_LEVEL, State, status_values
from ..core.assemble import build_planner, paper_robot_law
from ..core.io.scenario import load_scenario
from ..visual.markers import apply_marker_array, obstacle_markers, obstacles_from_markers, robot_markers
from . import qos
from .conversions import (ACTUATOR_NAMES, JOINT_NAMES, InputError, all_finite, float64_array_msg,
                          goal_from_point_stamped, joint_state_msg, marker_array_msg,
                          measurement_from_joint_state, status_msg)
from .params import declare_bool, declare_number, declare_string
from .runtime import guarded_setup, run_node

STATUS_NAME = "mobmanip_planner"


class PlannerNode(Node):
    """Planner (law (26), controls (29)) on the contract topics; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__("mobmanip_planner", **kwargs)
        guarded_setup(self, self._setup)

    # --- set-up ---------------------------------------------------------------------------
    def _declare_parameters(self) -> None:
        self.scenario_path = declare_string(
            self, "scenario", "", "scenario YAML file; empty: the paper's scenario shipped in config/")
        self.case_name = declare_string(self, "case", "sim2", "case of the scenario (gains and switches)")
        self.control_rate_hz = declare_number(
            self, "control_rate_hz", 100.0, "rate of the control loop (planner step, command)", 1.0, 1000.0, "Hz")
        self.world_frame = declare_string(
            self, "world_frame", "world", "frame id that goals and obstacle markers must be expressed in")
        self.state_timeout_s = declare_number(
            self, "state_timeout_s", 0.2, "age of the latest valid /joint_states beyond which the planner "
            "faults and holds", 0.001, 10.0, "s")
        self.status_rate_hz = declare_number(
            self, "status_rate_hz", 10.0, "rate of /planner/status (also published on every change)",
            0.1, 100.0, "Hz")
        self.markers_rate_hz = declare_number(
            self, "markers_rate_hz", 10.0, "rate of /planner/robot_markers; 0 disables them", 0.0, 100.0, "Hz")
        self.use_scenario_obstacles = declare_bool(
            self, "use_scenario_obstacles", True,
            "start with the scenario's obstacles (then updated by /obstacles); false: no obstacles until "
            "/obstacles arrives")

    def _setup(self) -> None:
        self._declare_parameters()
        self.scenario = load_scenario(self.scenario_path or None)
        case = self.scenario.case(self.case_name)
        period = 1.0 / self.control_rate_hz
        # the node's rate replaces the case's; the plant step is the plant node's business
        self.case = replace(case, control_rate_hz=self.control_rate_hz,
                            plant_step_s=min(case.plant_step_s, period))
        self.law = paper_robot_law()
        self.model = self.law.model
        if tuple(self.model.joint_names) != JOINT_NAMES or tuple(self.model.actuator_names) != ACTUATOR_NAMES:
            raise ValueError(f"robot model joint order {self.model.joint_names} differs from the contract")
        self.planner = build_planner(self.scenario, self.case, self.law)
        self.names = JOINT_NAMES
        self.u_min = np.asarray(self.model.u_min, dtype=float)
        self.u_max = np.asarray(self.model.u_max, dtype=float)
        self._n, self._nu = self.model.n, len(ACTUATOR_NAMES)
        self._nan = np.full(self._n, np.nan)
        self._start_q = np.asarray(self.scenario.start_q, dtype=float)
        self._effort_pad = np.zeros(self._n - self._nu)

        # obstacles: (ns, id) -> marker, the specs derived from them, the zone and the referee set
        self._marker_state = {}
        self._obstacles, self._zone, self._referee = (), self.scenario.safety_zone, None
        if self.use_scenario_obstacles and self.scenario.obstacles:
            initial = obstacle_markers(self.scenario.obstacles, self.scenario.safety_zone, frame_id=self.world_frame)
            self._marker_state = apply_marker_array({}, initial)
            self._apply_obstacles(self.scenario.obstacles, self.scenario.safety_zone)
        else:
            self._apply_obstacles((), self.scenario.safety_zone)
        self._obstacle_error = ""

        # measurement, goal and loop bookkeeping
        self._meas = None                   # (q, q_dot) of the latest valid /joint_states
        self._meas_time = -math.inf         # its receive time (time.monotonic)
        self._meas_error = ""               # why the latest invalid /joint_states was ignored
        self._ever_measured = False
        self._stale = True                  # no valid measurement yet
        self._pending_goal = None           # goal received while the measurement was stale
        self._status_goal = None            # goal shown in the status (the last one received)
        self._last_u = None
        self._t0 = time.monotonic()
        self._status_period = 1.0 / self.status_rate_hz
        self._markers_period = 1.0 / self.markers_rate_hz if self.markers_rate_hz > 0 else math.inf
        self._next_status = self._next_markers = -math.inf
        self._last_status_key = None
        self._last_tick = None
        self._stats = _LoopStats()

        self._pub_cmd = self.create_publisher(Float64MultiArray, "/effort_controller/commands", qos.RELIABLE)
        self._pub_ref = self.create_publisher(JointState, "/planner/reference", qos.RELIABLE)
        self._pub_status = self.create_publisher(DiagnosticStatus, "/planner/status", qos.RELIABLE)
        self._pub_markers = self.create_publisher(MarkerArray, "/planner/robot_markers", qos.RELIABLE)
        self._sub_goal = qos.AnySubscription(self, PointStamped, "/goal", self._guard(self._on_goal))
        self._sub_obstacles = qos.AnySubscription(self, MarkerArray, "/obstacles", self._guard(self._on_obstacles),
                                                  latched=True)
        self._sub_state = self.create_subscription(JointState, "/joint_states", self._guard(self._on_joint_states),
                                                   qos.LATEST)
        self._timer = self.create_timer(1.0 / self.control_rate_hz, self._on_timer)
        self.get_logger().info(
            f"planner up: scenario {self.scenario.source}, case {self.case.name}, {self.control_rate_hz:g} Hz, "
            f"world frame '{self.world_frame}', {len(self._obstacles)} obstacle(s), "
            f"state timeout {self.state_timeout_s:g} s")

    def _guard(self, callback):
        """A callback that logs instead of raising: bad input must never stop the executor."""
        def guarded(msg):
            try:
                callback(msg)
            except Exception as exc:  # noqa: BLE001 - last resort; the checks raise InputError first
                self.get_logger().error(f"{callback.__name__}: input ignored after an error: {exc!r}")
        guarded.__name__ = callback.__name__
        return guarded

    # --- inputs ---------------------------------------------------------------------------
    def _now_s(self) -> float:
        return time.monotonic() - self._t0

    def _fresh(self) -> bool:
        return self._meas is not None and time.monotonic() - self._meas_time <= self.state_timeout_s

    def _on_joint_states(self, msg: JointState) -> None:
        try:
            q, q_dot = measurement_from_joint_state(msg, self.names)
        except InputError as exc:
            self._meas_error = str(exc)
            self.get_logger().warn(f"measurement ignored: {exc}", throttle_duration_sec=1.0)
            return
        self._meas = (q, q_dot)
        self._meas_time = time.monotonic()
        self._meas_error = ""

    def _on_goal(self, msg: PointStamped) -> None:
        shown = np.array([msg.point.x, msg.point.y, msg.point.z], dtype=float)
        try:
            goal = goal_from_point_stamped(msg, self.world_frame)
        except InputError as exc:
            self._reject(str(exc), shown)
            return
        inside = self._inside_obstacle(goal)
        if inside:
            self._reject(inside, goal)
            return
        planner = self.planner
        if planner.state == State.MOVING and planner.goal is not None and np.array_equal(goal, planner.goal):
            self.get_logger().debug(f"goal {goal.tolist()} is the active goal: ignored")
            return
        if not self._fresh():
            self._pending_goal = goal
            self._status_goal = goal
            self.get_logger().warn(f"goal {goal.tolist()} kept pending: no fresh /joint_states yet")
            self._last_status_key = None
            return
        q, q_dot = self._meas
        self._start_goal(goal, q, q_dot)

    def _start_goal(self, goal: np.ndarray, q: np.ndarray, q_dot: np.ndarray) -> None:
        """Plan from where the robot is (the latest measurement); pre-empts any active goal."""
        was_moving = self.planner.state == State.MOVING
        self._pending_goal = None
        self.planner.reset(q, q_dot)
        self.planner.set_goal(goal, self._now_s())
        self._status_goal = goal
        if self.planner.state == State.REJECTED:
            self.get_logger().warn(f"goal rejected: {self.planner.reason}")
        else:
            self.get_logger().info(f"new goal {np.round(goal, 4).tolist()} in '{self.world_frame}'"
                                   + (" (pre-empts the active goal)" if was_moving else ""))
        self._last_status_key = None

    def _reject(self, reason: str, shown_goal) -> None:
        """State ``rejected``: stop and hold where the robot is (any active goal is dropped)."""
        self._pending_goal = None
        if self._fresh():
            self.planner.reset(self._meas[0])
        self.planner.state, self.planner.reason, self.planner.goal = State.REJECTED, reason, None
        self._status_goal = shown_goal
        self.get_logger().warn(f"goal rejected: {reason}")
        self._last_status_key = None

    def _inside_obstacle(self, goal: np.ndarray) -> str:
        """Why the goal cannot be reached because it lies inside an obstacle, else ''."""
        if self._referee is None:
            return ""
        clearance = self._referee.clearance_values(goal.reshape(1, 3)).reshape(-1)
        inside = np.flatnonzero(clearance < 0.0)
        if not inside.size:
            return ""
        j = int(inside[0])
        spec = self._obstacles[j]
        return (f"goal {np.round(goal, 4).tolist()} lies inside obstacle {j} ({spec.type} at "
                f"{list(spec.center)}, enlarged by delta {self.scenario.delta:g} m)")

    def _on_obstacles(self, msg: MarkerArray) -> None:
        try:
            markers = apply_marker_array(self._marker_state, msg)
            specs, zone = obstacles_from_markers(markers, world_frame=self.world_frame)
            zone = self.scenario.safety_zone if zone is None else zone
            referee = obstacle_set(specs, zone, self.scenario.delta, self.case.rho) if specs else None
        except Exception as exc:  # noqa: BLE001 - any malformed array: keep the previous set
            self._obstacle_error = f"/obstacles update ignored, previous set of {len(self._obstacles)} kept: {exc}"
            self.get_logger().warn(self._obstacle_error)
            self._last_status_key = None
            return
        self._marker_state = markers
        self._apply_obstacles(specs, zone, referee)
        self._obstacle_error = ""
        self._last_status_key = None
        self.get_logger().info(f"obstacles: {len(specs)} (safety zone {zone:g} m)")
        if self.planner.state == State.MOVING and self.planner.goal is not None:
            inside = self._inside_obstacle(self.planner.goal)
            if inside:
                self._reject(inside, self.planner.goal)

    def _apply_obstacles(self, specs, zone: float, referee=None) -> None:
        specs = tuple(specs)
        if referee is None and specs:
            referee = obstacle_set(specs, zone, self.scenario.delta, self.case.rho)
        self._obstacles, self._zone, self._referee = specs, zone, referee
        avoid = self.case.collision_avoidance
        # as core/assemble.build_planner does for a scenario's obstacles
        self.planner.obstacle_specs = specs if avoid else ()
        self.planner.perturbation = Avoidance(self.law, referee) if avoid and referee is not None else None

    # --- the control loop -----------------------------------------------------------------
    def _on_timer(self) -> None:
        start = time.monotonic()
        if self._last_tick is not None:
            self._stats.period(start - self._last_tick)
        self._last_tick = start
        try:
            command = self._control_step()
            self._publish(command, start)
        except Exception as exc:  # noqa: BLE001 - a failing step must not stop the loop
            self._fallback(f"control step failed: {exc!r}", start)
        self._stats.step(time.monotonic() - start)

    def _control_step(self):
        t = self._now_s()
        if not self._fresh():
            return self._stale_hold(t)
        q, q_dot = self._meas
        if self._stale:
            self._recover(q, q_dot)
        return self.planner.step(t, q, q_dot)

    def _stale_hold(self, t: float):
        if self._meas is None:
            reason = "no valid /joint_states received yet"
        else:
            age = time.monotonic() - self._meas_time
            reason = f"/joint_states stale: last valid one {age:.3f} s ago (state_timeout_s {self.state_timeout_s:g})"
        if self._meas_error:
            reason += f"; last one ignored: {self._meas_error}"
        if self._pending_goal is not None:
            reason += "; a goal is pending"
        if not self._stale:
            self._stale = True
            self.get_logger().error(f"fault: {reason}; holding")
        if self.planner.reference[0] is None:
            self.planner.reset(self._start_q)       # never measured: hold the scenario's start posture
        # the planner's own path for an unusable measurement: state fault, hold the last planned
        # configuration at rest with no feedback on the (unknown) measured state
        command = self.planner.step(t, self._nan, self._nan)
        self.planner.state = command.state = State.FAULT
        self.planner.reason = command.reason = reason
        return command

    def _recover(self, q: np.ndarray, q_dot: np.ndarray) -> None:
        """Fresh measurements again: hold where the robot is; start a pending goal, else idle."""
        self._stale = False
        self.planner.reset(q)
        if self._pending_goal is not None:
            self._start_goal(self._pending_goal, q, q_dot)
        else:
            resumed = self._ever_measured
            self.planner.state, self.planner.goal = State.IDLE, None
            self.planner.reason = "measurements resumed after a stale period: holding, send a new goal" if resumed else ""
            self._status_goal = None
            self.get_logger().info("measurements resumed: holding (idle)" if resumed else "first measurement: idle")
        self._ever_measured = True
        self._last_status_key = None

    def _safe_controls(self, u) -> tuple[np.ndarray, bool]:
        """u as published: finite (else the last published u, else zero) and clipped to the limits."""
        u = np.asarray(u, dtype=float).reshape(-1)
        if u.shape != (self._nu,) or not np.all(np.isfinite(u)):
            fallback = self._last_u if self._last_u is not None else np.zeros(self._nu)
            u = np.where(np.isfinite(u), u, fallback) if u.shape == (self._nu,) else fallback.copy()
            self.planner.state = State.FAULT
            self.planner.reason = "the planner produced non-finite controls; the last finite command is held"
            self.get_logger().error(self.planner.reason, throttle_duration_sec=1.0)
        clipped = np.clip(u, self.u_min, self.u_max)
        return clipped, bool(np.any(clipped != u))

    def _publish(self, command, now: float) -> None:
        u, clipped = self._safe_controls(command.u)
        if self.planner.state == State.FAULT:
            command.state, command.reason = State.FAULT, self.planner.reason
        self._stats.clipped |= clipped
        stamp = self.get_clock().now().to_msg()
        self._pub_cmd.publish(float64_array_msg(u))
        self._last_u = u
        if all_finite(command.q_ref, command.q_dot_ref):
            self._pub_ref.publish(joint_state_msg(self.names, command.q_ref, command.q_dot_ref,
                                                  np.concatenate([self._effort_pad, u]), stamp))
        else:
            self.get_logger().error("planned state is not finite: /planner/reference not published",
                                    throttle_duration_sec=1.0)
        key = (command.state, command.reason, self._obstacle_error)
        if key != self._last_status_key or now >= self._next_status:
            self._publish_status(command, now)
            self._last_status_key = key
            self._next_status = now + self._status_period
        if now >= self._next_markers:
            self._next_markers = now + self._markers_period
            self._publish_markers(stamp)

    def _publish_status(self, command, now: float) -> None:
        values = status_values(command, self._status_goal)
        if not values["reason"] and self._obstacle_error:
            values["reason"] = self._obstacle_error
        age = now - self._meas_time
        values.update({
            "obstacles": str(len(self._obstacles)),
            "obstacle_error": self._obstacle_error,
            "measurement_age_s": f"{age:.3f}" if math.isfinite(age) else "inf",
            "measurement_error": self._meas_error,
            "controls_clipped": "true" if self._stats.clipped else "false",
            **self._stats.values(),
        })
        self._stats.reset()
        self._pub_status.publish(status_msg(STATE_LEVEL.get(command.state, 2), STATUS_NAME, command.state, values,
                                            hardware_id=self.get_fully_qualified_name()))

    def _publish_markers(self, stamp) -> None:
        q = self._meas[0] if self._fresh() else self.planner.reference[0]
        if q is None:
            return
        try:
            specs = robot_markers(self.law, q, self.planner.goal, self._obstacles, self._zone,
                                  frame_id=self.world_frame)
            self._pub_markers.publish(marker_array_msg(specs, stamp, self.world_frame))
        except Exception as exc:  # noqa: BLE001 - drawing must never stop the control loop
            self.get_logger().warn(f"robot markers not published: {exc!r}", throttle_duration_sec=5.0)

    def _fallback(self, reason: str, now: float) -> None:
        """After an unexpected error: fault, repeat the last safe command (or zero)."""
        self.get_logger().error(reason, throttle_duration_sec=1.0)
        self.planner.state, self.planner.reason = State.FAULT, reason
        u = self._last_u if self._last_u is not None else np.clip(np.zeros(self._nu), self.u_min, self.u_max)
        self._pub_cmd.publish(float64_array_msg(u))
        key = (State.FAULT, reason, self._obstacle_error)
        if key != self._last_status_key or now >= self._next_status:
            self._pub_status.publish(status_msg(2, STATUS_NAME, State.FAULT, _fault_values(reason),
                                                hardware_id=self.get_fully_qualified_name()))
            self._last_status_key = key
            self._next_status = now + self._status_period


def _fault_values(reason: str) -> dict[str, str]:
    """Status values when no command could be computed (the contract's keys, unknown values)."""
    values = {"state": State.FAULT}
    values.update(dict.fromkeys(("goal_x", "goal_y", "goal_z", "error_norm", "min_clearance", "manipulability"), "nan"))
    values["reason"] = reason
    return values


class _LoopStats:
    """Control-loop timing between two status messages: timer period and step duration."""

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self._n = 0
        self._sum = 0.0
        self._max = 0.0
        self._min = math.inf
        self._step_max = 0.0
        self.clipped = False

    def period(self, dt: float) -> None:
        self._n += 1
        self._sum += dt
        self._max = max(self._max, dt)
        self._min = min(self._min, dt)

    def step(self, dt: float) -> None:
        self._step_max = max(self._step_max, dt)

    def values(self) -> dict[str, str]:
        if not self._n:
            return {}
        return {"period_ms_mean": f"{1e3 * self._sum / self._n:.3f}", "period_ms_min": f"{1e3 * self._min:.3f}",
                "period_ms_max": f"{1e3 * self._max:.3f}", "step_ms_max": f"{1e3 * self._step_max:.3f}"}


def main(args=None) -> int:
    return run_node(PlannerNode, "mobmanip_planner", args)


if __name__ == "__main__":
    sys.exit(main())
