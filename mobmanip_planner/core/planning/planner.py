"""The planner: one step per control cycle — plan the way, then move by law (26).

``Planner.step(t_s, q_measured, q_dot_measured)`` returns a :class:`Command`: the controls u
for the next control period (zero-order hold), the planned reference state and a status.
Offline runs (``core/runner.py``) and the ROS planner node call the same step, so the two
differ only in how measurements arrive and commands leave.

From outside in:

* **Plan the way** (``route_search.py``, in a worker: ``route_worker.py``). When a goal
  arrives, or the obstacles change, the route search decides whether the direct motion of
  (26) is free or returns a route of the whole robot; the control step never waits for it
  and keeps the robot at rest on the law meanwhile.
* **Move.** The law (26) (``law_controller.py``, or Galicki's (32)) integrates the planned
  motion towards the goal, or towards the moving target of a route (``target_path.py``, C^2,
  timed online from the planned controls' headroom), with the push of (21) from the obstacles.
  The controls are (29) of the planned motion plus a PD feedback on the measured state ("free
  room for on-line feedback control", Sec. 4).
* **Watch.** When the measured state leaves the plan by more than the tracking tolerances, the
  plan restarts from the measured state and the way is planned again. A stop short of the
  goal gets a kick, then a new route from where the robot is, then ``stuck`` with the measured
  error in the reason. A non-finite plan is a ``fault``.
"""

from __future__ import annotations

import numpy as np

from ..law.planning_law import Gains, PlanningLaw
from ..obstacles.avoidance import Avoidance
from .command import Command, State
from .feasibility import check_goal
from .law_controller import LawController
from .route_search import Footprint, request_for
from .route_worker import InlineRouteWorker
from .settings import RouteSettings, StopCriterion, TrackingGains
from .target_path import PathTarget
from .tracking import TrackingMonitor, brake_controls


