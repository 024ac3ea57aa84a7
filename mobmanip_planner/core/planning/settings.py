"""The planner's settings, in sections (each settable from a scenario case, ``msg_docs/scenario.md``).

All are frozen dataclasses with SI units; :mod:`..io.scenario` fills them from a case's nested
sections (``stop:``, ``tracking:``, ``route:``), field by field.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class StopCriterion:
    """The task is reached when the planned end-effector error and joint speed are below
    these tolerances and the measured end-effector error is below ``tracking_tolerance_m``,
    all of them for ``dwell_s`` without interruption."""

    position_tolerance_m: float = 1e-3
    speed_tolerance: float = 1e-2  # |q_dot| (mixed units: m/s and rad/s)
    tracking_tolerance_m: float = 5e-3
    dwell_s: float = 0.3  # ... continuously for this long (noisy measurements)


@dataclass(frozen=True)
class TrackingGains:
    """PD feedback on the actuated coordinates, as accelerations: Kp (1/s^2), Kd (1/s), the
    divergence between measured and planned state beyond which the plan restarts from the
    measured state (honest tracking), and how often it may restart before the planner holds in
    ``fault`` (a robot that keeps leaving its plan is not controlled: it must not be chased)."""

    kp: float = 400.0
    kd: float = 40.0
    replan_end_effector_m: float = 0.05  # |f(q_measured) - f(q_planned)|
    replan_base_m: float = 0.05  # platform position error
    replan_heading_rad: float = 0.1  # platform heading error
    max_replans: int = 10  # re-plans from the measured state within ``replan_window_s`` ...
    replan_window_s: float = 2.0  # ... beyond which the robot does not follow: ``fault``


@dataclass(frozen=True)
class RouteSettings:
    """Route planning before the motion (``route_search.py``, ``target_path.py``): when the
    direct motion of law (26) is not free, a route of the whole robot around the obstacles,
    walked as fast as the control limits allow; kicks and re-plans when a motion stalls."""

    enabled: bool = True
    footprint_margin_m: float = 0.10  # clearance of the platform's box to floor obstacles
    arm_clearance_m: float = 0.10  # end-effector path above/beside arm-level obstacles
    planning_checks: int = 5000  # OMPL's budget for one margin, in validity checks (up to 4 margins)
    planning_time_s: float = 2.0  # ... and its time cap
    max_routes: int = 3  # re-plans after a stall before `stuck`
    stall_window_s: float = 2.0  # no progress for this long is a stall
    stall_progress_m: float = 0.02
    kick_accel: float = 0.5  # random acceleration kick (SI units), first remedy
    kick_duration_s: float = 0.5
    max_path_speed_m_s: float = 1.1  # ceiling of the route's speed (time law from the limits below it)
    path_accel_m_s2: float = 0.8  # ceiling of its acceleration (above it the control ripple nears 1 %)
    control_headroom: float = 0.85  # the route slows down when planned controls pass this share of a limit
    seed: int = 0  # OMPL, re-seeded for every search (a route depends on the request alone); kicks


@dataclass(frozen=True)
class SupervisionSettings:
    """When a measurement cannot be used (``supervision.py``): none yet, refused as implausible
    less than ``resume_after_s`` ago, or older than ``state_timeout_s`` (or ``stream_periods``
    periods of the measured stream, when that is longer). ``source`` names the stream in reasons."""

    state_timeout_s: float = 0.25
    resume_after_s: float = 0.3
    stream_periods: float = 5.0
    source: str = "/joint_states"


@dataclass(frozen=True)
class PlannerSettings:
    """Everything a :class:`~.planner.Planner` is configured with besides its law and strategies."""

    control_rate_hz: float = 100.0
    time_limit_s: float = 120.0
    clip_controls: bool = True  # saturate the controls at the limits
    stop: StopCriterion = StopCriterion()
    tracking: TrackingGains = TrackingGains()
    route: RouteSettings = RouteSettings()
    supervision: SupervisionSettings = SupervisionSettings()

    @property
    def period_s(self) -> float:
        return 1.0 / self.control_rate_hz
