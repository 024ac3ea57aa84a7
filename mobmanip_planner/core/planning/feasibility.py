"""Feasibility of a task before any motion: one check for offline runs and the live planner.

A goal that no configuration within the joint limits can reach, or that lies inside an
obstacle, and a start that is beyond the joint limits or inside an obstacle are refused here,
with one line that quotes the numbers, instead of starting a motion that can only end in a
fault or a false success (issue "Bad input and faults"). Each function returns ``None`` when
the input is feasible, else the reason; none of them plans, so they take a few milliseconds
(the robot's height band is computed once per model, ~0.5 s for the paper robot, cached).

What is checked:

``check_goal(law, goal, obstacles=None, safety_m=0.0, surface_clearance_m=GOAL_SURFACE_CLEARANCE_M)``
    the goal is ``m`` finite numbers, within :data:`MAX_COORDINATE_M` of the world origin,
    its height inside the band (z_min, z_max) of
    :meth:`~..model.robot_model.RobotModel.end_effector_height_range` (for the paper robot
    q2 -+ l3: 0.3 .. 2.2 m), not inside an obstacle of ``obstacles`` (an
    :class:`~..obstacles.shapes.ObstacleSet`; its clearance counts the enlargement delta of
    (20)) by more than ``-safety_m``, and at least ``surface_clearance_m``
    (:data:`GOAL_SURFACE_CLEARANCE_M` = 0.15 m) from every obstacle's surface (the near-goal
    rule: such a goal is reached even inside safety zones, ``ObstacleSet.for_goal``; one
    closer than that is refused with the distance and the obstacle).
``check_start(law, q, obstacles=None)``
    q has ``n`` finite entries, its platform position within :data:`MAX_COORDINATE_M`, every
    coordinate within its joint limits (to :data:`LIMIT_TOLERANCE`), and no collision sphere
    of (20) (centre P_l(q), radius ``law.collision_radii``) inside an obstacle.
``check_task(law, q, goal, obstacles=None)``
    ``check_start`` then ``check_goal``.

``law`` is a :class:`~..law.planning_law.PlanningLaw` (collision points are needed for the
start's obstacle check); ``check_goal`` also accepts a bare robot model.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "MAX_COORDINATE_M",
    "LIMIT_TOLERANCE",
    "HEIGHT_TOLERANCE_M",
    "GOAL_SURFACE_CLEARANCE_M",
    "check_goal",
    "check_start",
    "check_task",
]

#: |goal|, |start x, y| beyond this (m) from the world origin is not a task of a mobile manipulator
MAX_COORDINATE_M = 1000.0
#: a start coordinate beyond its joint limit by more than this is refused (SI units)
LIMIT_TOLERANCE = 1e-9
#: a goal height outside the reachable band by more than this is refused (m)
HEIGHT_TOLERANCE_M = 1e-6
#: a goal closer than this to an obstacle's surface is refused (m); a goal at least this far from
#: every surface is reachable, inside safety zones too (``ObstacleSet.for_goal`` shrinks them)
GOAL_SURFACE_CLEARANCE_M = 0.15


def _model(law):
    return getattr(law, "model", law)


def _fmt(values) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"


def _vector(value, size: int, what: str) -> tuple[np.ndarray | None, str | None]:
    try:
        array = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError):
        return None, f"{what} must be {size} numbers"
    if array.size != size:
        return None, f"{what} must be {size} numbers, got {array.size}"
    if not np.all(np.isfinite(array)):
        return None, f"{what} {_fmt(array)} is not finite"
    return array, None


def _describe(obstacles, j: int) -> str:
    shape = obstacles.obstacles[j]
    return f"obstacle {j} ({shape.type_name} at {_fmt(shape.reference_point)})"


def check_goal(
    law, goal, obstacles=None, safety_m: float = 0.0, surface_clearance_m: float = GOAL_SURFACE_CLEARANCE_M
) -> str | None:
    """Why the end-effector goal cannot be reached, or None (see the module docstring)."""
    model = _model(law)
    goal, reason = _vector(goal, model.m, "goal")
    if reason:
        return reason
    if float(np.max(np.abs(goal))) > MAX_COORDINATE_M:
        return f"goal {_fmt(goal)} lies beyond {MAX_COORDINATE_M:g} m of the world origin"
    z_min, z_max = model.end_effector_height_range()
    z = float(goal[model.m - 1])
    if z < z_min - HEIGHT_TOLERANCE_M:
        return (
            f"goal height z = {z:.4g} m is below the arm's reach: the lowest end-effector height "
            f"within the joint limits is {z_min:.4g} m"
        )
    if z > z_max + HEIGHT_TOLERANCE_M:
        return (
            f"goal height z = {z:.4g} m is above the arm's reach: the highest end-effector height "
            f"within the joint limits is {z_max:.4g} m"
        )
    if obstacles is not None and len(obstacles):
        clearance = np.asarray(obstacles.clearance_values(goal.reshape(1, 3)), dtype=float).reshape(-1)
        inside = np.flatnonzero(clearance < -float(safety_m)) if safety_m else np.flatnonzero(clearance < 0.0)
        if inside.size:
            j = int(inside[np.argmin(clearance[inside])])
            return (
                f"goal {_fmt(goal)} lies inside obstacle {j} (clearance {clearance[j]:.3g} m, "
                f"enlargement delta {obstacles.delta_m:g} m included)"
            )
        surface = clearance + obstacles.delta_m  # S(P_f) (19): the distance to each surface
        j = int(np.argmin(surface))
        if surface_clearance_m > 0.0 and surface[j] < surface_clearance_m:
            return (
                f"goal {_fmt(goal)} is {surface[j]:.3g} m from the surface of {_describe(obstacles, j)}, "
                f"closer than the {surface_clearance_m:g} m a goal must keep from every obstacle"
            )
    return None


def check_start(law, q, obstacles=None) -> str | None:
    """Why the start configuration q is not a valid state of the robot, or None."""
    model = _model(law)
    q, reason = _vector(q, model.n, "start configuration q")
    if reason:
        return reason
    if max(abs(q[0]), abs(q[1])) > MAX_COORDINATE_M:
        return (
            f"start platform position ({q[0]:.4g}, {q[1]:.4g}) lies beyond "
            f"{MAX_COORDINATE_M:g} m of the origin"
        )
    q_min, q_max = np.asarray(model.q_min, dtype=float), np.asarray(model.q_max, dtype=float)
    below, above = q_min - q, q - q_max
    excess = np.maximum(below, above)
    i = int(np.argmax(excess))
    if excess[i] > LIMIT_TOLERANCE:
        side, limit = ("below", q_min[i]) if below[i] > above[i] else ("above", q_max[i])
        return (
            f"start {model.joint_names[i]} = {q[i]:.6g} is {side} its joint limit {limit:.6g} "
            f"by {excess[i]:.3g}"
        )
    if obstacles is not None and len(obstacles) and hasattr(law, "collision_points_only"):
        points = np.asarray(law.collision_points_only(q)[0], dtype=float).reshape(-1, 3)
        radii = getattr(law, "collision_radii", None)
        clearance = np.asarray(obstacles.clearance_values(points, radii), dtype=float)  # (L, J)
        if clearance.size and float(clearance.min()) < 0.0:
            l, j = np.unravel_index(int(np.argmin(clearance)), clearance.shape)
            body = law.collision_body[l] if hasattr(law, "collision_body") else "robot"
            return (
                f"start configuration is inside {_describe(obstacles, int(j))}: collision point {int(l)} "
                f"({body}) at {_fmt(points[l])} has clearance {clearance[l, j]:.3g} m"
            )
    return None


def check_task(law, q, goal, obstacles=None, safety_m: float = 0.0) -> str | None:
    """:func:`check_start` then :func:`check_goal`: the first reason, or None."""
    return check_start(law, q, obstacles) or check_goal(law, goal, obstacles, safety_m)
