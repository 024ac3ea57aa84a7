"""Honest tracking: is the robot following its plan, and how to stop it when it is not.

:class:`TrackingMonitor` compares the measured state with the planned one every control step
(``TrackingGains``' tolerances on the end-effector, the platform's position and its heading).
Off by more than a tolerance, the plan restarts from the measured state (``replan``); more than
``max_replans`` restarts within ``replan_window_s`` mean the robot does not follow its controls
(a plant or loop fault: chasing it would feed the runaway), and the planner holds (``fault``)
with the measured errors in the reason.

:func:`brake_controls` is that hold when the measurements are trusted: the controls (29) that
decelerate every actuated coordinate at ``rate`` (1/s) where the robot is, gravity held at the
measured configuration. With a rate well below 2/hold it is stable under any sample-and-hold of
the loop up to that hold (0.4 s at 5 1/s), which the tracking feedback (Kd = 40 1/s) is not.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from .settings import TrackingGains

#: deceleration rate of the braking hold (1/s): the velocity decays by exp(-rate t)
BRAKE_RATE = 5.0


class Action(StrEnum):
    """What the planner does about the measured state: go on, plan from it, or hold."""

    FOLLOW = "follow"
    REPLAN = "replan"
    FAULT = "fault"


@dataclass(frozen=True)
class Verdict:
    """What the monitor found (``action``) and why (``text``)."""

    action: Action
    text: str = ""


class TrackingMonitor:
    """The measured state against the plan, and how often the plan had to restart (module docstring)."""

    #: restarts reported as events (all are counted in ``divergences``)
    REPORTED = 5

    def __init__(self, law, settings: TrackingGains = TrackingGains()):
        self.law, self.settings = law, settings
        self.divergences = 0  # plans restarted from the measured state, all motions
        self._recent: deque = deque()

    def clear(self) -> None:
        """A new motion: earlier restarts no longer count against it."""
        self._recent.clear()

    def check(self, t_s: float, q_meas, q_ref, planned_end_effector) -> Verdict:
        s = self.settings
        ee_error = float(np.linalg.norm(self.law.kinematics(q_meas)[0] - planned_end_effector))
        base_error = float(np.hypot(*(q_meas[:2] - q_ref[:2])))
        heading_error = abs(float(np.remainder(q_meas[2] - q_ref[2] + np.pi, 2 * np.pi) - np.pi))
        if (
            ee_error <= s.replan_end_effector_m
            and base_error <= s.replan_base_m
            and heading_error <= s.replan_heading_rad
        ):
            return Verdict(Action.FOLLOW)
        self.divergences += 1
        off = f"end-effector {ee_error:.3f} m, base {base_error:.3f} m, heading {heading_error:.3f} rad"
        recent = self._recent
        recent.append(t_s)
        while recent[0] < t_s - s.replan_window_s:
            recent.popleft()
        if len(recent) > s.max_replans:
            return Verdict(
                Action.FAULT,
                f"the robot does not follow its plan: the measured state left it {len(recent)} "
                f"times in {s.replan_window_s:g} s (now {off} off); braking",
            )
        return Verdict(
            Action.REPLAN, f"measured state left the plan ({off}): planning from the measured state"
        )


def brake_controls(law, dynamics, actuated_rows, q, q_dot, rate: float = BRAKE_RATE) -> np.ndarray:
    """Controls (29) that decelerate the actuated coordinates at up to ``rate`` from the measured
    (q, q_dot): q_ddot = s L(q) (-rate q_dot_actuated), L the actuated lift (the constraints
    A q_dot = 0 kept), u = N^# M q_ddot + N^# F at (q, 0) (gravity held where the robot is), with
    the largest s in [0, 1] that keeps u within the control limits (a fast robot brakes at the
    limits, never beyond them)."""
    model = law.model
    NM, NF = dynamics.control_map(q, np.zeros_like(q))
    du = NM @ (law.actuated_lift(q)[0] @ (-rate * np.asarray(q_dot)[actuated_rows]))
    return NF + largest_scale_within(NF, du, model.u_min, model.u_max) * du


def largest_scale_within(u0, du, lo, hi) -> float:
    """The largest s in [0, 1] with lo <= u0 + s du <= hi (0 when u0 itself is outside): how
    far along du controls affine in s may go within the limits."""
    with np.errstate(divide="ignore", invalid="ignore"):
        upper = np.where(du > 0, (hi - u0) / du, np.inf)
        lower = np.where(du < 0, (lo - u0) / du, np.inf)
    return float(np.clip(min(1.0, upper.min(), lower.min()), 0.0, 1.0))
