"""The planner: one step per control cycle (law (26) + controls (29) + status).

``Planner.step(t_s, q_measured, q_dot_measured)`` returns a :class:`Command`: the controls u
for the next control period (zero-order hold), the planned reference state and a status.
Offline runs (``core/runner.py``) and the ROS planner node call the same step, so the two
differ only in how measurements arrive and commands leave.

The planned trajectory is the solution of (26) integrated with RK4 at the control rate from
the state at which the goal arrived (the paper's method is a planner). The controls are the
planned controls (29) of that trajectory plus a tracking feedback on the measured state
("free room for on-line feedback control", Sec. 4), so the plant follows the plan under the
friction and disturbances of simulation 3.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .global_layer import (StallDetector, TargetTrajectory, end_effector_waypoints, floor_discs,
                           route_platform)
from ..base.integrator import rk4_step
from ..law.planning_law import Gains, PlanningLaw


class State:
    """Planner states (contract: ``/planner/status`` message)."""

    IDLE = "idle"
    MOVING = "moving"
    REACHED = "reached"
    STUCK = "stuck"
    REJECTED = "rejected"
    FAULT = "fault"


FINAL_STATES = (State.REACHED, State.STUCK, State.REJECTED, State.FAULT)


@dataclass(frozen=True)
class StopCriterion:
    """The task is reached when the planned end-effector error and joint speed are below
    these tolerances and the measured end-effector error is below ``tracking_tolerance_m``,
    all of them for ``dwell_s`` without interruption."""

    position_tolerance_m: float = 1e-3
    speed_tolerance: float = 1e-2          # |q_dot| (mixed units: m/s and rad/s)
    tracking_tolerance_m: float = 5e-3
    dwell_s: float = 0.3                   # ... continuously for this long (noisy measurements)


@dataclass(frozen=True)
class TrackingGains:
    """PD feedback on the actuated coordinates, as accelerations: Kp (1/s^2), Kd (1/s)."""

    kp: float = 400.0
    kd: float = 40.0


@dataclass(frozen=True)
class GlobalLayerSettings:
    """Escape from stops short of the goal (``core/planning/global_layer.py``)."""

    enabled: bool = True
    kick_accel: float = 0.5          # magnitude of the random acceleration kick (SI units)
    kick_duration_s: float = 0.5
    max_routes: int = 3
    route_margin_m: float = 0.12     # clearance added to the platform's half-width
    target_speed_m_s: float = 0.35  # route speed at time scale 1 (the gains of simulation 1)
    reference_lambda_v: float = 3.6  # the gain lambda_v of time scale 1
    seed: int = 0


@dataclass
class Command:
    """What the planner asks for during the next control period."""

    t_s: float
    u: np.ndarray                 # controls (n - k), paper sign convention
    q_ref: np.ndarray             # planned state at t_s
    q_dot_ref: np.ndarray
    q_ddot_ref: np.ndarray
    state: str
    reason: str = ""
    error_norm: float = float("nan")          # |f(q_measured) - P_f|
    manipulability: float = float("nan")      # w(q_measured)
    min_clearance: float = float("inf")       # of the planned configuration
    constraint_residual: float = 0.0          # |A(q_ref) q_dot_ref|
    gains: tuple[float, float] = (float("nan"), float("nan"))
    details: dict = field(default_factory=dict)


class Planner:
    """Planning law (26) with controls (29) for one robot model."""

    def __init__(self, law: PlanningLaw, gains: Gains, dynamics=None, control_rate_hz: float = 100.0,
                 stop: StopCriterion = StopCriterion(), tracking: TrackingGains = TrackingGains(),
                 time_limit_s: float = 120.0, clip_controls: bool = True,
                 global_layer: GlobalLayerSettings = GlobalLayerSettings()):
        self.law = law
        self.model = law.model
        self.gains = gains
        self.dynamics = dynamics
        self.period_s = 1.0 / control_rate_hz
        self.stop = stop
        self.tracking = tracking
        self.time_limit_s = time_limit_s
        self.clip_controls = clip_controls
        self.perturbation = None          # Avoidance: (q, q_dot) -> (push, damping, min_clearance)
        self.obstacle_specs = ()          # the obstacles as specs, for the global layer's search
        self.scaling = None               # OnlineScaling: gains from (31) at every step
        self.galicki = None               # GalickiController: controller (32) instead of law (26)
        self._q_ddot_o = np.zeros(self.model.n)
        self._damping = 0.0
        self._clearance = float("inf")
        self._near_singular = False
        self._cond_countdown = 0
        self._inside_since = None
        self._scale = 1.0
        self.global_layer = global_layer
        self._stall = StallDetector()
        self._rng = np.random.default_rng(global_layer.seed)
        self._kick = np.zeros(self.model.n)
        self._kick_until = -np.inf
        self._escapes = 0
        self._routes = 0
        self._trajectory = None
        self.events: list[tuple[float, str]] = []   # what the global layer did, for reports
        self.state = State.IDLE
        self.reason = ""
        self.goal = None
        self._target = (np.zeros(self.model.m),) * 3
        self._q_ref = None
        self._q_dot_ref = None
        self._start_t = 0.0
        B = self.model.input_matrix()
        self._actuated_rows = np.flatnonzero(np.any(B != 0, axis=1))

    # --- inputs ---------------------------------------------------------------------------
    def reset(self, q: np.ndarray, q_dot: np.ndarray | None = None) -> None:
        """Start planning from (q, q_dot) (e.g. the first measurement)."""
        self._q_ref = np.array(q, dtype=float)
        self._q_dot_ref = np.zeros(self.model.n) if q_dot is None else np.array(q_dot, dtype=float)

    def set_goal(self, goal, t_s: float) -> None:
        """A new end-effector target P_f; pre-empts the active one (state ``moving``)."""
        goal = np.asarray(goal, dtype=float)
        if goal.shape != (self.model.m,) or not np.all(np.isfinite(goal)):
            self._reject(f"goal must be {self.model.m} finite numbers, got {goal.tolist()}")
            return
        self.goal = goal
        self._target = (goal, np.zeros(self.model.m), np.zeros(self.model.m))
        self._start_t = t_s
        self.state = State.MOVING
        self.reason = ""
        self._stall.reset(t_s, np.inf)
        self._inside_since = None
        self._escapes = self._routes = 0
        self._trajectory = None
        self._kick_until = -np.inf

    def _reject(self, reason: str) -> None:
        self.state = State.REJECTED
        self.reason = reason
        self.goal = None

    @property
    def reference(self):
        return self._q_ref, self._q_dot_ref

    # --- the step -------------------------------------------------------------------------
    def _acceleration(self, q: np.ndarray, q_dot: np.ndarray) -> np.ndarray:
        """Law (26); the push of the perturbation (21) is held over the control period
        (evaluated once per step at its start, like the controls)."""
        target, target_dot, target_ddot = self._target
        g = self.gains
        law = self.law.acceleration_damped if self._near_singular else self.law.acceleration
        return law(q, q_dot, target, target_dot, target_ddot, g.lambda_v, g.lambda_l, g.lambda_ll, self._q_ddot_o)[0]

    #: condition number of [E^I_q; A] above which the law is solved by damped least squares
    COND_LIMIT = 1e5

    #: control steps between two checks of the conditioning (it changes over seconds, not steps)
    COND_CHECK_EVERY = 5

    def _check_conditioning(self, t_s: float, q, q_dot) -> None:
        self._cond_countdown -= 1
        if self._cond_countdown > 0:
            return
        self._cond_countdown = self.COND_CHECK_EVERY
        g = self.gains
        P, P_dot, P_ddot = self._target
        K = self.law.acceleration_damped(q, q_dot, P, P_dot, P_ddot, g.lambda_v, g.lambda_l, g.lambda_ll,
                                         self._q_ddot_o)[1]
        near = bool(np.linalg.cond(K) > self.COND_LIMIT)
        if near and not self._near_singular and not any("singular" in e for _, e in self.events):
            self.events.append((t_s, "[E^I_q; A] nearly singular: law solved by damped least squares"))
        self._near_singular = near

    def _galicki_velocity(self, q: np.ndarray) -> np.ndarray:
        if self.perturbation is not None:
            grad, penalty = self.perturbation.penalty_gradient(q)
        else:
            grad, penalty = np.zeros(self.model.n), 0.0
        return self.galicki.velocity(q, self._target[0], grad, penalty)[0]

    def _advance_galicki(self, q_ref, q_dot_ref):
        """Controller (32): q_dot = N eta(q), integrated with RK4; the planned acceleration of the
        period is its velocity change (the velocity leaves rest with a jump, as in [9])."""
        h = self.period_s
        k1 = self._galicki_velocity(q_ref)
        k2 = self._galicki_velocity(q_ref + 0.5 * h * k1)
        k3 = self._galicki_velocity(q_ref + 0.5 * h * k2)
        k4 = self._galicki_velocity(q_ref + h * k3)
        q_next = q_ref + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        q_dot_next = self._galicki_velocity(q_next)
        return q_next, q_dot_next, (q_dot_next - q_dot_ref) / h

    #: fraction of each control range kept free for the tracking feedback
    FEEDBACK_MARGIN = 0.03

    def _acceleration_scale(self, q, q_dot, q_ddot, control_map) -> float:
        """Largest s in [0, 1] for which the planned controls of q_ddot_c + s (q_ddot - q_ddot_c)
        stay within the limits (less a margin for the feedback).

        q_ddot_c = N_dot eta is the acceleration that only keeps the constraints (eta_dot = 0):
        scaling the rest, N eta_dot, keeps A q_dot = 0 exactly, and u is affine in s by (29).
        This is the trajectory-scaling idea of Sec. 3.3 applied to everything the law asks for
        at this instant (the obstacle push of (21) included), so that the plan never asks for
        more than the actuators give and the plant can follow it."""
        if not self.clip_controls or self.dynamics is None:
            return 1.0
        model = self.model
        NM, NF = control_map
        u_full = NM @ q_ddot + NF
        span = model.u_max - model.u_min
        lo, hi = model.u_min + self.FEEDBACK_MARGIN * span, model.u_max - self.FEEDBACK_MARGIN * span
        if np.all(u_full >= lo) and np.all(u_full <= hi):
            return 1.0
        u_c = NM @ self.law.constraint_acceleration(q, q_dot)[0] + NF
        du = u_full - u_c
        scale = 1.0
        with np.errstate(divide="ignore", invalid="ignore"):
            upper = np.where(du > 0, (hi - u_c) / du, np.inf)
            lower = np.where(du < 0, (lo - u_c) / du, np.inf)
        scale = float(np.clip(min(scale, upper.min(), lower.min()), 0.0, 1.0))
        return scale

    def _scaled_acceleration(self, q: np.ndarray, q_dot: np.ndarray) -> np.ndarray:
        q_ddot_c = self.law.constraint_acceleration(q, q_dot)[0]
        return q_ddot_c + self._scale * (self._acceleration(q, q_dot) - q_ddot_c)

    def _controls(self, q_ref, q_dot_ref, q_ddot_ref, q_meas, q_dot_meas, control_map=None) -> np.ndarray:
        if self.dynamics is None:
            return np.zeros(self.model.n - self.model.k)
        rows = self._actuated_rows
        lift = self.law.actuated_lift(q_ref)[0]
        q_ddot_fb = lift @ (self.tracking.kp * (q_ref[rows] - q_meas[rows])
                            + self.tracking.kd * (q_dot_ref[rows] - q_dot_meas[rows]))
        NM, NF = control_map if control_map is not None else self.dynamics.control_map(q_ref, q_dot_ref)
        u = NM @ (q_ddot_ref + q_ddot_fb) + NF          # (29)
        if self.clip_controls:
            u = np.clip(u, self.model.u_min, self.model.u_max)
        return u

    def step(self, t_s: float, q_meas: np.ndarray, q_dot_meas: np.ndarray) -> Command:
        """Advance the plan by one control period and return the command for it."""
        n = self.model.n
        q_meas = np.asarray(q_meas, dtype=float)
        q_dot_meas = np.asarray(q_dot_meas, dtype=float)
        if q_meas.shape != (n,) or q_dot_meas.shape != (n,) or not (np.all(np.isfinite(q_meas)) and np.all(np.isfinite(q_dot_meas))):
            self.state, self.reason = State.FAULT, "measured state is not a finite vector of the model's size"
            return self._hold_command(t_s, q_meas if q_meas.shape == (n,) else None)
        if self._q_ref is None:
            self.reset(q_meas, q_dot_meas)
        if self.state != State.MOVING:
            return self._hold_command(t_s, q_meas, q_dot_meas)

        q_ref, q_dot_ref = self._q_ref, self._q_dot_ref
        if self._trajectory is not None:
            self._target = self._trajectory.advance(self.period_s, self._time_scale())
        if t_s >= self._kick_until:
            self._kick = np.zeros(self.model.n)
        h = self.period_s
        if self.perturbation is not None:
            push, self._damping, self._clearance = self.perturbation(q_ref, q_dot_ref)
            self._q_ddot_o = push + self._kick
        else:
            self._q_ddot_o, self._damping = self._kick, 0.0
        # the damping term -(sum kappa) q_dot of (21), integrated exactly over the period: the
        # velocity decays by exp(-h sum kappa). Its mean acceleration enters the controls.
        decay = float(np.exp(-h * self._damping))
        q_ddot_damping = -(1.0 - decay) / h * q_dot_ref
        control_map = None
        if self.galicki is not None:
            q_next, q_dot_next, q_ddot_ref = self._advance_galicki(q_ref, q_dot_ref)
        else:
            self._check_conditioning(t_s, q_ref, q_dot_ref)
            if self.scaling is not None:
                self.gains = self.scaling.choose(self.law, self.dynamics, q_ref, q_dot_ref, self._target,
                                                 self._q_ddot_o + q_ddot_damping, self.period_s)
            P, P_dot, P_ddot = self._target
            g = self.gains
            law_inputs = (P, P_dot, P_ddot, g.lambda_v, g.lambda_l, g.lambda_ll, self._q_ddot_o)
            law = self.law.acceleration_damped if self._near_singular else self.law.acceleration
            q_ddot_ref = law(q_ref, q_dot_ref, *law_inputs)[0]
            control_map = self.dynamics.control_map(q_ref, q_dot_ref) if self.dynamics is not None else None
            self._scale = scale = self._acceleration_scale(q_ref, q_dot_ref, q_ddot_ref + q_ddot_damping, control_map)
            if self._near_singular:
                q_next, q_dot_next, q_ddot_ref = rk4_step(self._scaled_acceleration, q_ref, q_dot_ref, h)
            else:
                q_next, q_dot_next, q_ddot_ref = self.law.rk4(q_ref, q_dot_ref, *law_inputs, h, scale)
            if scale < 1.0:
                decay = float(np.exp(-h * scale * self._damping))
                q_ddot_damping = -(1.0 - decay) / h * q_dot_ref
            q_dot_next = q_dot_next * decay
            q_ddot_ref = q_ddot_ref + q_ddot_damping
        u = self._controls(q_ref, q_dot_ref, q_ddot_ref, q_meas, q_dot_meas, control_map)
        command = self._command(t_s, u, q_ref, q_dot_ref, q_ddot_ref, q_meas, q_dot_meas)
        self._q_ref, self._q_dot_ref = q_next, q_dot_next
        self._update_state(t_s, command)
        command.state, command.reason = self.state, self.reason
        return command

    def _update_state(self, t_s: float, command: Command) -> None:
        stop = self.stop
        planned_error = np.linalg.norm(command.details["planned_error"])
        inside = (planned_error <= stop.position_tolerance_m and np.linalg.norm(command.q_dot_ref) <= stop.speed_tolerance
                  and command.error_norm <= stop.tracking_tolerance_m)
        self._inside_since = (self._inside_since if self._inside_since is not None else t_s) if inside else None
        if inside and t_s - self._inside_since >= stop.dwell_s:
            self.state, self.reason = State.REACHED, ""
        elif self.global_layer.enabled and self._stalled(t_s, planned_error):
            self._escape(t_s, command)
        elif t_s - self._start_t >= self.time_limit_s:
            self.state = State.STUCK
            self.reason = f"time limit of {self.time_limit_s:g} s reached with end-effector error {command.error_norm:.3f} m"
        elif not (np.all(np.isfinite(self._q_ref)) and np.all(np.isfinite(self._q_dot_ref))):
            self.state, self.reason = State.FAULT, "planned state became non-finite"
            self._q_ref, self._q_dot_ref = command.q_ref, np.zeros(self.model.n)

    # --- the global layer -------------------------------------------------------------------
    def _time_scale(self) -> float:
        """Time scale of the current gains against those of simulation 1 (Sec. 3.3): routes are
        walked at this rate, so that slower gains (or online scaling) slow them down too."""
        if self.galicki is not None:
            return 1.0
        return float(min(self.gains.lambda_v[0] / self.global_layer.reference_lambda_v, 1.0))

    def _stalled(self, t_s: float, planned_error: float) -> bool:
        if self._trajectory is not None and not self._trajectory.finished:
            return False                                  # following a route: not a stop
        if planned_error <= self.stop.position_tolerance_m:
            return False                                  # the plan is there; only tracking lags
        if self._trajectory is None:
            goal_error = planned_error                    # the target is the goal
        else:
            goal_error = float(np.linalg.norm(self.law.kinematics(self._q_ref)[0] - self.goal))
        return self._stall.update(t_s, goal_error)

    def _escape(self, t_s: float, command: Command) -> None:
        """Kick first (saddle points); then route around the local minimum; else stuck."""
        settings = self.global_layer
        q = self._q_ref
        ee = self.law.kinematics(q)[0]
        error = float(np.linalg.norm(ee - self.goal))
        self._stall.reset(t_s, error)
        if self._escapes == 0:
            self._escapes += 1
            self._kick = self._rng.normal(0.0, settings.kick_accel / np.sqrt(self.model.n), self.model.n)
            self._kick_until = t_s + settings.kick_duration_s
            self.events.append((t_s, f"stopped {error:.2f} m short of the goal: acceleration kick"))
            return
        if self._routes >= settings.max_routes:
            self.state = State.STUCK
            self.reason = (f"local minimum at platform ({q[0]:.2f}, {q[1]:.2f}) m, {error:.2f} m from the goal, "
                           f"after {self._routes} global routes")
            return
        model = self.model
        discs = floor_discs(self.obstacle_specs, model.platform_top_m())
        path = route_platform(q[:2], self.goal[:2], model.nominal_reach_m(), discs,
                              model.platform_half_width() + settings.route_margin_m)
        self._routes += 1
        if path is None:
            self.state = State.STUCK
            self.reason = (f"local minimum at platform ({q[0]:.2f}, {q[1]:.2f}) m, {error:.2f} m from the goal, "
                           "and the global search finds no route for the platform")
            return
        waypoints = end_effector_waypoints(path, ee, self.goal, model.nominal_reach_m())
        self._trajectory = TargetTrajectory(waypoints, settings.target_speed_m_s)
        self.events.append((t_s, f"local minimum {error:.2f} m from the goal: route of {len(path)} cells, "
                                 f"{self._trajectory.duration_s:.1f} s"))

    def _command(self, t_s, u, q_ref, q_dot_ref, q_ddot_ref, q_meas, q_dot_meas) -> Command:
        target = self.goal if self.goal is not None else self._target[0]
        f_ref, A_qd, _ = self.law.monitor(q_ref, q_dot_ref)
        f_meas, _, w_meas = self.law.monitor(q_meas, q_dot_meas)
        w_meas = w_meas[0]
        clearance = self._clearance
        return Command(
            t_s=t_s, u=u, q_ref=q_ref.copy(), q_dot_ref=q_dot_ref.copy(), q_ddot_ref=q_ddot_ref,
            state=self.state, reason=self.reason,
            error_norm=float(np.linalg.norm(f_meas - target)), manipulability=float(w_meas),
            min_clearance=float(clearance), constraint_residual=float(np.linalg.norm(A_qd)),
            gains=(float(self.gains.lambda_v[0]), float(self.gains.lambda_l[0])),
            details={"planned_error": f_ref - target},
        )

    def _hold_command(self, t_s: float, q_meas, q_dot_meas=None) -> Command:
        """Hold the last planned configuration at rest (idle, final and fault states)."""
        n = self.model.n
        if self._q_ref is None:
            if q_meas is None or not np.all(np.isfinite(q_meas)):
                # nothing to hold yet: no torque, and no made-up reference is kept
                zero = np.zeros(n)
                return Command(t_s=t_s, u=np.zeros(n - self.model.k), q_ref=zero, q_dot_ref=zero,
                               q_ddot_ref=zero, state=self.state, reason=self.reason, error_norm=0.0,
                               manipulability=0.0, details={"planned_error": np.zeros(self.model.m)})
            self.reset(q_meas)
        self._q_dot_ref = np.zeros(n)
        if self.perturbation is not None:     # clearance of the held configuration (obstacles may change)
            self._clearance = self.perturbation(self._q_ref, self._q_dot_ref)[2]
        q_ref = self._q_ref
        safe_meas = q_meas if q_meas is not None and np.all(np.isfinite(q_meas)) else q_ref
        safe_dot = q_dot_meas if q_dot_meas is not None and np.all(np.isfinite(q_dot_meas)) else np.zeros(n)
        if self.state == State.FAULT:
            safe_meas, safe_dot = q_ref, np.zeros(n)   # no feedback on a state we cannot trust
        u = self._controls(q_ref, self._q_dot_ref, np.zeros(n), safe_meas, safe_dot)
        command = self._command(t_s, u, q_ref, self._q_dot_ref, np.zeros(n), safe_meas, safe_dot)
        command.state, command.reason = self.state, self.reason
        return command


#: DiagnosticStatus level for each planner state (0 OK, 1 WARN, 2 ERROR)
STATE_LEVEL = {State.IDLE: 0, State.MOVING: 0, State.REACHED: 0, State.STUCK: 1, State.REJECTED: 1, State.FAULT: 2}


def status_values(command: Command, goal) -> dict[str, str]:
    """The key/values of ``/planner/status`` (contract), as strings."""
    goal = [float("nan")] * 3 if goal is None else list(goal)
    return {
        "state": command.state,
        "goal_x": f"{goal[0]:.6f}", "goal_y": f"{goal[1]:.6f}", "goal_z": f"{goal[2]:.6f}",
        "error_norm": f"{command.error_norm:.6f}",
        "min_clearance": f"{command.min_clearance:.6f}",
        "manipulability": f"{command.manipulability:.6f}",
        "constraint_residual": f"{command.constraint_residual:.3e}",
        "lambda_v": f"{command.gains[0]:.4f}", "lambda_l": f"{command.gains[1]:.4f}",
        "reason": command.reason,
    }
