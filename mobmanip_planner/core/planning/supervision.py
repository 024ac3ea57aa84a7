"""The supervision: the planner's state and why, the goal, and the hold on measurements that
cannot be used — one of the planner's parts (``planner.py``), the same offline and live.

States (``command.State``): ``idle`` -> ``moving`` -> ``reached``; ``waiting`` (a goal is active
but no way is free now: the plan brakes to rest along itself and the route search runs again when
the obstacles change and every :data:`WAIT_RETRY_S`; a way found resumes ``moving``, not a final
state); ``stuck`` (stopped short, given up), ``rejected`` (a goal that cannot be reached, with
the reason) and ``fault`` (a hold).

A measurement cannot be used (:meth:`Supervision.judge`) when there is none yet, when the
stream's latest message was refused as implausible less than ``resume_after_s`` ago, or when the
latest valid one is older than ``state_timeout_s`` (or ``stream_periods`` periods of the stream,
when that is longer; never when the step itself runs late). Then the planner holds in ``fault``
without feedback, the active goal kept; a new kind of problem (its text before ':') changes the
reason, new numbers do not (the status changes once, not every period). Once measurements are
good again, the kept goal resumes, planned from the measured configuration at rest.

A fault of the planner itself (a robot that does not follow its plan, a non-finite plan) holds
with ``brake``: it decelerates the measured motion (``tracking.brake_controls``), since those
measurements are trusted.
"""

from __future__ import annotations

import numpy as np

from .command import State
from .settings import SupervisionSettings
from .step_io import StepInput

#: while ``waiting``, the route search runs again at least this often (s), besides on every change
WAIT_RETRY_S = 2.0
#: while ``waiting``, the law brakes the plan along itself until |q_dot| (mixed units) is below this;
#: then the plan is held at rest
WAIT_REST_SPEED = 1e-3


class Supervision:
    """State, reason, goals and the measurement hold (module docstring)."""

    def __init__(self, settings: SupervisionSettings = SupervisionSettings()):
        self.settings = settings
        self.state, self.reason = State.IDLE, ""
        self.goal: np.ndarray | None = None  # the active goal
        self.shown_goal: np.ndarray | None = None  # the last goal received (the status shows it)
        self.resume_goal: np.ndarray | None = None  # the goal a fault keeps for the resume
        self.braking = False  # the fault hold brakes on trusted measurements
        self.hold = ""  # the measurement problem the planner holds on ('' none)
        self.timeout_s = settings.state_timeout_s  # the stream's current staleness bound
        self.wait_since_s = self.searched_s = 0.0  # waiting since, last searched at

    # --- measurements ---------------------------------------------------------------------
    def judge(self, inp: StepInput) -> str:
        """Why the measurement of ``inp`` cannot be used now ('' when it can)."""
        s = self.settings
        if inp.measured is None:
            return f"no valid {s.source} received yet"
        if inp.refused and inp.refused_age_s < s.resume_after_s:
            return inp.refused
        self.timeout_s = s.state_timeout_s
        if inp.stream_period_s is not None:
            self.timeout_s = max(s.state_timeout_s, s.stream_periods * inp.stream_period_s)
        if inp.measured.age_s > self.timeout_s and inp.late_s < 0.5 * self.timeout_s:
            # a stable text (the age is in the diagnostics): the status changes once
            return f"{s.source} stale: no valid one for more than {self.timeout_s:.3f} s"
        return ""

    def hold_on(self, problem: str) -> bool:
        """Hold on a measurement problem; True when it is a new kind (then the reason changes)."""
        if problem.split(":", 1)[0] == self.hold.split(":", 1)[0]:
            return False
        self.hold = problem
        self.fault(problem)
        return True

    def release(self) -> np.ndarray | None:
        """Measurements are good again: end the hold; the goal to resume (None: go idle)."""
        self.hold = ""
        goal, self.resume_goal = self.resume_goal, None
        if goal is None:
            self.state, self.reason, self.goal = State.IDLE, "", None
        return goal

    # --- transitions ----------------------------------------------------------------------
    @property
    def moving(self) -> bool:
        return self.state == State.MOVING

    @property
    def waiting(self) -> bool:
        return self.state == State.WAITING

    @property
    def active(self) -> bool:
        """A goal is being pursued: ``moving`` or ``waiting`` for a free way."""
        return self.state in (State.MOVING, State.WAITING)

    def wait(self, reason: str, t_s: float) -> None:
        """No way is free now: ``waiting`` (the goal kept), searching again from ``t_s`` on."""
        if self.state != State.WAITING:
            self.wait_since_s = t_s
        self.state, self.reason, self.searched_s = State.WAITING, reason, t_s

    def resume(self) -> None:
        """A way is free again: ``moving`` on to the same goal."""
        if self.state == State.WAITING:
            self.state, self.reason = State.MOVING, ""

    def search_due(self, t_s: float) -> bool:
        """While waiting: the periodic search again is due (module docstring)."""
        return self.waiting and t_s - self.searched_s >= WAIT_RETRY_S

    def start(self, goal: np.ndarray) -> None:
        self.goal, self.state, self.reason = goal, State.MOVING, ""

    def is_active(self, goal) -> bool:
        """``goal`` is the one being moved to (a repeating publisher: the plan goes on)."""
        return self.active and self.goal is not None and np.array_equal(goal, self.goal)

    def reject(self, reason: str) -> None:
        self.state, self.reason, self.goal = State.REJECTED, reason, None

    def stuck(self, reason: str) -> None:
        self.state, self.reason = State.STUCK, reason

    def reached(self) -> None:
        self.state, self.reason = State.REACHED, ""

    def fault(self, reason: str, brake: bool = False) -> None:
        """Hold (module docstring); the goal is kept so that the resume can go on with it."""
        if self.state != State.FAULT:
            self.resume_goal = self.goal if self.active else None
        self.braking = brake and (self.braking or self.state != State.FAULT)  # untrusted once: no brake
        self.state, self.reason = State.FAULT, reason
