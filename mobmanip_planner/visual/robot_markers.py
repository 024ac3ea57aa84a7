"""The robot as RViz/Foxglove markers (``/planner/robot_markers``, namespace ``robot``). ROS-free.

The paper robot is drawn as its platform box, wheels, column and links (stable ids
:data:`~.markers.ROBOT_IDS`); a URDF robot by its platform box and collision spheres. The goal,
the obstacles and their safety zones follow (:func:`~.markers.obstacle_markers`).
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Sequence

import numpy as np

from ..core.io.scenario import ObstacleSpec
from ..recording.mcap_io import MarkerSpec
from .markers import (
    COLLISION_POINT_DIAMETER_M,
    COLLISION_POINTS_NS,
    COLORS,
    COLUMN_DIAMETER_M,
    END_EFFECTOR_DIAMETER_M,
    GOAL_DIAMETER_M,
    GOAL_NS,
    LINK_DIAMETER_M,
    ROBOT_IDS,
    ROBOT_NS,
    WHEEL_WIDTH_M,
    _quat_mul,
    _quat_yaw,
    _quat_z_to,
    obstacle_markers,
)

__all__ = ["robot_points", "robot_markers", "sphere_robot_markers"]


def _segment_cylinder(
    ns: str, mid: int, p0: np.ndarray, p1: np.ndarray, diameter: float, color, frame_id: str
) -> MarkerSpec:
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    length = float(np.linalg.norm(p1 - p0))
    return MarkerSpec(
        ns=ns,
        id=mid,
        type="cylinder",
        position=tuple(0.5 * (p0 + p1)),
        orientation_xyzw=_quat_z_to(p1 - p0),
        scale=(diameter, diameter, max(length, 1e-4)),
        color_rgba=color,
        frame_id=frame_id,
    )


def robot_points(law: Any, q: Sequence[float]) -> dict[str, np.ndarray]:
    """World points of the paper robot's drawing: platform centre and yaw, wheel centres, column
    base/top, joint 3 and the end-effector f(q) (from ``law.kinematics``)."""
    p = law.model.params
    q = np.asarray(q, dtype=float)
    x, y, th, _, _, q1, q2, q3 = q
    c, s = math.cos(th), math.sin(th)

    def world(px, py, pz):
        return np.array([x + c * px - s * py, y + s * px + c * py, pz])

    def arm(reach, height):
        return world(p.x_r + reach * math.cos(q1), p.y_r + reach * math.sin(q1), height)

    (x0, x1), (y0, y1), (z0, z1) = p.body_x_m, p.body_y_m, p.body_z_m
    return {
        "body_center": world(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (z0 + z1)),
        "wheel_right": world(0.0, -p.a, p.r),
        "wheel_left": world(0.0, p.a, p.r),
        "column_base": arm(0.0, z1),
        "column_top": arm(0.0, q2),
        "joint3": arm(p.l2, q2),
        "end_effector": np.asarray(law.kinematics(q)[0], dtype=float).reshape(3),
    }


def robot_markers(
    law: Any,
    q: Sequence[float],
    goal: Sequence[float] | None,
    obstacles: Iterable[ObstacleSpec] = (),
    safety_zone_m: float | None = None,
    frame_id: str = "world",
    collision_points: bool = False,
) -> list[MarkerSpec]:
    """The robot at configuration ``q``, the goal and the obstacles, as markers (stable ids).

    ns ``robot``: platform body (CUBE, yawed by theta), the two wheels (CYLINDERs with their
    axis horizontal along the platform's y), the column of the prismatic joint, link 2 and
    link 3 (CYLINDERs along the links), the end-effector (SPHERE at f(q)); ns ``goal`` id 0
    (SPHERE; a DELETE when ``goal`` is None); ns ``collision_points`` id 0 (SPHERE_LIST of the
    law's collision points) when ``collision_points``; then :func:`obstacle_markers`.
    ``law`` is a PlanningLaw of the paper robot (``law.model.params``); any other robot is drawn
    by its platform box and its collision spheres (:func:`sphere_robot_markers`).
    """
    if not hasattr(law.model, "params"):
        return sphere_robot_markers(law, q, goal, obstacles, safety_zone_m, frame_id)
    p = law.model.params
    q = np.asarray(q, dtype=float)
    pts = robot_points(law, q)
    yaw = _quat_yaw(float(q[2]))
    (x0, x1), (y0, y1), (z0, z1) = p.body_x_m, p.body_y_m, p.body_z_m
    out = [
        MarkerSpec(
            ns=ROBOT_NS,
            id=ROBOT_IDS["platform"],
            type="cube",
            position=tuple(pts["body_center"]),
            orientation_xyzw=yaw,
            scale=(x1 - x0, y1 - y0, z1 - z0),
            color_rgba=COLORS["platform"],
            frame_id=frame_id,
        )
    ]
    wheel_q = _quat_mul(yaw, (math.sin(math.pi / 4), 0.0, 0.0, math.cos(math.pi / 4)))  # z -> -y_platform
    for name in ("wheel_right", "wheel_left"):
        out.append(
            MarkerSpec(
                ns=ROBOT_NS,
                id=ROBOT_IDS[name],
                type="cylinder",
                position=tuple(pts[name]),
                orientation_xyzw=wheel_q,
                scale=(2 * p.r, 2 * p.r, WHEEL_WIDTH_M),
                color_rgba=COLORS["wheel"],
                frame_id=frame_id,
            )
        )
    out.append(
        _segment_cylinder(
            ROBOT_NS,
            ROBOT_IDS["column"],
            pts["column_base"],
            pts["column_top"],
            COLUMN_DIAMETER_M,
            COLORS["column"],
            frame_id,
        )
    )
    out.append(
        _segment_cylinder(
            ROBOT_NS,
            ROBOT_IDS["link2"],
            pts["column_top"],
            pts["joint3"],
            LINK_DIAMETER_M,
            COLORS["link"],
            frame_id,
        )
    )
    out.append(
        _segment_cylinder(
            ROBOT_NS,
            ROBOT_IDS["link3"],
            pts["joint3"],
            pts["end_effector"],
            LINK_DIAMETER_M,
            COLORS["link"],
            frame_id,
        )
    )
    d = END_EFFECTOR_DIAMETER_M
    out.append(
        MarkerSpec(
            ns=ROBOT_NS,
            id=ROBOT_IDS["end_effector"],
            type="sphere",
            position=tuple(pts["end_effector"]),
            scale=(d, d, d),
            color_rgba=COLORS["end_effector"],
            frame_id=frame_id,
        )
    )
    out.append(_goal_marker(goal, frame_id))
    if collision_points:
        points, _ = law.points_and_jacobians(q)
        d = COLLISION_POINT_DIAMETER_M
        out.append(
            MarkerSpec(
                ns=COLLISION_POINTS_NS,
                id=0,
                type="sphere_list",
                scale=(d, d, d),
                points=[tuple(map(float, row)) for row in np.asarray(points)],
                color_rgba=COLORS["collision_points"],
                frame_id=frame_id,
            )
        )
    out += obstacle_markers(obstacles, safety_zone_m, frame_id=frame_id)
    return out


def _goal_marker(goal, frame_id: str) -> MarkerSpec:
    if goal is None:
        return MarkerSpec(ns=GOAL_NS, id=0, type="sphere", action="delete", frame_id=frame_id)
    d = GOAL_DIAMETER_M
    return MarkerSpec(
        ns=GOAL_NS,
        id=0,
        type="sphere",
        position=tuple(float(v) for v in goal),
        scale=(d, d, d),
        color_rgba=COLORS["goal"],
        frame_id=frame_id,
    )


def sphere_robot_markers(
    law: Any,
    q: Sequence[float],
    goal: Sequence[float] | None,
    obstacles: Iterable[ObstacleSpec] = (),
    safety_zone_m: float | None = None,
    frame_id: str = "world",
) -> list[MarkerSpec]:
    """A robot without a stick drawing (a URDF robot): its platform box (CUBE), its collision
    spheres (one SPHERE_LIST per body, the body's largest radius), the end-effector and the goal.
    (With a URDF on ``/robot_description`` RViz and Foxglove draw the robot itself.)"""
    model = law.model
    q = np.asarray(q, dtype=float)
    (x0, x1), (y0, y1) = model.platform_box_m()
    top = float(model.platform_top_m())
    c, s = math.cos(q[2]), math.sin(q[2])
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    out = [
        MarkerSpec(
            ns=ROBOT_NS,
            id=ROBOT_IDS["platform"],
            type="cube",
            position=(q[0] + c * cx - s * cy, q[1] + s * cx + c * cy, 0.5 * top),
            orientation_xyzw=_quat_yaw(float(q[2])),
            scale=(x1 - x0, y1 - y0, top),
            color_rgba=COLORS["platform"],
            frame_id=frame_id,
        )
    ]
    points = np.asarray(law.collision_points_only(q)[0]).reshape(-1, 3)
    radii = (
        np.asarray(model.collision_radii()) if hasattr(model, "collision_radii") else np.zeros(len(points))
    )
    bodies = list(law.collision_body)
    for k, body in enumerate(dict.fromkeys(bodies)):
        rows = [i for i, b in enumerate(bodies) if b == body]
        d = max(2.0 * float(np.max(radii[rows])), COLLISION_POINT_DIAMETER_M)
        out.append(
            MarkerSpec(
                ns=ROBOT_NS,
                id=100 + k,
                type="sphere_list",
                scale=(d, d, d),
                points=[tuple(map(float, points[i])) for i in rows],
                color_rgba=COLORS["link"],
                frame_id=frame_id,
            )
        )
    d = END_EFFECTOR_DIAMETER_M
    ee = np.asarray(law.kinematics(q)[0], dtype=float).reshape(3)
    out.append(
        MarkerSpec(
            ns=ROBOT_NS,
            id=ROBOT_IDS["end_effector"],
            type="sphere",
            position=tuple(ee),
            scale=(d, d, d),
            color_rgba=COLORS["end_effector"],
            frame_id=frame_id,
        )
    )
    out.append(_goal_marker(goal, frame_id))
    out += obstacle_markers(obstacles, safety_zone_m, frame_id=frame_id)
    return out
