"""The planner: one step per control cycle — plan the way, then move by law (26).

``Planner.step(StepInput) -> StepOutput`` (``step_io.py``, as ruckig's ``update``) takes the
time, the latest measurement with its age, and any new goal or obstacles; it returns the
controls u for the next control period (zero-order hold), the planned reference, a typed
status and the diagnostics. Offline runs (``core/runner.py``) and the ROS planner node call the
same step, so the two differ only in how measurements arrive and commands leave, and every
supervision path (hold on stale or implausible measurements, resume, braking fault, re-plan)
runs offline in simulated time.

From outside in, each part an object with one job:

* **Supervise** (``supervision.py``): the state and its reason, the goal, the hold on
  measurements that cannot be used, and the resume once they can.
* **Plan the way** (:class:`~.plan.RouteFollower`; searches in a worker, ``route_worker.py``).
  When a goal arrives, or the obstacles change, the route search decides whether the direct
  motion of (26) is free or returns a route of the whole robot; the control step never waits
  for it and keeps the robot at rest on the law meanwhile.
* **Move** (:class:`~.plan.Plan`). The law (26) (``law_controller.py``, or Galicki's (32))
  integrates the planned motion towards the goal, or towards the moving target of a route
  (``target_path.py``, C^2, timed online from the planned controls' headroom), with the push
  of (21) from the obstacles (:class:`Push`). The controls are (29) of the planned motion plus
  a PD feedback on the measured state ("free room for on-line feedback control", Sec. 4).
* **Watch** (``tracking.py``, ``progress.py``). When the measured state leaves the plan by more
  than the tracking tolerances, the plan restarts from the measured state; a robot that keeps
  leaving it is a braking ``fault``. A stop short of the goal gets a kick, then a new route
  from where the robot is, then ``stuck``; so does a robot that makes no measured progress.
"""

from __future__ import annotations

import numpy as np

from ..law.planning_law import Gains, PlanningLaw
from ..sim.dynamics import Dynamics
from .command import Command, State
from .feasibility import check_goal
from .law_controller import LawController
from .plan import Plan, Push, RouteFollower, actuated_rows
from .progress import Next, ProgressWatch
from .route_search import Footprint, RouteKind
from .route_worker import InlineRouteWorker
from .settings import PlannerSettings
from .step_io import ObstacleUpdate, Status, StepInput, StepOutput, input_problem
from .supervision import WAIT_REST_SPEED, Supervision
from .target_path import PathTarget
from .tracking import Action, TrackingMonitor, brake_controls
from .world_change import WorldChange, described, swept_path


