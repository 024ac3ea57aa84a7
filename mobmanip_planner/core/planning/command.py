"""What the planner returns each control period: its :class:`State` (the contract's
``/planner/status`` message), the :class:`Command` (controls, planned state, status; the core
of ``step_io.StepOutput``) and the status values the nodes and recordings publish
(:func:`status_values`)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np


class State(StrEnum):
    """Planner states (contract: ``/planner/status`` message)."""

    IDLE = "idle"
    MOVING = "moving"
    REACHED = "reached"
    STUCK = "stuck"
    WAITING = "waiting"  # a goal is active, no way is free now: at rest, searching again
    REJECTED = "rejected"
    FAULT = "fault"


FINAL_STATES = (State.REACHED, State.STUCK, State.REJECTED, State.FAULT)

#: DiagnosticStatus level for each planner state (0 OK, 1 WARN, 2 ERROR)
STATE_LEVEL = {
    State.IDLE: 0,
    State.MOVING: 0,
    State.REACHED: 0,
    State.STUCK: 1,
    State.WAITING: 1,
    State.REJECTED: 1,
    State.FAULT: 2,
}


@dataclass
class Command:
    """What the planner asks for during the next control period."""

    t_s: float
    u: np.ndarray  # controls (n - k), paper sign convention
    u_planned: np.ndarray  # (29) of the planned motion alone, before feedback and clipping
    u_requested: np.ndarray  # planned + feedback, before clipping (u differs only if clipped)
    q_ref: np.ndarray  # planned state at t_s
    q_dot_ref: np.ndarray
    q_ddot_ref: np.ndarray
    state: State
    reason: str = ""
    error_norm: float = float("nan")  # |f(q_measured) - P_f|
    planned_error_norm: float = float("nan")  # |f(q_ref) - P_f|
    manipulability: float = float("nan")  # w(q_measured)
    min_clearance: float = float("inf")  # of the planned configuration
    constraint_residual: float = 0.0  # |A(q_ref) q_dot_ref|
    gains: tuple[float, float] = (float("nan"), float("nan"))
    acceleration_scale: float = 1.0
    following_route: bool = False
    end_effector: np.ndarray | None = None  # f(q_measured), world frame


def status_values(command: Command, goal) -> dict[str, str]:
    """The key/values of ``/planner/status`` (contract), as strings."""
    goal = [float("nan")] * 3 if goal is None else list(goal)
    return {
        "state": str(command.state),
        "goal_x": f"{goal[0]:.6f}",
        "goal_y": f"{goal[1]:.6f}",
        "goal_z": f"{goal[2]:.6f}",
        "error_norm": f"{command.error_norm:.6f}",
        "min_clearance": f"{command.min_clearance:.6f}",
        "manipulability": f"{command.manipulability:.6f}",
        "constraint_residual": f"{command.constraint_residual:.3e}",
        "lambda_v": f"{command.gains[0]:.4f}",
        "lambda_l": f"{command.gains[1]:.4f}",
        "reason": command.reason,
    }
