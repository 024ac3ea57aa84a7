"""Obstacles and the robot as RViz/Foxglove markers, and obstacles back from markers. ROS-free.

Writing produces :class:`~mobmanip_planner.recording.mcap_io.MarkerSpec` items (what
``RunRecorder.markers`` records; the ROS layer converts them to visualization_msgs).
Reading takes *any* marker object by duck typing: a ``rosbags``-decoded message (from
:func:`~mobmanip_planner.recording.mcap_io.read_run`), an rclpy ``visualization_msgs.msg.Marker``
or a ``MarkerSpec``.

Conventions (``msg_docs/markers.md``):

* ``/obstacles``: one SPHERE, CYLINDER or CUBE per obstacle (pose = volume centre, scale =
  diameters and height, or a box's edge lengths, as RViz draws them; a cylinder's axis is
  vertical, a box is turned about the vertical by its pose's quaternion), namespace
  ``obstacles``, id = index in the scenario. The safety zone of each obstacle is a marker of
  the same shape and id in namespace ``safety_zones`` whose diameter is 2 x the zone radius
  (the paper's zone radius, measured from the obstacle's centre/axis). A solid of revolution
  is a TRIANGLE_LIST mesh whose ``text`` carries its profile as JSON.
* ``/planner/robot_markers``: namespaces ``robot`` (ids :data:`ROBOT_IDS`), ``goal`` (id 0),
  optionally ``collision_points`` (id 0), plus the obstacle and zone markers above. The ids
  do not depend on q, so a viewer updates the markers in place.
"""

from __future__ import annotations

import json
import math
from typing import Iterable, Sequence

import numpy as np

from ..core.io.scenario import ObstacleSpec
from ..core.obstacles.solid import MarkerGeometry
from ..recording.mcap_io import MarkerSpec
from .marker_reading import (  # noqa: F401 - the reading half, re-exported
    _ANGLE_TOL,
    _IDENTITY,
    ADD,
    CUBE,
    CYLINDER,
    DELETE,
    DELETEALL,
    LINE_STRIP,
    SAFETY_ZONES_NS,
    SPHERE,
    SPHERE_LIST,
    TEXT_VIEW_FACING,
    TRIANGLE_LIST,
    MarkerObstacles,
    _rotate,
    apply_marker_array,
    obstacles_from_markers,
    read_obstacle_markers,
)

__all__ = [
    "OBSTACLES_NS",
    "SAFETY_ZONES_NS",
    "ROBOT_NS",
    "GOAL_NS",
    "COLLISION_POINTS_NS",
    "ROBOT_IDS",
    "COLORS",
    "obstacle_markers",
    "obstacles_from_markers",
    "read_obstacle_markers",
    "MarkerObstacles",
    "apply_marker_array",
]

OBSTACLES_NS = "obstacles"
ROBOT_NS = "robot"
GOAL_NS = "goal"
COLLISION_POINTS_NS = "collision_points"

#: ids of the robot's parts in namespace ``robot``
ROBOT_IDS = {
    "platform": 0,
    "wheel_right": 1,
    "wheel_left": 2,
    "column": 3,
    "link2": 4,
    "link3": 5,
    "end_effector": 6,
}

#: RGBA colours per part (alpha < 1: translucent)
COLORS = {
    "obstacle": (0.55, 0.35, 0.20, 0.85),
    "safety_zone": (1.00, 0.80, 0.00, 0.15),
    "platform": (0.20, 0.40, 0.80, 1.00),
    "wheel": (0.10, 0.10, 0.10, 1.00),
    "column": (0.60, 0.60, 0.60, 1.00),
    "link": (1.00, 0.50, 0.00, 1.00),
    "end_effector": (0.90, 0.10, 0.10, 1.00),
    "goal": (0.10, 0.80, 0.10, 0.90),
    "collision_points": (0.00, 0.90, 0.90, 0.60),
}

# Drawing sizes the paper does not give (metres); the collision geometry is in config/paper_robot.yaml.
WHEEL_WIDTH_M = 0.05
COLUMN_DIAMETER_M = 0.08
LINK_DIAMETER_M = 0.05
END_EFFECTOR_DIAMETER_M = 0.06
GOAL_DIAMETER_M = 0.08
COLLISION_POINT_DIAMETER_M = 0.02
REVOLUTION_SEGMENTS = 24


# ---------------------------------------------------------------------------------------
# quaternions (x, y, z, w)
def _quat_yaw(theta: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(0.5 * theta), math.cos(0.5 * theta))