class Planner:
    """Law (26) with controls (29) for one robot model; strategies are given at construction:
    ``controller`` (``LawController`` or ``GalickiController``; ``protocols.Controller``),
    ``scaling`` (``OnlineScaling`` or None for constant gains), ``route_worker`` (a factory of
    the ``protocols.RouteWorker`` where route searches run; None: no route planning)."""

    def __init__(
        self,
        law: PlanningLaw,
        gains: Gains,
        dynamics: Dynamics | None = None,
        settings: PlannerSettings = PlannerSettings(),
        *,
        controller=None,
        scaling=None,
        route_worker=InlineRouteWorker,
    ):
        model = law.model
        self.law, self.dynamics, self.settings, self.gains = law, dynamics, settings, gains
        self.controller = controller if controller is not None else LawController(law, settings.clip_controls)
        self.scaling = scaling
        worker = route_worker() if callable(route_worker) and settings.route.enabled else None
        self.route = RouteFollower(worker, Footprint.of(model), settings.route)
        self.plan = Plan(model.n)
        self.push = Push(law)
        self.monitor = TrackingMonitor(law, settings.tracking)  # measured against planned state
        self.watch = ProgressWatch(
            settings.stop, settings.route, settings.time_limit_s, settings.period_s, model.n
        )
        self.supervision = Supervision(settings.supervision)
        self.world_change = WorldChange()  # which obstacle updates really change the plan
        self._route_paths = None  # (platform poses, end-effector points) of the route followed
        self._search_again = False  # waiting, and the obstacles changed
        self.route_requests = 0  # route searches asked for, over all motions
        self.events: list[tuple[float, str]] = []  # what the planner decided, for reports
        self._warm_up()

    def _warm_up(self) -> None:
        """Pay the one-time costs now, not in the first control step of a motion: the
        dynamics' generated code is compiled on first use (~30 ms) and the first spline of a
        route target loads scipy's code (~15 ms); live, either would overrun a period."""
        zeros = np.zeros(self.model.n)
        if self.dynamics is not None:
            self.dynamics.control_map(zeros, zeros)
        if self.route.enabled:
            PathTarget(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 1.0, 0.0]]), 1.0, 1.0).advance(
                0.01, 1.0
            )
            if hasattr(self.controller, "platform_task"):  # its generated code, loaded (or compiled) once
                self.controller.platform_task

    # --- public state ---------------------------------------------------------------------
    @property
    def model(self):
        return self.law.model

    @property
    def period_s(self) -> float:
        return self.settings.period_s

    @property
    def state(self) -> State:
        return self.supervision.state

    @property
    def reason(self) -> str:
        return self.supervision.reason

    @property
    def goal(self):
        goal = self.supervision.goal
        return None if goal is None else goal.copy()

    @property
    def reference(self):
        return self.plan.q, self.plan.q_dot

    @property
    def divergences(self) -> int:
        """Plans restarted from the measured state (honest tracking), over all motions."""
        return self.monitor.divergences

    # --- inputs outside the step (set-up, offline shorthand, last-resort hold) -------------
    def reset(self, q, q_dot=None) -> None:
        """Plan from (q, q_dot), at rest unless ``q_dot`` is given (``Plan.restart``)."""
        self.plan.restart(q, q_dot)
        self.controller.reset()

    def set_obstacles(self, update: ObstacleUpdate, t_s: float = 0.0) -> None:
        """Replace the obstacles at once. Only a real change (``world_change.py``: not a re-sort,
        not a move within the tolerance) that touches the plan's swept path plans an active goal
        again; while ``waiting``, any real change (a removal too) searches again."""
        change = self.world_change.update(update.specs, t_s, getattr(update, "keys", None))
        self.route.obstacles = tuple(update.specs)
        if update.safety_zone_m is not None:
            self.route.safety_zone_m = update.safety_zone_m
        self.push.use(update.obstacle_set)
        self._aim()
        if not change.changed:
            return
        if self.supervision.waiting:
            self._search_again = True
        elif self.supervision.moving and self.world_change.touches(
            change, self._swept(), self.route.safety_zone_m, self.route.footprint
        ):
            self.events.append((t_s, f"obstacles changed on the way ({described(change)}): planning again"))
            self._request_route(allow_direct=True, keep_plan=True)

    def _swept(self):
        """The plan's swept path (``world_change.swept_path``); None while a search is pending."""
        if self.plan.empty or self.route.pending or self.supervision.goal is None:
            return None
        paths = self._route_paths if self.plan.path is not None else None
        return swept_path(self.plan.q, self._planned_end_effector(), self.supervision.goal, paths)

    def set_goal(self, goal, t_s: float) -> State:
        """A new end-effector target P_f; pre-empts the active one. Returns the new state:
        ``moving``, or ``rejected`` with the reason (``feasibility.check_goal``: not finite,
        outside the arm's height band, inside an obstacle)."""
        goal = np.asarray(goal, dtype=float)
        self.supervision.shown_goal = goal
        if goal.shape != (self.model.m,) or not np.all(np.isfinite(goal)):
            self.reject(f"goal must be {self.model.m} finite numbers, got {np.asarray(goal).tolist()}")
            return self.state
        reason = check_goal(self.law, goal, self.push.obstacle_set)
        if reason:
            self.reject(reason)
            return self.state
        self.supervision.start(goal)
        self._aim()
        self.watch.clear(t_s)
        self.monitor.clear()
        if not self.plan.empty:
            self.plan.wait_at(self._planned_end_effector())
        self._request_route(allow_direct=True)
        return self.state

    def reject(self, reason: str) -> None:
        """Refuse the goal (bad or impossible): hold where the plan is, say why."""
        self.supervision.reject(reason)
        self.route.cancel()

    def fault(self, reason: str, brake: bool = False) -> None:
        """Hold safely (``Supervision.fault``); the goal is kept for the resume."""
        self.supervision.fault(reason, brake)
        self.route.cancel()

    def close(self) -> None:
        """Stop the route worker."""
        self.route.close()

    # --- the step -------------------------------------------------------------------------
    def step(self, inp: StepInput | float, q_meas=None, q_dot_meas=None) -> StepOutput:
        """One control period: the command for it, the status and the diagnostics.
        ``step(t_s, q, q_dot)`` is short for ``step(StepInput.of(t_s, q, q_dot))``."""
        if not isinstance(inp, StepInput):
            inp = StepInput.of(inp, q_meas, q_dot_meas)
        since = len(self.events)
        problem = input_problem(inp, self.model.n)
        if problem:
            self.fault(problem)
            command = self._hold_command(inp.t_s, None)
        else:
            if inp.obstacles is not None:
                self.set_obstacles(inp.obstacles, inp.t_s)
            if self._supervise(inp):
                command = self._hold_command(inp.t_s, None)  # no feedback on untrusted measurements
            else:
                command = self._move(inp.t_s, inp.measured.q, inp.measured.q_dot)
        sup = self.supervision
        return StepOutput(
            command,
            Status(sup.state, sup.reason),
            goal=sup.shown_goal,
            replans=self.divergences,
            measurement_age_s=inp.measured.age_s if inp.measured is not None else np.inf,
            measurement_timeout_s=sup.timeout_s,
            events=tuple(self.events[since:]),
        )

    def _supervise(self, inp: StepInput) -> bool:
        """Goals and the measurement hold (``supervision.py``); True: hold without feedback."""
        sup, m, t = self.supervision, inp.measured, inp.t_s
        problem = sup.judge(inp)
        release = bool(sup.hold) and not problem
        fresh_goal = inp.goal is not None and not inp.goal_error and not sup.is_active(inp.goal)
        if m is not None and (self.plan.empty or release or (fresh_goal and not sup.active and not sup.hold)):
            self.reset(m.q)  # plan from where the robot is, at rest
        if release:
            self.events.append((t, f"measurements good again after: {sup.hold}; resuming"))
            goal = sup.release()
            if goal is not None:
                self.set_goal(goal, t)
        if inp.goal is not None:
            self._take_goal(inp)
        if problem:
            if sup.hold_on(problem):
                self.route.cancel()
                self.events.append((t, f"fault: {problem}; holding"))
            return True
        return False

    def _take_goal(self, inp: StepInput) -> None:
        """Every goal: ``moving`` or ``rejected`` at once. While moving, the plan goes on from
        its own state (within the tracking tolerances of the measured one): a restart at rest
        would brake the robot on the feedback (control jumps of 50-97 % of the ranges were
        measured offline for a pre-emption at 0.6 m/s)."""
        sup = self.supervision
        goal = np.asarray(inp.goal, dtype=float)
        if inp.goal_error:
            sup.shown_goal = goal
            self.reject(inp.goal_error)
        elif sup.is_active(goal):
            sup.shown_goal = goal  # a repeating publisher: the plan goes on
        elif self.set_goal(goal, inp.t_s) == State.MOVING and sup.hold:
            self.fault(sup.hold + "; the goal resumes with good measurements")

    def _move(self, t_s: float, q_meas, q_dot_meas) -> Command:
        """The law's period when moving (else the hold)."""
        measured, sup = (q_meas, q_dot_meas), self.supervision
        if not sup.active:
            return self._hold_command(t_s, measured)
        if sup.waiting and not self.route.pending and (self._search_again or sup.search_due(t_s)):
            self._search_again, sup.searched_s = False, t_s
            self._request_route(allow_direct=True, keep_plan=True)  # the plan brakes on meanwhile
        self._take_route(t_s)
        if sup.waiting and not self.route.pending and np.linalg.norm(self.plan.q_dot) < WAIT_REST_SPEED:
            return self._hold_command(t_s, measured)  # braked to rest along the plan: hold there
        if sup.active:
            self._check_divergence(t_s, q_meas, q_dot_meas)
        if not sup.active:
            return self._hold_command(t_s, measured)
        plan, h = self.plan, self.period_s
        q_ref, q_dot_ref = plan.q, plan.q_dot
        plan.advance_target(h, self._lag_factor())
        push, damping, clearance = self.push(q_ref, q_dot_ref)
        push = push + self.watch.kick(t_s)
        if self.scaling is not None:
            self.gains = self.scaling.choose(self.law, self.dynamics, q_ref, q_dot_ref, plan.target, push, h)
        control_map = self.dynamics.control_map(q_ref, q_dot_ref) if self.dynamics is not None else None
        platform_target = plan.path.platform_target() if plan.path is not None else None
        motion = self.controller.advance(
            q_ref, q_dot_ref, plan.target, self.gains, push, damping, control_map, self.model, h,
            avoidance=self.push.avoidance, platform_target=platform_target,
        )  # fmt: skip
        command = self._command(
            t_s, q_ref, q_dot_ref, motion.q_ddot, measured, clearance, control_map, motion.acceleration_scale
        )
        if not np.all(np.isfinite(command.u)):
            self.fault("the planner produced non-finite controls; holding")
            return self._hold_command(t_s, None)
        plan.q, plan.q_dot = motion.q_next, motion.q_dot_next
        if plan.path is not None:
            limits_map = control_map if self.settings.clip_controls else None
            plan.update_speed_cap(command.u_planned, limits_map, self.model, self.settings.route, h)
        if sup.moving:
            self._judge(t_s, command, q_meas)
        command.state, command.reason = self.state, self.reason
        return command

    # --- the route ------------------------------------------------------------------------
    def _aim(self) -> None:
        """The push, and the route's zones, for the active goal (``Push.aim``)."""
        used = self.push.aim(self.supervision.goal)
        full = self.push.obstacle_set
        self.route.goal_zones = used.safety_zone_m if used is not None and used is not full else None

    def _planned_end_effector(self) -> np.ndarray:
        return self.law.kinematics(self.plan.q)[0]

    def _request_route(self, allow_direct: bool, keep_plan: bool = False) -> None:
        """Search a way from the plan's own state; meanwhile hold at rest, or with ``keep_plan``
        (the obstacles changed on the way) go on with the current plan until the decision."""
        goal = self.supervision.goal
        if self.plan.empty or goal is None:
            return
        if not self.route.enabled:
            self.plan.wait_at(goal)  # the direct motion
            return
        ee = self._planned_end_effector()
        if not keep_plan:
            self.plan.wait_at(ee)  # hold at rest until the decision arrives
        self.route_requests += 1
        self.route.request(self.plan.q, ee, goal, allow_direct)

    def _take_route(self, t_s: float) -> None:
        route = self.route.poll()
        if route is None:
            return
        self.watch.restart_stall(t_s)
        if route.kind != RouteKind.NONE and self.supervision.waiting:
            self.events.append((t_s, "a way is free again: moving on"))
            self.supervision.resume()
        self._route_paths = (route.platform_path, route.end_effector_path)  # used while one is followed
        if route.kind == RouteKind.DIRECT:
            self.plan.wait_at(self.supervision.goal)
            self.events.append((t_s, f"direct motion is free (search {1e3 * route.search_s:.0f} ms)"))
        elif route.kind == RouteKind.ROUTE:
            s = self.settings.route
            directions = route.directions if len(route.directions) else None
            self.plan.follow_path(
                PathTarget(
                    route.end_effector_path, s.max_path_speed_m_s, s.path_accel_m_s2,
                    platform_poses=route.platform_path, directions=directions,
                ),
                self.law.kinematics(self.plan.q)[1] @ self.plan.q_dot,
            )  # fmt: skip
            self.push.follow(route)
            self.events.append(
                (
                    t_s,
                    f"route of {self.plan.path.length_m:.2f} m, {route.margin_m:.2f} m clear of floor "
                    f"obstacles (search {1e3 * route.search_s:.0f} ms)",
                )
            )
        elif self.supervision.goal is not None:
            if not self.supervision.waiting:
                self.events.append((t_s, f"no way is free now ({route.reason}): waiting"))
                ee_velocity = self.law.kinematics(self.plan.q)[1] @ self.plan.q_dot
                self.plan.brake_along(
                    self._planned_end_effector(), ee_velocity, self.settings.route.path_accel_m_s2
                )
            self.supervision.wait(route.reason, t_s)
        else:
            self._stuck(route.reason)

    def _lag_factor(self) -> float:
        """1 while the planned end-effector keeps up with the route's target, down to 0 when
        it lags 0.3 m behind: the target waits for the robot (e.g. held back by a push)."""
        if self.plan.path is None:
            return 1.0
        lag = float(np.linalg.norm(self._planned_end_effector() - self.plan.target[0]))
        return float(np.clip((0.3 - lag) / 0.2, 0.0, 1.0))

    # --- the watch ------------------------------------------------------------------------
    def _check_divergence(self, t_s: float, q_meas, q_dot_meas) -> None:
        """Honest tracking: when the robot does not follow the plan, the plan restarts from
        where the robot is (the route, if any, is kept: its target waits for the robot, see
        :meth:`_lag_factor`); when it keeps leaving it, ``fault`` and brake. Progress is judged
        by the progress watch, never by the plan alone."""
        verdict = self.monitor.check(t_s, q_meas, self.plan.q, self._planned_end_effector())
        if verdict.action == Action.FOLLOW:
            return
        if self.divergences <= self.monitor.REPORTED or verdict.action == Action.FAULT:
            self.events.append((t_s, verdict.text))
        if verdict.action == Action.FAULT:
            self.fault(verdict.text, brake=True)
            return
        self.reset(q_meas, q_dot_meas)  # the robot was following: its velocity is the plan's
        if self.plan.path is None and not self.route.pending and self.supervision.moving:
            self.plan.wait_at(self.supervision.goal)

    def _stuck(self, reason: str) -> None:
        self.supervision.stuck(reason)
        self.route.cancel()

    def _judge(self, t_s: float, command: Command, q_meas) -> None:
        if not (np.all(np.isfinite(self.plan.q)) and np.all(np.isfinite(self.plan.q_dot))):
            self.plan.restart(command.q_ref)
            self.fault("planned state became non-finite", brake=True)
            return
        searching = self.route.pending if self.route.enabled else None
        verdict = self.watch.judge(t_s, command, self.supervision.goal, self.plan.path, searching)
        if verdict.text and verdict.next != Next.STUCK:  # stuck: the reason says it
            self.events.append((t_s, verdict.text))
        if verdict.next == Next.REACHED:
            self.supervision.reached()
        elif verdict.next == Next.SETTLED_OFF:
            self.reset(q_meas)
            self.plan.wait_at(self.supervision.goal)
        elif verdict.next == Next.STUCK:
            self._stuck(verdict.text)
        elif verdict.next == Next.NEW_ROUTE:
            self._request_route(allow_direct=False)

    # --- commands -------------------------------------------------------------------------
    def _controls(self, q_ref, q_dot_ref, q_ddot_ref, measured, control_map):
        """(29) of the planned motion plus the PD feedback on ``measured`` (q, q_dot):
        (u, u of the plan alone, u before clipping)."""
        nu = self.model.n - self.model.k
        if self.dynamics is None:
            return np.zeros(nu), np.zeros(nu), np.zeros(nu)
        q_meas, q_dot_meas = measured
        rows, tracking = actuated_rows(self.model), self.settings.tracking
        lift = self.law.actuated_lift(q_ref)[0]
        q_ddot_fb = lift @ (
            tracking.kp * (q_ref[rows] - q_meas[rows]) + tracking.kd * (q_dot_ref[rows] - q_dot_meas[rows])
        )
        control_map = control_map if control_map is not None else self.dynamics.control_map(q_ref, q_dot_ref)
        u_planned = Dynamics.affine_controls(control_map, q_ddot_ref)  # (29)
        u_requested = u_planned + control_map[0] @ q_ddot_fb  # ... plus the feedback's share
        clip = self.settings.clip_controls
        u = np.clip(u_requested, self.model.u_min, self.model.u_max) if clip else u_requested
        return u, u_planned, u_requested

    def _command(
        self, t_s, q_ref, q_dot_ref, q_ddot_ref, measured, clearance, control_map=None, scale=1.0, u=None
    ):
        """The command of the period: controls (29) with feedback on ``measured`` (or ``u``,
        all three alike), and the step's figures (``scale``: the controller's acceleration scale)."""
        if u is None:
            u, u_planned, u_requested = self._controls(q_ref, q_dot_ref, q_ddot_ref, measured, control_map)
        else:
            u_planned = u_requested = u
            u = np.clip(u, self.model.u_min, self.model.u_max)  # a guard: within them by scaling
        goal = self.supervision.goal
        target = goal if goal is not None else self._planned_end_effector()
        f_ref, A_qd, _ = self.law.monitor(q_ref, q_dot_ref)
        f_meas, _, w_meas = self.law.monitor(*measured)
        return Command(
            t_s=t_s,
            u=u,
            u_planned=u_planned,
            u_requested=u_requested,
            q_ref=q_ref.copy(),
            q_dot_ref=q_dot_ref.copy(),
            q_ddot_ref=q_ddot_ref,
            state=self.state,
            reason=self.reason,
            error_norm=float(np.linalg.norm(f_meas - target)),
            planned_error_norm=float(np.linalg.norm(f_ref - target)),
            manipulability=float(w_meas[0]),
            min_clearance=float(clearance),
            constraint_residual=float(np.linalg.norm(A_qd)),
            gains=(float(self.gains.lambda_v[0]), float(self.gains.lambda_l[0])),
            acceleration_scale=scale,
            following_route=self.plan.on_route,
            end_effector=f_meas,
        )

    def _hold_command(self, t_s: float, measured) -> Command:
        """Hold the last planned configuration at rest (idle, final and fault states), or, in a
        ``fault`` on trusted measurements, brake the measured motion where the robot is.
        ``measured`` (q, q_dot), or None: no feedback."""
        n, nu = self.model.n, self.model.n - self.model.k
        plan = self.plan
        if plan.empty:  # nothing measured yet, nothing to hold: no torque, and no made-up reference
            zero, u0 = np.zeros(n), np.zeros(nu)
            return Command(
                t_s, u0, u0, u0, zero, zero, zero, self.state, self.reason, 0.0, 0.0, 0.0
            )  # fmt: skip
        plan.q_dot = np.zeros(n)
        sup, u = self.supervision, None
        if sup.state == State.FAULT and sup.braking and measured is not None and self.dynamics is not None:
            plan.q = np.array(measured[0], dtype=float)  # stop where the robot is, not where the plan was
            u = brake_controls(self.law, self.dynamics, actuated_rows(self.model), *measured)
        elif sup.state == State.FAULT or measured is None:
            measured = (plan.q, np.zeros(n))  # no feedback on a state we cannot trust
        clearance = self.push(plan.q, plan.q_dot)[2]
        return self._command(t_s, plan.q, plan.q_dot, np.zeros(n), measured, clearance, u=u)
