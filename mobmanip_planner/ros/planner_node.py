"""``mobmanip-planner``: the planner of ``core/planning/planner.py`` as a ROS 2 node.

The node only converts: parameters into :class:`~.planner_params.PlannerNodeSettings`;
``/joint_states`` (and ``odom``), ``/goal`` and ``/obstacles`` into a ``StepInput``
(``measurement.MeasurementStream``, ``conversions.obstacle_input``); every ``control_rate_hz``
``Planner.step`` makes a ``StepOutput``, which becomes the controls
(``effort_controller/commands``), the planned state (``planner/reference``), the status
(``planner/status`` and, stamped, ``diagnostics``) and the markers. The supervision (hold on
missing, stale or implausible measurements, resume, braking fault, re-plan) is the core's, the
same as offline (``core/planning/supervision.py``).

Threads: the control loop runs in a thread of its own (:class:`ControlLoop`, on deadlines, never
bursting to catch up); the executor (``runtime.run_node``) takes measurements, goals and
``/obstacles`` in their callback groups and draws the markers; obstacle arrays are processed by a
worker thread (``obstacle_intake.py``); route searches run in a worker process.

Every topic name is relative (``-r __ns:=/robot1`` moves them all). Bad input never stops the
node (``msg_docs/nodes.md``): every goal gets a status ``moving`` or ``rejected`` with its
coordinates. Every published control is finite and inside [u_min, u_max].
"""

from __future__ import annotations

import sys
import time
from collections import deque

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import MarkerArray

from ..core.assemble import law_of
from ..core.io.scenario import load_scenario
from ..core.planning.command import State, status_values
from ..core.planning.step_io import StepInput
from ..visual.robot_markers import robot_markers
from . import qos
from .control_loop import EXECUTOR_PRIORITY, ControlLoop, LoopStats, StatusSchedule, realtime_node
from .control_loop import realtime_thread
from .conversions import InputError, command_msgs, float64_array_msg, goal_from_point_stamped
from .conversions import marker_array_msg, planner_status_values, safe_controls, status_msgs
from .measurement import MeasurementStream
from .planner_params import ObstacleFeed, StatusFields, declare_planner_parameters, node_case, node_planner
from .robot_choice import base_frames
from .runtime import guarded_callback, guarded_setup, run_node

STATUS_NAME = "mobmanip_planner"
#: name of the planner's entry on /diagnostics
DIAGNOSTIC_NAME = "mobmanip_planner: planner"


