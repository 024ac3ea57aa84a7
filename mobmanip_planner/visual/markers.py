"""Obstacles and the robot as RViz/Foxglove markers, and obstacles back from markers. ROS-free.

Writing produces :class:`~mobmanip_planner.recording.mcap_io.MarkerSpec` items (what
``RunRecorder.markers`` records; the ROS layer converts them to visualization_msgs).
Reading takes *any* marker object by duck typing: a ``rosbags``-decoded message (from
:func:`~mobmanip_planner.recording.mcap_io.read_run`), an rclpy ``visualization_msgs.msg.Marker``
or a ``MarkerSpec``.

Conventions (``msg_docs/markers.md``):

* ``/obstacles``: one SPHERE or CYLINDER per obstacle (pose = volume centre, scale =
  diameters and height as RViz draws them; a cylinder's axis is vertical), namespace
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
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from ..core.io.scenario import ObstacleSpec
from ..core.obstacles.solid import MarkerGeometry
from ..recording.mcap_io import MARKER_TYPES, MarkerSpec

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
    "apply_marker_array",
]

OBSTACLES_NS = "obstacles"
SAFETY_ZONES_NS = "safety_zones"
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

# visualization_msgs/msg/Marker constants
CUBE, SPHERE, CYLINDER, LINE_STRIP, SPHERE_LIST, TEXT_VIEW_FACING, TRIANGLE_LIST = 1, 2, 3, 4, 7, 9, 11
ADD, DELETE, DELETEALL = 0, 2, 3
_TYPE_NAMES = {
    0: "ARROW",
    1: "CUBE",
    2: "SPHERE",
    3: "CYLINDER",
    4: "LINE_STRIP",
    5: "LINE_LIST",
    6: "CUBE_LIST",
    7: "SPHERE_LIST",
    8: "POINTS",
    9: "TEXT_VIEW_FACING",
    10: "MESH_RESOURCE",
    11: "TRIANGLE_LIST",
    12: "ARROW_STRIP",
}
_ACTION_NAMES = {"add": ADD, "modify": ADD, "delete": DELETE, "delete_all": DELETEALL, "deleteall": DELETEALL}

_IDENTITY = (0.0, 0.0, 0.0, 1.0)
_ANGLE_TOL = 1e-6
_SIZE_TOL = 1e-9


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


def _rotate(quat: Sequence[float], v: Sequence[float]) -> np.ndarray:
    """Rotate vector ``v`` by the unit quaternion ``quat`` (x, y, z, w)."""
    x, y, z, w = quat
    u = np.array([x, y, z])
    v = np.asarray(v, dtype=float)
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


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
    its volume, scale = (2r, 2r, h), identity orientation (vertical axis). A zone has diameter
    2 * ``safety_zone_m``: a sphere's is a SPHERE about its centre, any other's a CYLINDER
    (zone - r) taller than the obstacle's axis at each end. ``safety_zone_m=None`` writes no
    zones. ``replace=True`` starts with a DELETEALL of both namespaces, so the array replaces
    any earlier set.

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


# ---------------------------------------------------------------------------------------
# reading (duck typing)
def _markers_of(markers: Any) -> list:
    """The marker list of a MarkerArray-like object, a dict from :func:`apply_marker_array`,
    or an iterable."""
    if isinstance(markers, Mapping):
        return list(markers.values())
    inner = getattr(markers, "markers", None)
    if inner is not None and not isinstance(markers, (list, tuple)):
        return list(inner)
    return list(markers)


def _xyz(v: Any) -> tuple[float, float, float]:
    if hasattr(v, "x"):
        return (float(v.x), float(v.y), float(v.z))
    a, b, c = v
    return (float(a), float(b), float(c))


def _type_action(m: Any) -> tuple[int, int]:
    mtype, action = m.type, getattr(m, "action", ADD)
    forced = None
    if isinstance(mtype, str):
        key = mtype.lower()
        if key in ("delete", "delete_all"):
            forced = _ACTION_NAMES[key]
        if key not in MARKER_TYPES:
            raise ValueError(f"marker {m.ns}/{m.id}: unknown type {mtype!r}")
        mtype = MARKER_TYPES[key]
    if isinstance(action, str):
        if action.lower() not in _ACTION_NAMES:
            raise ValueError(f"marker {m.ns}/{m.id}: unknown action {action!r}")
        action = _ACTION_NAMES[action.lower()]
    return int(mtype), int(forced if forced is not None else action)


def _view(m: Any) -> dict:
    """Plain values of a marker: ns, id, type, action, position, orientation (x, y, z, w),
    scale, frame, text."""
    mtype, action = _type_action(m)
    pose = getattr(m, "pose", None)
    if pose is not None:
        position = _xyz(pose.position)
        o = pose.orientation
        orientation = (float(o.x), float(o.y), float(o.z), float(o.w))
    else:  # MarkerSpec
        position = tuple(float(v) for v in m.position)
        orientation = tuple(float(v) for v in m.orientation_xyzw)
    header = getattr(m, "header", None)
    frame = header.frame_id if header is not None else getattr(m, "frame_id", None)
    return dict(
        ns=str(m.ns),
        id=int(m.id),
        type=mtype,
        action=action,
        position=position,
        orientation=orientation,
        scale=_xyz(m.scale),
        frame_id=frame,
        text=str(getattr(m, "text", "")),
    )


def apply_marker_array(
    current: Mapping[tuple[str, int], Any] | None, markers: Any
) -> dict[tuple[str, int], Any]:
    """Apply one MarkerArray (or a list of markers) to the set ``current`` keyed by (ns, id).

    In message order, as RViz does: ADD/MODIFY stores the marker under (ns, id), DELETE
    removes that key, DELETEALL removes every marker (of its ``ns`` only, when ``ns`` is not
    empty; visualization_msgs/Marker). Returns a new dict; ``current`` is not modified, so a
    message that raises (unknown action) leaves the caller's set as it was.
    """
    out = dict(current or {})
    for m in _markers_of(markers):
        _, action = _type_action(m)
        key = (str(m.ns), int(m.id))
        if action == ADD:
            out[key] = m
        elif action == DELETE:
            out.pop(key, None)
        elif action == DELETEALL:
            if key[0]:
                out = {k: v for k, v in out.items() if k[0] != key[0]}
            else:
                out = {}
        else:
            raise ValueError(
                f"marker {key[0]}/{key[1]}: unknown action {action} (0 ADD, 2 DELETE, 3 DELETEALL)"
            )
    return out


def _check_finite(where: str, name: str, values: Sequence[float]) -> None:
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"marker {where}: {name} {tuple(values)} is not finite")


def _check_vertical(where: str, orientation: Sequence[float]) -> None:
    """A cylinder's axis must stay vertical: identity, or a pure yaw (symmetric about z).

    An all-zero quaternion counts as identity (RViz does the same)."""
    q = np.asarray(orientation, dtype=float)
    n = float(np.linalg.norm(q))
    if n == 0.0:
        return
    axis = _rotate(q / n, (0.0, 0.0, 1.0))
    if abs(axis[2] - 1.0) > _ANGLE_TOL:
        raise ValueError(
            f"marker {where}: cylinder orientation {tuple(orientation)} tilts its axis to "
            f"{tuple(np.round(axis, 6))}; obstacle cylinders must be vertical (identity orientation)"
        )


def _positive(where: str, name: str, value: float) -> None:
    if not value > 0:
        raise ValueError(f"marker {where}: {name} must be positive, got {value}")


def _parse_profile(where: str, text: str) -> tuple[tuple[float, float], ...]:
    try:
        raw = json.loads(text)["profile"]
        profile = tuple((float(h), float(r)) for h, r in raw)
    except (ValueError, KeyError, TypeError) as exc:
        raise ValueError(
            f"marker {where}: a TRIANGLE_LIST obstacle needs text "
            f"'{{\"profile\": [[h, r], ...]}}' (solid of revolution): {exc}"
        ) from None
    if len(profile) < 2 or any(not (math.isfinite(h) and math.isfinite(r)) for h, r in profile):
        raise ValueError(f"marker {where}: profile needs at least two finite [h, r] pairs")
    if any(r < 0 for _, r in profile) or any(b[0] <= a[0] for a, b in zip(profile, profile[1:])):
        raise ValueError(f"marker {where}: profile heights must increase and radii be non-negative")
    if max(r for _, r in profile) <= 0:
        raise ValueError(f"marker {where}: profile must have a positive radius")
    return profile


def _obstacle_of(v: dict) -> ObstacleSpec:
    """The obstacle one ADD marker describes, after checking the marker (see obstacle_markers)."""
    where = f"{v['ns']}/{v['id']}"
    _check_finite(where, "pose position", v["position"])
    _check_finite(where, "pose orientation", v["orientation"])
    sx, sy, sz = v["scale"]
    mtype = v["type"]
    if mtype == SPHERE:
        _check_finite(where, "scale", v["scale"])
        _positive(where, "scale.x (diameter)", sx)
        if abs(sx - sy) > _SIZE_TOL * max(1.0, sx) or abs(sx - sz) > _SIZE_TOL * max(1.0, sx):
            raise ValueError(
                f"marker {where}: SPHERE scale {v['scale']} must have equal x, y, z "
                "(an ellipsoid is not an obstacle type)"
            )
        return ObstacleSpec(type="sphere", center=v["position"], radius=0.5 * sx)
    if mtype == CYLINDER:
        _check_finite(where, "scale", v["scale"])
        _positive(where, "scale.x (diameter)", sx)
        _positive(where, "scale.z (height)", sz)
        if abs(sx - sy) > _SIZE_TOL * max(1.0, sx):
            raise ValueError(f"marker {where}: CYLINDER scale.x {sx} != scale.y {sy} (elliptic cylinder)")
        _check_vertical(where, v["orientation"])
        return ObstacleSpec(type="cylinder", center=v["position"], radius=0.5 * sx, height=sz)
    if mtype == TRIANGLE_LIST:
        _check_vertical(where, v["orientation"])
        profile = _parse_profile(where, v["text"])
        return ObstacleSpec(type="revolution", center=v["position"], profile=profile)
    raise ValueError(
        f"marker {where}: type {_TYPE_NAMES.get(mtype, mtype)} is not an obstacle (use SPHERE or CYLINDER)"
    )


def obstacles_from_markers(
    markers: Any, world_frame: str | None = None, namespaces: Iterable[str] | None = None
) -> tuple[list[ObstacleSpec], float | None]:
    """Obstacles and the safety-zone radius encoded by markers (see :func:`obstacle_markers`).

    ``markers``: a MarkerArray-like object (its ``markers`` are applied in order with
    DELETE/DELETEALL semantics, starting from an empty set), a list of markers, or the dict
    of :func:`apply_marker_array`. Markers of namespace ``safety_zones`` give the zone radius
    (half their diameter; they must all agree); every other SPHERE/CYLINDER (any namespace) is
    an obstacle; TEXT_VIEW_FACING labels are ignored. Obstacles come out sorted by (ns, id).
    ``world_frame``: when given, a marker whose frame id is neither empty nor this raises.
    ``namespaces``: when given, only markers of these namespaces are read (for example
    ``("obstacles", "safety_zones")`` out of ``/planner/robot_markers``).

    Raises ``ValueError('marker ns/id: reason')`` for a malformed marker: a SPHERE without
    equal x/y/z scale, a CYLINDER with scale.x != scale.y or a tilted axis, non-positive or
    non-finite sizes, a non-finite pose, an unsupported type, or zones of different radii.
    Returns ``(specs, safety_zone_m)``, ``safety_zone_m = None`` without zone markers.
    """
    current = markers if isinstance(markers, Mapping) else apply_marker_array({}, markers)
    wanted = None if namespaces is None else set(namespaces)
    specs: list[ObstacleSpec] = []
    zone: float | None = None
    zone_where = ""
    for key in sorted(current, key=lambda k: (k[0], k[1])):
        if wanted is not None and key[0] not in wanted:
            continue
        v = _view(current[key])
        where = f"{v['ns']}/{v['id']}"
        if v["type"] == TEXT_VIEW_FACING:
            continue
        if world_frame is not None and v["frame_id"] not in (None, "", world_frame):
            raise ValueError(
                f"marker {where}: frame '{v['frame_id']}' is not the world frame '{world_frame}'"
            )
        spec = _obstacle_of(v)
        try:  # the shape's own checks (a revolution profile starts at height 0)
            radius = spec.shape.characteristic_radius_m
        except ValueError as exc:
            raise ValueError(f"marker {where}: {exc}") from None
        if v["ns"] == SAFETY_ZONES_NS:
            if zone is not None and abs(radius - zone) > 1e-9 * max(1.0, zone):
                raise ValueError(
                    f"marker {where}: safety-zone radius {radius} differs from {zone} of "
                    f"{zone_where}; all obstacles share one zone radius"
                )
            zone, zone_where = radius, where
            continue
        specs.append(spec)
    if zone is not None:
        for spec in specs:
            radius = spec.shape.characteristic_radius_m
            if zone <= radius:
                raise ValueError(
                    f"marker {zone_where}: safety-zone radius {zone} m does not exceed the radius "
                    f"{radius} m of an obstacle at {spec.center}"
                )
    return specs, zone
