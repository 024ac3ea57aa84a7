"""``mobmanip-planner``: the planner of ``core/planning/planner.py`` as a ROS 2 node.

At ``control_rate_hz`` ``Planner.step`` gets the latest plausible measurement; the node
publishes the controls (``effort_controller/commands``), the planned state (``planner/reference``),
the status (``planner/status`` and, stamped, ``diagnostics``) and the markers.

Threads: the control loop runs in a thread of its own (:class:`ControlLoop`, on deadlines,
never bursting to catch up); the executor
(``runtime.run_node``) takes measurements, goals and ``/obstacles`` in their callback groups
and draws the markers; obstacle arrays are processed by a worker thread (``obstacle_intake.py``);
route searches run in a worker process; nothing the control step waits for is on another
thread's path (``control_loop.py``; rclpy's MultiThreadedExecutor was measured at twice the
CPU of the single-threaded one for the same callbacks).

Every topic name is relative (``-r __ns:=/robot1`` moves them all). Bad input never stops the
node (``msg_docs/nodes.md``): every goal gets a status ``moving`` or ``rejected`` with its
coordinates; a missing, stale or implausible measurement gives ``fault`` and a safe hold, and
the active goal resumes, re-planned from the measured state, once measurements are good again.
Every published control is finite and inside [u_min, u_max].
"""

from __future__ import annotations

import gc
import math
import sys
import time
from collections import deque
from dataclasses import replace

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import MarkerArray

from ..core.assemble import build_planner, law_of, obstacle_set, robot_law
from ..core.io.scenario import load_scenario
from ..core.planning.command import STATE_LEVEL, State, status_values
from ..core.planning.route_worker import ProcessRouteWorker
from ..visual.markers import apply_marker_array, obstacle_markers
from ..visual.robot_markers import robot_markers
from . import qos
from .control_loop import (
    EXECUTOR_PRIORITY,
    ControlLoop,
    LoopStats,
    ordinary_process,
    realtime_python_threads,
    realtime_thread,
    signals_ignored,
)
from .conversions import (
    InputError,
    all_finite,
    finite_controls,
    float64_array_msg,
    goal_from_point_stamped,
    joint_state_msg,
    marker_array_msg,
    measurement_from_joint_state,
    status_msg,
)
from .measurement import Measurement, OdometryHistory, Plausibility, base_from_odometry
from .obstacle_intake import ObstacleIntake
from .planner_params import StatusFields, declare_planner_parameters, goal_ack, warm_up
from .runtime import guarded_setup, run_node

STATUS_NAME = "mobmanip_planner"
#: name of the planner's entry on /diagnostics
DIAGNOSTIC_NAME = "mobmanip_planner: planner"
#: how long the status shows why a measurement was ignored
ERROR_SHOWN_S = 2.0


