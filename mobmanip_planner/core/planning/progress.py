"""The progress watch: is the motion there, on its way, or stalled — one of the planner's parts
(``planner.py``).

Every moving step :meth:`ProgressWatch.judge` returns what comes next (:class:`Next`):

* ``reached``: the plan at the goal and at rest, and the measured end-effector within the
  tracking tolerance (through a first-order filter: noise must not restart the dwell), for
  ``dwell_s`` without interruption (``StopCriterion``);
* ``settled_off``: the plan there, the robot not, for a stall window (an offset the feedback
  cannot remove: the platform's pose is not fed back, only its wheels): plan from the measured
  state;
* ``kick`` / ``new_route`` / ``stuck``: the plan stalled (no progress along its route, or towards
  the goal, for a stall window): an acceleration kick first (saddle points, Sec. 3.2), then a
  new route from where the robot is, then ``stuck``;
* ``stuck`` at once, with the measured error, when the *measured* end-effector has not come
  closer to the goal (along the route, when one is followed) for ``PROGRESS_WINDOWS`` stall
  windows: a robot that turns in circles is not on its way, whatever its plan does (issue 16);
  and at the time limit.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from .command import Command
from .settings import RouteSettings, StopCriterion
from .target_path import PathTarget


class Next(StrEnum):
    """What the watch found (module docstring)."""

    GO_ON = "go_on"
    REACHED = "reached"
    SETTLED_OFF = "settled_off"
    KICK = "kick"
    NEW_ROUTE = "new_route"
    STUCK = "stuck"


@dataclass(frozen=True)
class Judgement:
    next: Next
    text: str = ""


@dataclass
class _Motion:
    """What the watch keeps of one motion."""

    start_t: float
    kick: np.ndarray  # the acceleration kick in effect
    kick_until: float = -np.inf
    kicked: bool = False
    replans: int = 0  # new routes after a stall
    stall_best: float = np.inf  # the plan's least way left, and when
    stall_t: float = 0.0
    stall_on_route: bool = False
    inside_since: float | None = None  # at the goal since
    off_since: float | None = None  # settled off the goal since
    measured_error: float | None = None  # filtered
    progress_best: float = np.inf  # the measured least way left, and when
    progress_t: float = 0.0
    path_samples: tuple = (None, None)  # (path, (arc lengths, points))

    def __post_init__(self):
        self.stall_t = self.progress_t = self.start_t


class ProgressWatch:
    """Dwell, stall and progress of one motion (module docstring)."""

    #: |q_dot| of the plan (mixed units) above which it is in motion, not stalled
    STALL_SPEED = 0.05
    #: planned end-effector error below which the last approach is left to the law (m)
    FINAL_APPROACH_M = 0.05
    #: the measured progress window, in stall windows
    PROGRESS_WINDOWS = 5.0
    #: spacing of the samples of a route's path for the measured progress along it (m)
    PATH_SAMPLE_M = 0.05

    def __init__(self, stop: StopCriterion, route: RouteSettings, time_limit_s: float, period_s: float, n):
        self.stop, self.route, self.time_limit_s, self.period_s, self.n = (
            stop,
            route,
            time_limit_s,
            period_s,
            n,
        )
        self._rng = np.random.default_rng(route.seed)
        self._m = _Motion(0.0, np.zeros(n))

    def clear(self, t_s: float) -> None:
        """A new motion from ``t_s``."""
        self._m = _Motion(t_s, np.zeros(self.n))

    def restart_stall(self, t_s: float) -> None:
        """A route decision arrived (or a re-plan): the stall clocks start again."""
        self._m.stall_best, self._m.stall_t = np.inf, t_s
        self._m.progress_best, self._m.progress_t = np.inf, t_s

    def kick(self, t_s: float) -> np.ndarray:
        """The acceleration kick in effect at ``t_s`` (zero outside one)."""
        if t_s >= self._m.kick_until:
            self._m.kick = np.zeros(self.n)
        return self._m.kick

    # --- the verdict ----------------------------------------------------------------------
    def judge(
        self, t_s: float, command: Command, goal, path: PathTarget | None, searching: bool
    ) -> Judgement:
        """What comes next after ``command`` (module docstring); ``searching``: a route search
        is pending (no stall is judged meanwhile), None when there is no route planning."""
        stop = self.stop
        weight = min(1.0, 3.0 * self.period_s / stop.dwell_s)  # filter time constant dwell/3
        error = command.error_norm
        self._m.measured_error = (
            error
            if self._m.measured_error is None
            else self._m.measured_error + weight * (error - self._m.measured_error)
        )
        planned_there = (
            command.planned_error_norm <= stop.position_tolerance_m
            and np.linalg.norm(command.q_dot_ref) <= stop.speed_tolerance
        )
        inside = planned_there and self._m.measured_error <= stop.tracking_tolerance_m
        settled_off = planned_there and not inside
        self._m.inside_since = (
            (self._m.inside_since if self._m.inside_since is not None else t_s) if inside else None
        )
        self._m.off_since = (
            (self._m.off_since if self._m.off_since is not None else t_s) if settled_off else None
        )
        if inside and t_s - self._m.inside_since >= stop.dwell_s:
            return Judgement(Next.REACHED)
        if settled_off and t_s - self._m.off_since >= self.route.stall_window_s:
            self._m.off_since = None
            return Judgement(
                Next.SETTLED_OFF,
                f"the plan is at the goal, the measured end-effector {1e3 * error:.1f} mm from it: "
                "planning from the measured state",
            )
        if t_s - self._m.start_t >= self.time_limit_s:
            return Judgement(
                Next.STUCK,
                f"time limit of {self.time_limit_s:g} s reached, measured end-effector error {error:.3f} m",
            )
        if searching:
            self.restart_stall(t_s)
            return Judgement(Next.GO_ON)
        if not self._progressing(t_s, command, goal, path):
            window = self.PROGRESS_WINDOWS * self.route.stall_window_s
            return Judgement(
                Next.STUCK,
                f"no progress towards the goal for {window:g} s: measured end-effector error {error:.3f} m",
            )
        if searching is not None and self._stalled(t_s, command, path):
            return self._escape(t_s, command, path)
        return Judgement(Next.GO_ON)

    def _progressing(self, t_s: float, command: Command, goal, path: PathTarget | None) -> bool:
        """The measured end-effector came closer to the goal (along the route, when one is
        followed) within the progress window, or is within ``FINAL_APPROACH_M`` of it."""
        if command.error_norm <= self.FINAL_APPROACH_M or command.end_effector is None:
            self._m.progress_t = t_s
            return True
        to_go = (
            command.error_norm if path is None or path.finished else self._along(command.end_effector, path)
        )
        s = self.route
        if to_go < self._m.progress_best - min(s.stall_progress_m, 0.25 * self._m.progress_best):
            self._m.progress_best, self._m.progress_t = to_go, t_s
        return t_s - self._m.progress_t <= self.PROGRESS_WINDOWS * s.stall_window_s

    def _along(self, end_effector, path: PathTarget) -> float:
        """The measured way left along a route's path: from the path's sample nearest the
        measured end-effector to the path's end."""
        owner, samples = self._m.path_samples
        if owner is not path:
            s = np.linspace(0.0, path.length_m, max(2, int(path.length_m / self.PATH_SAMPLE_M) + 1))
            samples = (s, np.array([path.at(x)[0] for x in s]))
            self._m.path_samples = (path, samples)
        s, points = samples
        d = points - end_effector
        squared = np.einsum("ij,ij->i", d, d)
        nearest = int(np.argmin(squared))
        return float(path.length_m - s[nearest] + np.sqrt(squared[nearest]))

    def _stalled(self, t_s: float, command: Command, path: PathTarget | None) -> bool:
        """No progress of the plan for the stall window while it is not already there: along a
        route the arc length must grow by ``stall_progress_m``; towards the goal the planned
        error must shrink by that much, or by a quarter of itself when that is less (near the
        goal it converges exponentially by (14), which is not a stall). A plan still in motion
        towards the goal (an overshoot) is not stalled either, nor is a plan within
        ``FINAL_APPROACH_M`` of the goal off a route (the law converges there by (14); the
        time limit ends it if not)."""
        on_route = path is not None and not path.finished
        if not on_route and command.planned_error_norm <= self.FINAL_APPROACH_M:
            return False
        if not on_route and float(np.linalg.norm(command.q_dot_ref)) > self.STALL_SPEED:
            self._m.stall_t = t_s
            return False
        if on_route != self._m.stall_on_route:
            self._m.stall_on_route, self._m.stall_best, self._m.stall_t = on_route, np.inf, t_s
        distance = path.length_m - path.s if on_route else command.planned_error_norm
        s = self.route
        if distance < self._m.stall_best - min(s.stall_progress_m, 0.25 * self._m.stall_best):
            self._m.stall_best, self._m.stall_t = distance, t_s
            return False
        return t_s - self._m.stall_t > s.stall_window_s

    def _escape(self, t_s: float, command: Command, path: PathTarget | None) -> Judgement:
        """A stall: kick first (saddle points, Sec. 3.2), then a route from here, then stuck."""
        s = self.route
        self._m.stall_best, self._m.stall_t = np.inf, t_s
        q = command.q_ref
        where = f"platform at ({q[0]:.2f}, {q[1]:.2f}) m, measured error {command.error_norm:.2f} m"
        if not self._m.kicked and path is None:
            self._m.kicked = True
            self._m.kick = self._rng.normal(0.0, s.kick_accel / np.sqrt(self.n), self.n)
            self._m.kick_until = t_s + s.kick_duration_s
            return Judgement(Next.KICK, f"stopped short of the goal ({where}): acceleration kick")
        if self._m.replans >= s.max_routes:
            return Judgement(
                Next.STUCK, f"stopped short of the goal ({where}) after {self._m.replans} re-plans"
            )
        self._m.replans += 1
        return Judgement(Next.NEW_ROUTE, f"stopped short of the goal ({where}): new route from here")