class PlannerNode(Node):
    """Planner (law (26), controls (29)) on the contract topics; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__("mobmanip_planner", **kwargs)
        # the first node made the middleware's participant, whose threads inherited this thread's
        # scheduling (``_make_node``); threads and processes started from here on run ordinary
        realtime_thread(EXECUTOR_PRIORITY)
        self._obstacles = self.planner = self._loop = None
        guarded_setup(self, self._setup)

    def _setup(self) -> None:
        self.settings = p = declare_planner_parameters(self)
        self.scenario = load_scenario(p.scenario_path or None)
        self.case = node_case(p, self.scenario.case(p.case_name))
        self.law = law_of(p.robot or self.scenario)
        self.planner = node_planner(p, self.scenario, self.case, self.law)
        self._names = tuple(self.law.model.joint_names)  # the contract's for the paper robot
        self._base_frames = base_frames(self.law.model)  # goals there are placed at the measured base
        self._stream = MeasurementStream(p.plausibility(self.law.model), p.base_from_odom)
        self._goals: deque = deque()  # (goal, error) from the goal callback, one per control step
        self._t0, self._last_tick, self._last_u = time.monotonic(), None, None
        self._stats, self._status = LoopStats(), StatusSchedule(1.0 / p.status_rate_hz)
        self._obstacles = ObstacleFeed(p, self.scenario, self.case, self._where, self.get_logger())
        self._wire()
        self.get_logger().info(
            f"planner up: scenario {self.scenario.source}, case {self.case.name}, "
            f"{p.control_rate_hz:g} Hz, world frame '{p.world_frame}', state timeout "
            f"{p.state_timeout_s:g} s, base from {'odom' if p.base_from_odom else 'joint_states'}"
        )
        self._loop.start()

    def _wire(self) -> None:
        """Publishers, subscriptions, the control loop and the markers' timer."""
        p, pub, sub = self.settings, self.create_publisher, qos.subscribe
        self._pub_cmd = pub(Float64MultiArray, "effort_controller/commands", qos.RELIABLE)
        self._pub_ref = pub(JointState, "planner/reference", qos.RELIABLE)
        self._pub_status = pub(DiagnosticStatus, "planner/status", qos.STATUS)
        self._pub_diag = pub(DiagnosticArray, "diagnostics", qos.STATUS)
        self._pub_markers = pub(MarkerArray, "planner/robot_markers", qos.RELIABLE)
        inputs, measured = MutuallyExclusiveCallbackGroup(), MutuallyExclusiveCallbackGroup()
        goal = guarded_callback(self, self._on_goal)
        qos.subscribe_goal(self, PointStamped, "goal", goal, callback_group=inputs)
        obstacles = guarded_callback(self, self._obstacles.intake.submit)
        sub(self, MarkerArray, "obstacles", obstacles, qos.COMMAND_INPUT, raw=True, callback_group=inputs)
        joints = guarded_callback(self, self._on_joint_states)
        sub(self, JointState, "joint_states", joints, qos.MEASUREMENT_INPUT, callback_group=measured)
        if p.base_from_odom:
            odom = guarded_callback(self, self._on_odom)
            sub(self, Odometry, "odom", odom, qos.MEASUREMENT_INPUT, callback_group=measured)
        logger = self.get_logger()
        self._loop = ControlLoop(p.period_s, self._on_timer, self.context, p.realtime_priority, logger)
        if p.markers_rate_hz > 0:
            drawing = MutuallyExclusiveCallbackGroup()
            self.create_timer(1.0 / p.markers_rate_hz, self._on_markers_timer, callback_group=drawing)

    def close(self) -> None:
        """Stop the control loop and the workers (obstacle intake, the planner's route search)."""
        if self._loop is not None:
            self._loop.stop()
        if self._obstacles is not None:
            self._obstacles.close()
            self._obstacles = None
        if self.planner is not None:
            self.planner.close()

    def destroy_node(self):
        self.close()
        return super().destroy_node()

    # --- inputs (executor threads) ----------------------------------------------------------
    def _where(self):
        """(platform xy, goal) for culling obstacles."""
        m = self._stream.latest
        return (m.q if m is not None else self.planner.reference[0])[:2], self.planner.goal

    def _on_joint_states(self, msg: JointState) -> None:
        names = self._names[3:] if self.settings.base_from_odom else self._names
        if problem := self._stream.joint_state_msg(msg, names, time.monotonic()):
            self.get_logger().warn(problem, throttle_duration_sec=1.0)

    def _on_odom(self, msg: Odometry) -> None:
        if problem := self._stream.odometry_msg(msg, time.monotonic()):
            self.get_logger().warn(problem, throttle_duration_sec=1.0)

    def _on_goal(self, msg: PointStamped) -> None:
        shown = np.array([msg.point.x, msg.point.y, msg.point.z], dtype=float)
        try:
            base = None if self._stream.latest is None else self._stream.latest.q[:3]
            goal = goal_from_point_stamped(msg, self.settings.world_frame, self._base_frames, base)
            self._goals.append((goal, ""))
        except InputError as exc:
            self._goals.append((shown, str(exc)))

    # --- the control loop (control thread) ----------------------------------------------------
    def _on_timer(self) -> None:
        start = time.monotonic()
        late = 0.0 if self._last_tick is None else start - self._last_tick
        if self._last_tick is not None:
            self._stats.period(late)
        self._last_tick = start
        try:
            goal, error = self._goals.popleft() if self._goals else (None, "")
            inp = StepInput(
                start - self._t0, goal=goal, goal_error=error, obstacles=self._obstacles.take(), late_s=late,
                **self._stream.inputs(start),
            )  # fmt: skip
            out = self.planner.step(inp)
            self._publish(out, start, force=goal is not None)
            for t, text in out.events:
                self.get_logger().info(f"planner at {t:.2f} s: {text}")
            if goal is not None:
                self._goal_taken(goal, out)
        except Exception as exc:  # noqa: BLE001 - a failing step must not stop the loop
            if self.context.ok() and not self._loop.stopping:
                self._fallback(f"control step failed: {exc!r}", start)
        self._stats.step(time.monotonic() - start)

    def _goal_taken(self, goal, out) -> None:
        if self._obstacles is not None:
            self._obstacles.intake.retarget()
        where = f"goal {np.round(goal, 4).tolist()}"
        if out.state == State.REJECTED:
            self.get_logger().warn(f"{where} rejected: {out.reason}")
        else:
            self.get_logger().info(f"{where} in '{self.settings.world_frame}': {out.state}")

    # --- outputs (control thread) ------------------------------------------------------------
    def _publish(self, out, now: float, force: bool = False) -> None:
        model = self.law.model
        u, repaired, clipped = safe_controls(out.u, self._last_u, model.u_min, model.u_max)
        if repaired:
            self.get_logger().error("non-finite controls: the last finite held", throttle_duration_sec=1.0)
        self._stats.clipped |= clipped
        command, reference = command_msgs(out, self._names, u, self.get_clock().now().to_msg())
        self._pub_cmd.publish(command)
        if reference is not None:
            self._pub_ref.publish(reference)
        self._last_u = u
        if self._status.due((out.state, out.reason, *self._obstacles.key), now, force):
            self._publish_status(out.state, out.diagnostics, now)

    def _publish_status(self, state, diagnostics: dict, now: float) -> None:
        stats, obstacles = self._stats, self._obstacles
        values = planner_status_values(
            diagnostics, obstacles.latest, self._stream.values(now), stats.clipped, stats.values()
        )
        stats.reset()
        names, hardware = (STATUS_NAME, DIAGNOSTIC_NAME), self.get_fully_qualified_name()
        status, diagnostics = status_msgs(state, values, names, hardware, self.get_clock().now().to_msg())
        self._pub_status.publish(status)
        self._pub_diag.publish(diagnostics)

    def _on_markers_timer(self) -> None:
        m = self._stream.latest
        q = m.q if m is not None and self.planner.state != State.FAULT else self.planner.reference[0]
        if q is None or not np.all(np.isfinite(q)):
            return
        frame, obstacles = self.settings.world_frame, self._obstacles
        try:
            goal = self.planner.goal
            markers = robot_markers(self.law, q, goal, obstacles.specs, obstacles.zone, frame_id=frame)
            self._pub_markers.publish(marker_array_msg(markers, self.get_clock().now().to_msg(), frame))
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
        u = safe_controls(self._last_u, None, self.law.model.u_min, self.law.model.u_max)[0]
        self._pub_cmd.publish(float64_array_msg(u))
        if self._status.due((State.FAULT, reason, ""), now):
            values = status_values(StatusFields(state=State.FAULT, reason=reason), self.planner.goal)
            self._publish_status(State.FAULT, values, now)


def _make_node(**kwargs) -> PlannerNode:
    return realtime_node(PlannerNode, lambda node: node.settings.realtime_priority, **kwargs)


def main(args=None) -> int:
    sys.setswitchinterval(5e-4)  # the control thread gets the interpreter within 0.5 ms
    return run_node(_make_node, "mobmanip_planner", args)


if __name__ == "__main__":
    sys.exit(main())