class PlannerNode(Node):
    """Planner (law (26), controls (29)) on the contract topics; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__("mobmanip_planner", **kwargs)
        # the first node made the middleware's participant, whose threads inherited this thread's
        # scheduling (``_make_node``); threads and processes started from here on run ordinary
        realtime_thread(EXECUTOR_PRIORITY)
        self._intake = None
        self.planner = None
        guarded_setup(self, self._setup)

    # --- set-up ---------------------------------------------------------------------------
    def _declare_parameters(self) -> None:
        for name, value in vars(declare_planner_parameters(self)).items():
            setattr(self, name, value)

    def _setup(self) -> None:
        self._declare_parameters()
        self.scenario = load_scenario(self.scenario_path or None)
        case = self.scenario.case(self.case_name)
        period = 1.0 / self.control_rate_hz
        # the node's rate replaces the case's; the plant step is the plant node's business
        self.case = replace(
            case, control_rate_hz=self.control_rate_hz, plant_step_s=min(case.plant_step_s, period)
        )
        self.law = robot_law(self.robot) if self.robot else law_of(self.scenario)
        self.model = self.law.model
        warm_up(self.scenario, self.case, self.law)
        # route searches in a process of their own: they hold nothing the control thread needs.
        # It starts with SIGINT/SIGTERM ignored (a Ctrl-C to the process group while it imports
        # would print a traceback); mobmanip_planner.ros sets its quiet handler there.
        with signals_ignored():
            self.planner = build_planner(self.scenario, self.case, self.law, route_worker=ProcessRouteWorker)
        self.names = tuple(self.model.joint_names)  # the contract's for the paper robot
        self.u_min = np.asarray(self.model.u_min, dtype=float)
        self.u_max = np.asarray(self.model.u_max, dtype=float)
        self._n, self._nu = self.model.n, self.model.n - self.model.k
        self._start_q = np.asarray(self.scenario.start_configuration(self.model), dtype=float)
        self._effort_pad = np.zeros(self._n - self._nu)
        self._period = period

        # measurements: written by the measurement callbacks, read by the control thread
        self._joint_names = self.names[3:] if self.base_from_odom else self.names
        self._plausible = Plausibility(
            self.names,
            self.model.q_min,
            self.model.q_max,
            self.limit_margin,
            self.max_speed,
            fresh_s=max(self.state_timeout_s, 0.5),
        )
        self._meas: Measurement | None = None  # latest plausible measurement
        self._joints = None  # (q[3:] or q, q_dot ..., t) of the latest joint_states
        self._odom = None  # (pose, rates, t) of the latest odom
        self._odom_history = OdometryHistory()  # odom by stamp, paired with joint_states
        self._meas_error = ""  # why the latest message was ignored
        self._meas_error_time = -math.inf  # when (the status shows it for ERROR_SHOWN_S)
        self._meas_ignored = 0  # measurements ignored (malformed or implausible)
        self._implausible = ("", -math.inf)  # (reason, time) of the latest implausible measurement
        self._intervals = deque(maxlen=50)  # arrival intervals of the measurement stream
        self._last_arrival = None

        # goals: queued by the goal callback, processed by the control thread
        self._goals: deque = deque()
        self._status_goal = None  # goal shown in the status (the last one received)
        self._hold_reason = ""  # why the node holds the planner in fault ('' = not)
        self._last_command = None
        self._last_u = None
        self._t0 = time.monotonic()
        self._status_period = 1.0 / self.status_rate_hz
        self._next_status = -math.inf
        self._last_status_key = None
        self._last_tick = None
        self._stats = LoopStats()
        self._events_logged = 0  # planner events already in the log

        self._obstacles, self._zone, self._obstacle_update = (), self.scenario.safety_zone, None
        initial = None
        if self.use_scenario_obstacles and self.scenario.obstacles:
            initial = apply_marker_array(
                {},
                obstacle_markers(
                    self.scenario.obstacles, self.scenario.safety_zone, frame_id=self.world_frame
                ),
            )
        self.planner.reset(self._start_q)
        self._intake = ObstacleIntake(
            lambda specs, zone: obstacle_set(specs, zone, self.scenario.delta, self.case.rho),
            self.scenario.safety_zone,
            self.world_frame,
            self.obstacle_range_m,
            self.obstacle_max_z_m,
            self.max_obstacles,
            self._where,
            self.get_logger(),
            initial_markers=initial,
            on_start=lambda: realtime_thread(1 if self.realtime_priority else 0),
        )
        self._apply_obstacles()

        inputs = MutuallyExclusiveCallbackGroup()
        measurements = MutuallyExclusiveCallbackGroup()
        drawing = MutuallyExclusiveCallbackGroup()
        self._pub_cmd = self.create_publisher(Float64MultiArray, "effort_controller/commands", qos.RELIABLE)
        self._pub_ref = self.create_publisher(JointState, "planner/reference", qos.RELIABLE)
        self._pub_status = self.create_publisher(DiagnosticStatus, "planner/status", qos.STATUS)
        self._pub_diag = self.create_publisher(DiagnosticArray, "diagnostics", qos.STATUS)
        self._pub_markers = self.create_publisher(MarkerArray, "planner/robot_markers", qos.RELIABLE)
        self._sub_goal = qos.subscribe(
            self, PointStamped, "goal", self._guard(self._on_goal), qos.COMMAND_INPUT, callback_group=inputs
        )
        self._sub_obstacles = qos.subscribe(
            self,
            MarkerArray,
            "obstacles",
            self._guard(self._intake.submit),
            qos.COMMAND_INPUT,
            raw=True,
            callback_group=inputs,
        )
        self._sub_state = qos.subscribe(
            self,
            JointState,
            "joint_states",
            self._guard(self._on_joint_states),
            qos.MEASUREMENT_INPUT,
            callback_group=measurements,
        )
        self._sub_odom = (
            qos.subscribe(
                self,
                Odometry,
                "odom",
                self._guard(self._on_odom),
                qos.MEASUREMENT_INPUT,
                callback_group=measurements,
            )
            if self.base_from_odom
            else None
        )
        self._loop = ControlLoop(
            period, self._on_timer, self.context, self.realtime_priority, self.get_logger()
        )
        self._markers_timer = (
            self.create_timer(1.0 / self.markers_rate_hz, self._on_markers_timer, callback_group=drawing)
            if self.markers_rate_hz > 0
            else None
        )
        self.get_logger().info(
            f"planner up: scenario {self.scenario.source}, case {self.case.name}, "
            f"{self.control_rate_hz:g} Hz, world frame '{self.world_frame}', "
            f"{len(self._obstacles)} obstacle(s), state timeout {self.state_timeout_s:g} s, "
            f"base from {'odom' if self.base_from_odom else 'joint_states'}"
        )
        self._loop.start()

    def _guard(self, callback):
        """A callback that logs instead of raising: bad input must never stop the executor."""

        def guarded(msg):
            try:
                callback(msg)
            except Exception as exc:  # noqa: BLE001 - last resort; the checks raise InputError first
                if self.context.ok():
                    self.get_logger().error(
                        f"{getattr(callback, '__name__', 'callback')}: input ignored after an error: {exc!r}"
                    )

        return guarded

    def close(self) -> None:
        """Stop the control loop and the workers (obstacle intake, the planner's route search)."""
        loop = getattr(self, "_loop", None)
        if loop is not None:
            loop.stop()
        if self._intake is not None:
            self._intake.close()
            self._intake = None
        if self.planner is not None:
            closer = getattr(self.planner, "close", None)
            if callable(closer):
                closer()

    def destroy_node(self):
        self.close()
        return super().destroy_node()

    # --- inputs (executor threads) ----------------------------------------------------------
    def _now_s(self) -> float:
        return time.monotonic() - self._t0

    def _where(self):
        """(platform xy, goal) for culling obstacles."""
        m = self._meas
        q = m.q if m is not None else self._start_q
        return q[:2], self.planner.goal

    def _on_joint_states(self, msg: JointState) -> None:
        try:
            q, q_dot = measurement_from_joint_state(msg, self._joint_names)
        except InputError as exc:
            self._ignored(str(exc))
            self.get_logger().warn(f"measurement ignored: {exc}", throttle_duration_sec=1.0)
            return
        now = time.monotonic()
        if self._last_arrival is not None:
            self._intervals.append(now - self._last_arrival)
        self._last_arrival = now
        self._joints = (q, q_dot, now)
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec or None
        if not self.base_from_odom:
            self._accept(q, q_dot, now, stamp)
        elif (base := self._odom_history.at(stamp)) is not None:
            self._accept(np.concatenate([base[0], q]), np.concatenate([base[1], q_dot]), now, stamp)

    def _on_odom(self, msg: Odometry) -> None:
        try:
            pose, rates = base_from_odometry(msg)
        except ValueError as exc:
            self._ignored(str(exc))
            self.get_logger().warn(f"odom ignored: {exc}", throttle_duration_sec=1.0)
            return
        if self._odom is not None:  # odometry's yaw is wrapped to (-pi, pi]; q's theta is not
            previous = self._odom[0][2]
            pose[2] = previous + math.remainder(pose[2] - previous, math.tau)
        self._odom = (pose, rates, time.monotonic())
        self._odom_history.add(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec or None, pose, rates)

    def _accept(self, q: np.ndarray, q_dot: np.ndarray, now: float, stamp: float | None) -> None:
        m = Measurement(q, q_dot, now, stamp)
        reason = self._plausible.check(m)
        if reason:
            self._implausible = (reason, now)
            self._ignored(reason)
            self.get_logger().warn(reason, throttle_duration_sec=1.0)
            return
        self._meas = m

    def _ignored(self, reason: str) -> None:
        self._meas_error, self._meas_error_time = reason, time.monotonic()
        self._meas_ignored += 1

    def _on_goal(self, msg: PointStamped) -> None:
        shown = np.array([msg.point.x, msg.point.y, msg.point.z], dtype=float)
        try:
            goal, error = goal_from_point_stamped(msg, self.world_frame), ""
        except InputError as exc:
            goal, error = shown, str(exc)
        self._goals.append((goal, error))

    # --- the control loop (control thread) ----------------------------------------------------
    def _on_timer(self) -> None:
        start = time.monotonic()
        late = 0.0 if self._last_tick is None else start - self._last_tick
        if self._last_tick is not None:
            self._stats.period(late)
        self._last_tick = start
        try:
            self._apply_obstacles()
            self._take_goals()
            command = self._control_step(late)
            self._publish(command, start)
            self._log_events()
        except Exception as exc:  # noqa: BLE001 - a failing step must not stop the loop
            if self.context.ok() and not self._loop._stop.is_set():
                self._fallback(f"control step failed: {exc!r}", start)
        self._stats.step(time.monotonic() - start)

    def _log_events(self) -> None:
        """The planner's decisions (direct motion, route, re-plan, kick) as they happen, in the log."""
        events = self.planner.events
        while self._events_logged < len(events):
            t, text = events[self._events_logged]
            self._events_logged += 1
            self.get_logger().info(f"planner at {t:.2f} s: {text}")

    def _apply_obstacles(self) -> None:
        update = self._intake.latest if self._intake is not None else None
        if update is None or update is self._obstacle_update:
            return
        previous, self._obstacle_update = self._obstacle_update, update
        if previous is not None and previous.specs == update.specs and previous.zone == update.zone:
            return  # the same set again (a re-published latched array)
        self._obstacles, self._zone = update.specs, update.zone
        if self.case.collision_avoidance:
            self.planner.set_obstacles(update.specs, update.obstacle_set, update.zone)
        self._last_status_key = None
        self.get_logger().info(
            f"obstacles: {len(update.specs)} kept of {update.received} "
            f"({update.culled} out of range, {update.capped} over the cap of "
            f"{self.max_obstacles}; {1e3 * update.seconds:.0f} ms)"
        )

    def _take_goals(self) -> None:
        while self._goals:
            goal, error = self._goals.popleft()
            self._start_goal(goal, error)

    def _start_goal(self, goal: np.ndarray, error: str) -> None:
        """Every goal: ``moving`` or ``rejected`` at once, with its coordinates in the status."""
        self._status_goal = goal
        planner = self.planner
        if error:
            planner.reject(error)
            state = State.REJECTED
        elif (
            planner.state == State.MOVING and planner.goal is not None and np.array_equal(goal, planner.goal)
        ):
            state = State.MOVING  # a repeating publisher: the plan goes on
        else:
            m = self._meas
            if m is not None and not self._hold_reason and planner.state != State.MOVING:
                planner.reset(m.q)  # plan from where the robot is, at rest
            # while moving, the plan goes on from its own state (within the tracking tolerances of
            # the measured one): a restart at rest would brake the robot on the feedback (control
            # jumps of 50-97 % of the ranges were measured offline for a pre-emption at 0.6 m/s)
            state = planner.set_goal(goal, self._now_s())
            if state == State.MOVING and self._hold_reason:
                planner.fault(self._hold_reason + "; the goal resumes with good measurements")
        if self._intake is not None:
            self._intake.retarget()
        if state == State.REJECTED:
            self.get_logger().warn(f"goal {np.round(goal, 4).tolist()} rejected: {planner.reason}")
        else:
            self.get_logger().info(f"goal {np.round(goal, 4).tolist()} in '{self.world_frame}': moving")
        reason = self.planner.reason if state == State.REJECTED else ""
        self._publish_status(goal_ack(self._last_command, state, reason), time.monotonic())

    def _measurement_problem(self, now: float, late: float) -> str:
        """Why the latest measurement cannot be used now ('' when it can)."""
        m = self._meas
        source = "odom and joint_states" if self.base_from_odom else "/joint_states"
        if m is None:
            return f"no valid {source} received yet"
        reason, when = self._implausible
        if reason and now - when < self.resume_after_s:
            return reason
        timeout = self._timeout()
        age = now - m.t
        if self.base_from_odom and self._odom is not None:
            age = max(age, now - self._odom[2])
        if age > timeout and late < 0.5 * timeout:
            # stale against the stream's own rate; never when this loop itself was late
            # a stable text (the age is in measurement_age_s): the status changes once, not every period
            return f"{source} stale: no valid one for more than {timeout:.3f} s"
        return ""

    def _timeout(self) -> float:
        """``state_timeout_s``, or 5 periods of the measurement stream if that is longer."""
        if len(self._intervals) >= 5:
            return max(self.state_timeout_s, 5.0 * float(np.median(self._intervals)))
        return self.state_timeout_s

    def _control_step(self, late: float):
        t = self._now_s()
        now = time.monotonic()
        problem = self._measurement_problem(now, late)
        planner = self.planner
        if problem:
            # a new kind of problem (its text before ':') changes the status; new numbers do not
            if problem.split(":", 1)[0] != self._hold_reason.split(":", 1)[0]:
                if not self._hold_reason:
                    self.get_logger().error(f"fault: {problem}; holding")
                self._hold_reason = problem
                planner.fault(problem)
            m = self._meas
            q, q_dot = (m.q, m.q_dot) if m is not None else (self._start_q, np.zeros(self._n))
            return planner.step(t, q, q_dot)
        m = self._meas
        if self._hold_reason:
            self.get_logger().info(f"measurements good again after: {self._hold_reason}; resuming")
            self._hold_reason = ""
            planner.resume(t, m.q)
            self._last_status_key = None
        return planner.step(t, m.q, m.q_dot)

    # --- outputs (control thread) ------------------------------------------------------------
    def _safe_controls(self, u) -> tuple[np.ndarray, bool]:
        """u as published: finite (else the last published u, else zero) and clipped to the limits."""
        u, repaired = finite_controls(u, self._last_u, self._nu)
        if repaired:
            reason = "the planner produced non-finite controls; the last finite command is held"
            self.planner.fault(reason)
            self.get_logger().error(reason, throttle_duration_sec=1.0)
        clipped = np.clip(u, self.u_min, self.u_max)
        return clipped, bool(np.any(clipped != u))

    def _publish(self, command, now: float) -> None:
        u, clipped = self._safe_controls(command.u)
        self._stats.clipped |= clipped
        stamp = self.get_clock().now().to_msg()
        self._pub_cmd.publish(float64_array_msg(u))
        self._last_u = u
        self._last_command = command
        if all_finite(command.q_ref, command.q_dot_ref):
            self._pub_ref.publish(
                joint_state_msg(
                    self.names, command.q_ref, command.q_dot_ref, np.concatenate([self._effort_pad, u]), stamp
                )
            )
        obstacle_error = self._obstacle_update.error if self._obstacle_update is not None else ""
        key = (command.state, command.reason, obstacle_error)
        if key != self._last_status_key or now >= self._next_status:
            self._publish_status(command, now)
            self._last_status_key = key

    def _status_values(self, command) -> dict[str, str]:
        values = status_values(command, self._status_goal)
        update = self._obstacle_update
        error = update.error if update is not None else ""
        if not values["reason"] and error:
            values["reason"] = error
        m = self._meas
        age = time.monotonic() - m.t if m is not None else math.inf
        values.update(
            {
                "obstacles": str(len(self._obstacles)),
                "obstacles_received": str(update.received if update is not None else 0),
                "obstacles_culled": str(update.culled if update is not None else 0),
                "obstacles_capped": str(update.capped if update is not None else 0),
                "obstacles_processing_ms": f"{1e3 * update.seconds:.1f}" if update is not None else "0",
                "obstacle_error": error,
                "measurement_age_s": f"{age:.3f}" if math.isfinite(age) else "inf",
                "measurement_error": self._meas_error
                if time.monotonic() - self._meas_error_time < ERROR_SHOWN_S
                else "",
                "measurements_ignored": str(self._meas_ignored),
                "replans": str(self.planner.divergences),
                "measurement_timeout_s": f"{self._timeout():.3f}",
                "controls_clipped": "true" if self._stats.clipped else "false",
                **self._stats.values(),
            }
        )
        return values

    def _publish_status(self, command, now: float) -> None:
        values = self._status_values(command)
        self._stats.reset()
        self._next_status = now + self._status_period
        level = STATE_LEVEL.get(command.state, 2)
        hardware = self.get_fully_qualified_name()
        self._pub_status.publish(status_msg(level, STATUS_NAME, command.state, values, hardware_id=hardware))
        diag = DiagnosticArray(
            status=[status_msg(level, DIAGNOSTIC_NAME, command.state, values, hardware_id=hardware)]
        )
        diag.header.stamp = self.get_clock().now().to_msg()
        self._pub_diag.publish(diag)

    def _on_markers_timer(self) -> None:
        m = self._meas
        q = m.q if m is not None and not self._hold_reason else self.planner.reference[0]
        if q is None or not np.all(np.isfinite(q)):
            return
        try:
            specs = robot_markers(
                self.law, q, self.planner.goal, self._obstacles, self._zone, frame_id=self.world_frame
            )
            self._pub_markers.publish(
                marker_array_msg(specs, self.get_clock().now().to_msg(), self.world_frame)
            )
        except Exception as exc:  # noqa: BLE001 - drawing must never stop the node
            if self.context.ok():
                self.get_logger().warn(f"robot markers not published: {exc!r}", throttle_duration_sec=5.0)

    def _fallback(self, reason: str, now: float) -> None:
        """After an unexpected error: fault, repeat the last safe command (or zero)."""
        self.get_logger().error(reason, throttle_duration_sec=1.0)
        try:
            self.planner.fault(reason)
        except Exception:  # noqa: BLE001 - the planner itself is broken: the node still holds
            pass
        u = self._last_u if self._last_u is not None else np.clip(np.zeros(self._nu), self.u_min, self.u_max)
        self._pub_cmd.publish(float64_array_msg(u))
        key = (State.FAULT, reason, "")
        if key != self._last_status_key or now >= self._next_status:
            self._publish_status(StatusFields(state=State.FAULT, reason=reason), now)
            self._last_status_key = key


def _make_node(**kwargs) -> PlannerNode:
    # Every thread that holds the interpreter now and then (the executor's, which takes the
    # measurements; the route worker's result and queue threads) runs just below the control
    # thread, lest another process preempt it while it holds the interpreter and so stall the
    # control thread; so do the middleware's threads (discovery, reception), which the first
    # node starts. The route worker's process runs ordinary (SCHED_RESET_ON_FORK), and niced.
    realtime_thread(EXECUTOR_PRIORITY, inherited=True)
    node = PlannerNode(**kwargs)
    if node.realtime_priority == 0:
        ordinary_process()
    else:
        realtime_python_threads(EXECUTOR_PRIORITY)
    # what start-up built (compiled law, model, caches) is kept for good: collections of the
    # cyclic garbage collector then never walk it (a full one held the interpreter tens of ms)
    gc.freeze()
    return node


def main(args=None) -> int:
    sys.setswitchinterval(5e-4)  # the control thread gets the interpreter within 0.5 ms
    return run_node(_make_node, "mobmanip_planner", args)


if __name__ == "__main__":
    sys.exit(main())