def _quat_mul(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float, float]:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def _quat_z_to(direction: np.ndarray) -> tuple[float, float, float, float]:
    """Shortest rotation taking the z axis (a CYLINDER marker's axis) to ``direction``."""
    d = np.asarray(direction, dtype=float)
    n = float(np.linalg.norm(d))
    if n < 1e-12:
        return _IDENTITY
    d = d / n
    w = 1.0 + d[2]
    if w < 1e-9:  # antiparallel: half a turn about x
        return (1.0, 0.0, 0.0, 0.0)
    q = np.array([-d[1], d[0], 0.0, w])  # (z x d, 1 + z.d), normalised
    q /= np.linalg.norm(q)
    return tuple(float(v) for v in q)


# ---------------------------------------------------------------------------------------
# writing: obstacles
def _revolution_mesh(profile: Sequence[Sequence[float]], segments: int = REVOLUTION_SEGMENTS) -> list[tuple]:
    """TRIANGLE_LIST points of a solid of revolution about the marker's z axis, heights from 0.

    The side is the profile's samples joined linearly (core/obstacles/revolution.py interpolates
    them smoothly); flat caps close the ends."""
    ang = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    cos, sin = np.cos(ang), np.sin(ang)
    tris: list[tuple] = []

    def ring(h, r, k):
        return (float(r * cos[k]), float(r * sin[k]), float(h))

    prof = [(float(h), float(r)) for h, r in profile]
    for (h0, r0), (h1, r1) in zip(prof, prof[1:]):
        for k in range(segments):
            a, b = ring(h0, r0, k), ring(h0, r0, k + 1)
            c, d = ring(h1, r1, k), ring(h1, r1, k + 1)
            tris += [a, b, d, a, d, c]
    for h, r, up in ((prof[0][0], prof[0][1], False), (prof[-1][0], prof[-1][1], True)):
        if r <= 0:
            continue
        centre = (0.0, 0.0, h)
        for k in range(segments):
            a, b = ring(h, r, k), ring(h, r, k + 1)
            tris += [centre, a, b] if up else [centre, b, a]
    return tris


def _marker(ns: str, i: int, geometry: MarkerGeometry, color, frame_id: str) -> MarkerSpec:
    """The MarkerSpec of a shape's marker geometry; a profile makes a mesh with the profile as text."""
    extra = {}
    if geometry.profile:
        extra = dict(
            points=_revolution_mesh(geometry.profile),
            text=json.dumps({"profile": [list(p) for p in geometry.profile]}),
        )
    return MarkerSpec(
        ns=ns,
        id=i,
        type=geometry.marker_type,
        position=tuple(float(v) for v in geometry.position),
        orientation_xyzw=tuple(float(v) for v in geometry.orientation_xyzw),
        scale=tuple(float(v) for v in geometry.scale),
        color_rgba=color,
        frame_id=frame_id,
        **extra,
    )


def obstacle_markers(
    specs: Iterable[ObstacleSpec], safety_zone_m: float | None, frame_id: str = "world", replace: bool = False
) -> list[MarkerSpec]:
    """Markers of obstacles (ns ``obstacles``) and their safety zones (ns ``safety_zones``).

    Obstacle i has id i in both namespaces; each shape gives its own marker geometry
    (``core/obstacles/solid.py``). SPHERE: scale = (2r, 2r, 2r); CYLINDER: pose = the centre of
    its volume, scale = (2r, 2r, h), identity orientation (vertical axis); CUBE (a box): pose =
    centre and yaw quaternion, scale = edge lengths. A zone has diameter 2 * ``safety_zone_m``:
    a sphere's is a SPHERE about its centre, a box's a CUBE grown by the zone thickness on
    every side, any other's a CYLINDER (zone - r) taller than the obstacle's axis at each end.
    ``safety_zone_m=None`` writes no zones. ``replace=True`` starts with a DELETEALL of both
    namespaces, so the array replaces any earlier set.

    A ``revolution`` solid is a TRIANGLE_LIST mesh at ``spec.center`` (taken as the base of its
    axis: profile heights are measured up from it) with ``text`` = ``{"profile": [[h, r], ...]}``.
    """
    specs = list(specs)
    out: list[MarkerSpec] = []
    if replace:
        out += [
            MarkerSpec(ns=OBSTACLES_NS, id=0, type="delete_all", frame_id=frame_id),
            MarkerSpec(ns=SAFETY_ZONES_NS, id=0, type="delete_all", frame_id=frame_id),
        ]
    if safety_zone_m is not None:
        zone = float(safety_zone_m)
        if not (math.isfinite(zone) and zone > 0):
            raise ValueError(f"safety_zone_m must be a positive finite number, got {safety_zone_m!r}")
    for i, spec in enumerate(specs):
        shape = spec.shape
        out.append(_marker(OBSTACLES_NS, i, shape.marker_geometry(), COLORS["obstacle"], frame_id))
        if safety_zone_m is not None:
            out.append(
                _marker(SAFETY_ZONES_NS, i, shape.zone_marker_geometry(zone), COLORS["safety_zone"], frame_id)
            )
    return out