class Planner:
    """Law (26) with controls (29) for one robot model; strategies are given at construction:
    ``controller`` (``LawController`` or ``GalickiController``), ``scaling`` (``OnlineScaling``
    or None for constant gains), ``route_worker`` (where route searches run; None: no route
    planning), and the obstacles (:meth:`set_obstacles`)."""

    def __init__(
        self,
        law: PlanningLaw,
        gains: Gains,
        dynamics=None,
        *,
        control_rate_hz: float = 100.0,
        time_limit_s: float = 120.0,
        clip_controls: bool = True,
        stop: StopCriterion = StopCriterion(),
        tracking: TrackingGains = TrackingGains(),
        route: RouteSettings = RouteSettings(),
        controller=None,
        scaling=None,
        route_worker=InlineRouteWorker,
    ):
        self.law, self.model, self.dynamics = law, law.model, dynamics
        self.gains = gains
        self.period_s = 1.0 / control_rate_hz
        self.time_limit_s = time_limit_s
        self.clip_controls = clip_controls
        self.stop, self.tracking, self.route_settings = stop, tracking, route
        self.controller = controller if controller is not None else LawController(law, clip_controls)
        self.scaling = scaling
        self.route_worker = route_worker() if callable(route_worker) and route.enabled else None
        self.footprint = Footprint.of(self.model)  # (computes the model's height band once)
        self._obstacles, self._avoidance, self._safety_zone_m = (), None, 0.5
        self._rng = np.random.default_rng(route.seed)
        rows = np.flatnonzero(np.any(self.model.input_matrix() != 0, axis=1))
        self._actuated_rows = rows
        self.events: list[tuple[float, str]] = []  # what the planner decided, for reports
        self.monitor = TrackingMonitor(law, tracking)  # measured against planned state
        self._braking = False  # fault hold brakes on trusted measurements
        self._state, self._reason, self._goal = State.IDLE, "", None
        self._q_ref = self._q_dot_ref = None
        self._clear_motion(0.0)
        self._warm_up()

    def _warm_up(self) -> None:
        """Pay the one-time costs now, not in the first control step of a motion: the
        dynamics' generated code is compiled on first use (~30 ms) and the first spline of a
        route target loads scipy's code (~15 ms); live, either would overrun a period."""
        zeros = np.zeros(self.model.n)
        if self.dynamics is not None:
            self.dynamics.control_map(zeros, zeros)
        if self.route_worker is not None:
            PathTarget(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 1.0, 0.0]]), 1.0, 1.0).advance(
                0.01, 1.0
            )

    # --- public state ---------------------------------------------------------------------
    @property
    def state(self) -> State:
        return self._state

    @property
    def reason(self) -> str:
        return self._reason

    @property
    def goal(self):
        return None if self._goal is None else self._goal.copy()

    @property
    def reference(self):
        return self._q_ref, self._q_dot_ref

    @property
    def obstacles(self):
        return self._obstacles

    # --- inputs ---------------------------------------------------------------------------
    def reset(self, q, q_dot=None) -> None:
        """Plan from (q, q_dot) (e.g. the latest measurement), at rest unless ``q_dot`` is given:
        the law's initial conditions (17) have E_dot = 0, and from an arbitrary measured velocity
        its solution can leave the index's maximum (seen live: a plan resumed at 0.57 rad/s of
        the last joint spun the arm and diverged)."""
        self._q_ref = np.array(q, dtype=float)
        self._q_dot_ref = np.zeros(self.model.n) if q_dot is None else np.array(q_dot, dtype=float)
        self.controller.reset()

    def set_obstacles(self, obstacles, obstacle_set=None, safety_zone_m: float | None = None) -> None:
        """Replace the obstacles at once: their shapes (route planning) and their ``ObstacleSet``
        (the push of (21)); None or empty: no avoidance. An active goal is planned again."""
        self._obstacles = tuple(obstacles)
        self._avoidance = (
            Avoidance(self.law, obstacle_set) if obstacle_set is not None and len(obstacle_set) else None
        )
        if self._avoidance is not None:  # its compiled kernel's first call (~10 ms), not in a step
            self._avoidance(np.zeros(self.model.n), np.zeros(self.model.n))
        if safety_zone_m is not None:
            self._safety_zone_m = float(safety_zone_m)
        if self._state == State.MOVING:
            self._request_route(self._now, allow_direct=True)

    def set_goal(self, goal, t_s: float) -> State:
        """A new end-effector target P_f; pre-empts the active one. Returns the new state:
        ``moving``, or ``rejected`` with the reason (``feasibility.check_goal``: not finite,
        outside the arm's height band, inside an obstacle)."""
        goal = np.asarray(goal, dtype=float)
        if goal.shape != (self.model.m,) or not np.all(np.isfinite(goal)):
            self.reject(f"goal must be {self.model.m} finite numbers, got {np.asarray(goal).tolist()}")
            return self._state
        reason = check_goal(
            self.law, goal, self._avoidance.obstacles if self._avoidance is not None else None
        )
        if reason:
            self.reject(reason)
            return self._state
        self._goal = goal
        self._state, self._reason = State.MOVING, ""
        self._clear_motion(t_s)
        self._request_route(t_s, allow_direct=True)
        return self._state

    def reject(self, reason: str) -> None:
        """Refuse the goal (bad or impossible): hold where the plan is, say why."""
        self._state, self._reason, self._goal = State.REJECTED, reason, None
        self._cancel_route()

    def fault(self, reason: str, brake: bool = False) -> None:
        """Hold safely: without feedback on measurements that cannot be trusted (stale,
        implausible: the default), or, with ``brake``, decelerating the measured motion
        (``tracking.brake_controls``); the goal is kept so that :meth:`resume` can go on with it."""
        if self._state != State.FAULT:
            self._resume_goal = self._goal if self._state == State.MOVING else None
        self._braking = brake and (self._braking or self._state != State.FAULT)  # untrusted once: no brake
        self._state, self._reason = State.FAULT, reason
        self._cancel_route()

    @property
    def divergences(self) -> int:
        """Plans restarted from the measured state (honest tracking), over all motions."""
        return self.monitor.divergences

    def resume(self, t_s: float, q) -> State:
        """After a fault: plan the active goal again from the measured configuration at rest (the
        robot may have been kicked meanwhile; the feedback brakes it onto the plan), or go idle."""
        self.reset(q)
        goal, self._resume_goal = getattr(self, "_resume_goal", None), None
        if goal is None:
            self._state, self._reason, self._goal = State.IDLE, "", None
            return self._state
        return self.set_goal(goal, t_s)

    def close(self) -> None:
        """Stop the route worker."""
        if self.route_worker is not None:
            self.route_worker.close()

    # --- the route ------------------------------------------------------------------------
    def _clear_motion(self, t_s: float) -> None:
        self._now = self._start_t = t_s
        self._target = (
            None if self._q_ref is None else (self._planned_end_effector(), np.zeros(3), np.zeros(3))
        )
        self._path: PathTarget | None = None
        self._route_pending = False
        self._speed_cap = 0.0
        self._replans = 0
        self._kicked = False
        self._kick, self._kick_until = np.zeros(self.model.n), -np.inf
        self._stall_best, self._stall_t, self._stall_on_route = np.inf, t_s, False
        self._inside_since = self._off_since = None
        self._measured_error = None
        self.monitor.clear()

    def _planned_end_effector(self) -> np.ndarray:
        return self.law.kinematics(self._q_ref)[0]

    def _request_route(self, t_s: float, allow_direct: bool) -> None:
        if self._q_ref is None or self._goal is None:
            return
        if self.route_worker is None:
            self._follow_direct()
            return
        ee = self._planned_end_effector()
        self._target = (ee, np.zeros(3), np.zeros(3))  # hold at rest until the decision arrives
        self._path, self._route_pending = None, True
        request = request_for(
            self.footprint,
            self._q_ref,
            ee,
            self._goal,
            self._obstacles,
            self._safety_zone_m,
            self.route_settings,
            allow_direct=allow_direct,
        )
        self.route_worker.submit(request)

    def _cancel_route(self) -> None:
        self._route_pending = False
        if self.route_worker is not None:
            self.route_worker.cancel()

    def _follow_direct(self) -> None:
        self._path = None
        self._target = (self._goal, np.zeros(3), np.zeros(3))

    def _take_route(self, t_s: float) -> None:
        if not self._route_pending:
            return
        route = self.route_worker.poll()
        if route is None:
            return
        self._route_pending = False
        self._stall_best, self._stall_t = np.inf, t_s
        if route.kind == "direct":
            self._follow_direct()
            self.events.append((t_s, f"direct motion is free (search {1e3 * route.search_s:.0f} ms)"))
        elif route.kind == "route":
            s = self.route_settings
            self._path = PathTarget(route.end_effector_path, s.max_path_speed_m_s, s.path_accel_m_s2)
            self._speed_cap = 0.0
            self._target = self._path.target()
            self.events.append(
                (
                    t_s,
                    f"route of {self._path.length_m:.2f} m, {route.margin_m:.2f} m clear of floor "
                    f"obstacles (search {1e3 * route.search_s:.0f} ms)",
                )
            )
        else:
            self._stuck(route.reason)

    # --- the step -------------------------------------------------------------------------
    def step(self, t_s: float, q_meas, q_dot_meas) -> Command:
        """Advance the plan by one control period and return the command for it."""
        n = self.model.n
        q_meas, q_dot_meas = np.asarray(q_meas, dtype=float), np.asarray(q_dot_meas, dtype=float)
        self._now = t_s
        if (
            q_meas.shape != (n,)
            or q_dot_meas.shape != (n,)
            or not (np.all(np.isfinite(q_meas)) and np.all(np.isfinite(q_dot_meas)))
        ):
            self.fault("measured state is not a finite vector of the model's size")
            return self._hold_command(t_s, None, None)
        if self._q_ref is None:
            self.reset(q_meas)
        if self._state != State.MOVING:
            return self._hold_command(t_s, q_meas, q_dot_meas)
        self._take_route(t_s)
        if self._state != State.MOVING:
            return self._hold_command(t_s, q_meas, q_dot_meas)
        self._check_divergence(t_s, q_meas, q_dot_meas)
        if self._state != State.MOVING:
            return self._hold_command(t_s, q_meas, q_dot_meas)

        h = self.period_s
        q_ref, q_dot_ref = self._q_ref, self._q_dot_ref
        if self._path is not None:
            self._target = self._path.advance(h, self._speed_cap * self._lag_factor())
        if t_s >= self._kick_until:
            self._kick = np.zeros(n)
        push, damping, clearance = (
            self._avoidance(q_ref, q_dot_ref) if self._avoidance is not None else (0.0, 0.0, np.inf)
        )
        push = push + self._kick
        if self.scaling is not None:
            self.gains = self.scaling.choose(self.law, self.dynamics, q_ref, q_dot_ref, self._target, push, h)
        control_map = self.dynamics.control_map(q_ref, q_dot_ref) if self.dynamics is not None else None
        motion = self.controller.advance(
            q_ref,
            q_dot_ref,
            self._target,
            self.gains,
            push,
            damping,
            control_map,
            self.model,
            h,
            avoidance=self._avoidance,
        )
        u, u_planned, u_requested = self._controls(
            q_ref, q_dot_ref, motion.q_ddot, q_meas, q_dot_meas, control_map
        )
        command = self._command(
            t_s, u, u_planned, u_requested, q_ref, q_dot_ref, motion.q_ddot, q_meas, q_dot_meas, clearance
        )
        command.acceleration_scale = motion.acceleration_scale
        self._q_ref, self._q_dot_ref = motion.q_next, motion.q_dot_next
        if self._path is not None:
            self._update_speed_cap(u_planned, control_map)
        self._update_state(t_s, command, q_meas)
        command.state, command.reason = self._state, self._reason
        return command

    def _lag_factor(self) -> float:
        """1 while the planned end-effector keeps up with the route's target, down to 0 when
        it lags 0.3 m behind: the target waits for the robot (e.g. held back by a push)."""
        lag = float(np.linalg.norm(self._planned_end_effector() - self._target[0]))
        return float(np.clip((0.3 - lag) / 0.2, 0.0, 1.0))

    def _update_speed_cap(self, u_planned, control_map) -> None:
        """The route's speed from the control limits: the share of each actuator's remaining
        range that the planned accelerations use; above ``control_headroom`` the route slows
        in proportion, below it speeds up at its acceleration bound (online form of (31)).
        Without control limits (simulation 1) only the path's own bounds apply."""
        s = self.route_settings
        usage = 0.0
        if self.clip_controls and control_map is not None:
            u_hold = control_map[1]  # (29) with q_ddot = 0
            du = u_planned - u_hold
            room = np.where(du >= 0, self.model.u_max - u_hold, u_hold - self.model.u_min)
            usage = float(np.max(np.abs(du) / np.maximum(room, 1e-9)))
        speed = self._path.s_dot
        if usage > s.control_headroom:
            self._speed_cap = speed * s.control_headroom / usage
        else:
            self._speed_cap = min(self._speed_cap + s.path_accel_m_s2 * self.period_s, s.max_path_speed_m_s)

    def _check_divergence(self, t_s: float, q_meas, q_dot_meas) -> None:
        """Honest tracking: when the robot does not follow the plan, the plan restarts from
        where the robot is (the route, if any, is kept: its target waits for the robot, see
        :meth:`_lag_factor`); when it keeps leaving it, ``fault`` and brake. Progress is judged
        by the stall detector, never by the plan alone."""
        verdict = self.monitor.check(t_s, q_meas, self._q_ref, self._planned_end_effector())
        if verdict.action == "follow":
            return
        if self.divergences <= self.monitor.REPORTED or verdict.action == "fault":
            self.events.append((t_s, verdict.text))
        if verdict.action == "fault":
            self.fault(verdict.text, brake=True)
            return
        self.reset(q_meas, q_dot_meas)  # the robot was following: its velocity is the plan's
        if self._path is None and not self._route_pending:
            self._follow_direct()

    def _controls(self, q_ref, q_dot_ref, q_ddot_ref, q_meas, q_dot_meas, control_map):
        """(29) of the planned motion plus the PD feedback: (u, u of the plan alone, u before clipping)."""
        nu = self.model.n - self.model.k
        if self.dynamics is None:
            return np.zeros(nu), np.zeros(nu), np.zeros(nu)
        rows = self._actuated_rows
        lift = self.law.actuated_lift(q_ref)[0]
        q_ddot_fb = lift @ (
            self.tracking.kp * (q_ref[rows] - q_meas[rows])
            + self.tracking.kd * (q_dot_ref[rows] - q_dot_meas[rows])
        )
        NM, NF = control_map if control_map is not None else self.dynamics.control_map(q_ref, q_dot_ref)
        u_planned = NM @ q_ddot_ref + NF
        u_requested = u_planned + NM @ q_ddot_fb  # (29)
        u = np.clip(u_requested, self.model.u_min, self.model.u_max) if self.clip_controls else u_requested
        return u, u_planned, u_requested

    # --- the state ------------------------------------------------------------------------
    def _stuck(self, reason: str) -> None:
        self._state, self._reason = State.STUCK, reason
        self._cancel_route()

    def _update_state(self, t_s: float, command: Command, q_meas) -> None:
        stop = self.stop
        # the measured error through a first-order filter of time constant dwell/3: noise of a
        # few millimetres must not restart the dwell at every sample
        weight = min(1.0, 3.0 * self.period_s / stop.dwell_s)
        self._measured_error = (
            command.error_norm
            if self._measured_error is None
            else self._measured_error + weight * (command.error_norm - self._measured_error)
        )
        inside = (
            command.planned_error_norm <= stop.position_tolerance_m
            and np.linalg.norm(command.q_dot_ref) <= stop.speed_tolerance
            and self._measured_error <= stop.tracking_tolerance_m
        )
        self._inside_since = (
            (self._inside_since if self._inside_since is not None else t_s) if inside else None
        )
        # the plan is there, the robot is not, for a stall window: an offset the feedback cannot
        # remove (the platform's pose is not fed back, only its wheels) is planned away from there
        settled_off = (
            command.planned_error_norm <= stop.position_tolerance_m
            and np.linalg.norm(command.q_dot_ref) <= stop.speed_tolerance
            and self._measured_error > stop.tracking_tolerance_m
        )
        self._off_since = (self._off_since if self._off_since is not None else t_s) if settled_off else None
        if not (np.all(np.isfinite(self._q_ref)) and np.all(np.isfinite(self._q_dot_ref))):
            self._q_ref, self._q_dot_ref = command.q_ref, np.zeros(self.model.n)
            self.fault("planned state became non-finite", brake=True)
        elif inside and t_s - self._inside_since >= stop.dwell_s:
            self._state, self._reason = State.REACHED, ""
        elif settled_off and t_s - self._off_since >= self.route_settings.stall_window_s:
            self.events.append(
                (
                    t_s,
                    f"the plan is at the goal, the measured end-effector {1e3 * command.error_norm:.1f} "
                    "mm from it: planning from the measured state",
                )
            )
            self.reset(q_meas)
            self._off_since = None
            self._follow_direct()
        elif t_s - self._start_t >= self.time_limit_s:
            self._stuck(
                f"time limit of {self.time_limit_s:g} s reached, measured end-effector error "
                f"{command.error_norm:.3f} m"
            )
        elif self.route_worker is not None and not self._route_pending and self._stalled(t_s, command):
            self._escape(t_s, command)

    #: |q_dot| of the plan (mixed units) above which it is in motion, not stalled
    STALL_SPEED = 0.05
    #: planned end-effector error below which the last approach is left to the law (m)
    FINAL_APPROACH_M = 0.05

    def _stalled(self, t_s: float, command: Command) -> bool:
        """No progress for the stall window while the plan is not already there: along a route
        the arc length must grow by ``stall_progress_m``; towards the goal the planned error
        must shrink by that much, or by a quarter of itself when that is less (near the goal
        it converges exponentially by (14), which is not a stall). A plan still in motion
        towards the goal (an overshoot) is not stalled either, nor is a plan within
        ``FINAL_APPROACH_M`` of the goal off a route (the law converges there by (14); the
        time limit ends it if not)."""
        on_route = self._path is not None and not self._path.finished
        if not on_route and command.planned_error_norm <= self.FINAL_APPROACH_M:
            return False
        if not on_route and float(np.linalg.norm(command.q_dot_ref)) > self.STALL_SPEED:
            self._stall_t = t_s
            return False
        if on_route != self._stall_on_route:
            self._stall_on_route, self._stall_best, self._stall_t = on_route, np.inf, t_s
        distance = self._path.length_m - self._path.s if on_route else command.planned_error_norm
        s = self.route_settings
        if distance < self._stall_best - min(s.stall_progress_m, 0.25 * self._stall_best):
            self._stall_best, self._stall_t = distance, t_s
            return False
        return t_s - self._stall_t > s.stall_window_s

    def _escape(self, t_s: float, command: Command) -> None:
        """A stall: kick first (saddle points, Sec. 3.2), then a route from here, then stuck."""
        s = self.route_settings
        self._stall_best, self._stall_t = np.inf, t_s
        where = (
            f"platform at ({self._q_ref[0]:.2f}, {self._q_ref[1]:.2f}) m, "
            f"measured error {command.error_norm:.2f} m"
        )
        if not self._kicked and self._path is None:
            self._kicked = True
            self._kick = self._rng.normal(0.0, s.kick_accel / np.sqrt(self.model.n), self.model.n)
            self._kick_until = t_s + s.kick_duration_s
            self.events.append((t_s, f"stopped short of the goal ({where}): acceleration kick"))
            return
        if self._replans >= s.max_routes:
            self._stuck(f"stopped short of the goal ({where}) after {self._replans} re-plans")
            return
        self._replans += 1
        self.events.append((t_s, f"stopped short of the goal ({where}): new route from here"))
        self._request_route(t_s, allow_direct=False)

    # --- commands -------------------------------------------------------------------------
    def _command(
        self, t_s, u, u_planned, u_requested, q_ref, q_dot_ref, q_ddot_ref, q_meas, q_dot_meas, clearance
    ) -> Command:
        target = self._goal if self._goal is not None else self._planned_end_effector()
        f_ref, A_qd, _ = self.law.monitor(q_ref, q_dot_ref)
        f_meas, _, w_meas = self.law.monitor(q_meas, q_dot_meas)
        return Command(
            t_s=t_s,
            u=u,
            u_planned=u_planned,
            u_requested=u_requested,
            q_ref=q_ref.copy(),
            q_dot_ref=q_dot_ref.copy(),
            q_ddot_ref=q_ddot_ref,
            state=self._state,
            reason=self._reason,
            error_norm=float(np.linalg.norm(f_meas - target)),
            planned_error_norm=float(np.linalg.norm(f_ref - target)),
            manipulability=float(w_meas[0]),
            min_clearance=float(clearance),
            constraint_residual=float(np.linalg.norm(A_qd)),
            gains=(float(self.gains.lambda_v[0]), float(self.gains.lambda_l[0])),
            following_route=self._path is not None and not self._path.finished,
        )

    def _hold_command(self, t_s: float, q_meas, q_dot_meas) -> Command:
        """Hold the last planned configuration at rest (idle, final and fault states), or, in a
        ``fault`` on trusted measurements, brake the measured motion where the robot is."""
        n, nu = self.model.n, self.model.n - self.model.k
        if self._q_ref is None:
            if q_meas is None:  # nothing to hold yet: no torque, and no made-up reference
                zero = np.zeros(n)
                return Command(
                    t_s=t_s,
                    u=np.zeros(nu),
                    u_planned=np.zeros(nu),
                    u_requested=np.zeros(nu),
                    q_ref=zero,
                    q_dot_ref=zero,
                    q_ddot_ref=zero,
                    state=self._state,
                    reason=self._reason,
                    error_norm=0.0,
                    planned_error_norm=0.0,
                    manipulability=0.0,
                )
            self.reset(q_meas)
        self._q_dot_ref = np.zeros(n)
        braking = (
            self._state == State.FAULT and self._braking and q_meas is not None and self.dynamics is not None
        )
        if braking:  # stop where the robot is, not where the plan was
            self._q_ref = np.array(q_meas, dtype=float)
            u_planned = u_requested = brake_controls(
                self.law, self.dynamics, self._actuated_rows, q_meas, q_dot_meas
            )
            u = np.clip(u_requested, self.model.u_min, self.model.u_max)  # a guard: within them by scaling
        elif self._state == State.FAULT or q_meas is None:
            q_meas, q_dot_meas = self._q_ref, np.zeros(n)  # no feedback on a state we cannot trust
        q_ref = self._q_ref
        if not braking:
            u, u_planned, u_requested = self._controls(
                q_ref, self._q_dot_ref, np.zeros(n), q_meas, q_dot_meas, None
            )
        clearance = self._avoidance(q_ref, self._q_dot_ref)[2] if self._avoidance is not None else np.inf
        return self._command(
            t_s, u, u_planned, u_requested, q_ref, self._q_dot_ref, np.zeros(n), q_meas, q_dot_meas, clearance
        )
