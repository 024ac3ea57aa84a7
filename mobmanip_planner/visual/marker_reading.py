"""Obstacles back from markers (``/obstacles``, recordings): duck-typed reading, RViz's
ADD/DELETE/DELETEALL, and the checks that decide whether the planner can use a marker.
ROS-free. Conventions: ``markers.py`` (its module docstring) and ``msg_docs/markers.md``.

A marker is taken by duck typing: a ``rosbags``-decoded message, an rclpy
``visualization_msgs.msg.Marker``, the plain objects of ``ros/obstacle_intake.parse_marker_array``
or a ``MarkerSpec``. A marker the planner cannot use is skipped and reported by its (ns, id)
(:func:`read_obstacle_markers`); the rest of the array is kept.
"""

from __future__ import annotations

import json
import math
from typing import Any, Iterable, Mapping, NamedTuple, Sequence

import numpy as np

from ..core.io.scenario import ObstacleSpec
from ..recording.marker_spec import MARKER_TYPES

SAFETY_ZONES_NS = "safety_zones"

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


def _rotate(quat: Sequence[float], v: Sequence[float]) -> np.ndarray:
    """Rotate vector ``v`` by the unit quaternion ``quat`` (x, y, z, w)."""
    x, y, z, w = quat
    u = np.array([x, y, z])
    v = np.asarray(v, dtype=float)
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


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
    current: Mapping[tuple[str, int], Any] | None, markers: Any, skipped: list | None = None
) -> dict[tuple[str, int], Any]:
    """Apply one MarkerArray (or a list of markers) to the set ``current`` keyed by (ns, id).

    In message order, as RViz does: ADD/MODIFY stores the marker under (ns, id), DELETE
    removes that key, DELETEALL removes every marker (of its ``ns`` only, when ``ns`` is not
    empty; visualization_msgs/Marker). Returns a new dict; ``current`` is not modified, so a
    message that raises (unknown action or type) leaves the caller's set as it was. With a
    list ``skipped``, such a marker is skipped instead and ``(ns, id, reason)`` appended to it;
    the rest of the array is applied.
    """
    out = dict(current or {})
    for m in _markers_of(markers):
        key = (str(m.ns), int(m.id))
        try:
            _, action = _type_action(m)
            if action not in (ADD, DELETE, DELETEALL):
                raise ValueError(
                    f"marker {key[0]}/{key[1]}: unknown action {action} (0 ADD, 2 DELETE, 3 DELETEALL)"
                )
        except ValueError as exc:
            if skipped is None:
                raise
            skipped.append((key[0], key[1], str(exc)))
            continue
        if action == ADD:
            out[key] = m
        elif action == DELETE:
            out.pop(key, None)
        elif key[0]:
            out = {k: v for k, v in out.items() if k[0] != key[0]}
        else:
            out = {}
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
    if mtype == CUBE:
        _check_finite(where, "scale", v["scale"])
        for axis, value in zip("xyz", v["scale"]):
            _positive(where, f"scale.{axis} (edge length)", value)
        size, yaw = _upright_box(where, v["orientation"], v["scale"])
        return ObstacleSpec(type="box", center=v["position"], size=size, yaw=yaw)
    if mtype == TRIANGLE_LIST:
        _check_vertical(where, v["orientation"])
        profile = _parse_profile(where, v["text"])
        return ObstacleSpec(type="revolution", center=v["position"], profile=profile)
    raise ValueError(
        f"marker {where}: type {_TYPE_NAMES.get(mtype, mtype)} is not an obstacle "
        "(use SPHERE, CYLINDER, CUBE or a TRIANGLE_LIST solid of revolution)"
    )


def _upright_box(where: str, orientation: Sequence[float], scale: Sequence[float]):
    """(size, yaw) of a CUBE whose pose turns it only about the vertical: one of its own axes
    must be vertical (within 1e-6); that axis's edge is the height, the other two, in order,
    are the box's x and y, and the yaw is that of its x. A tilted cube raises."""
    q = np.asarray(orientation, dtype=float)
    n = float(np.linalg.norm(q))
    q = np.array(_IDENTITY) if n == 0.0 else q / n
    axes = [_rotate(q, e) for e in np.eye(3)]  # the cube's own axes in the world
    vertical = [k for k in range(3) if abs(abs(axes[k][2]) - 1.0) <= _ANGLE_TOL]
    if not vertical:
        raise ValueError(
            f"marker {where}: CUBE orientation {tuple(orientation)} tilts the box (no edge is vertical); "
            "obstacle boxes may turn about the vertical only"
        )
    k = vertical[0]
    i, j = (a for a in range(3) if a != k)
    yaw = math.atan2(axes[i][1], axes[i][0])
    return (float(scale[i]), float(scale[j]), float(scale[k])), float(yaw)


class MarkerObstacles(NamedTuple):
    """What :func:`read_obstacle_markers` makes of a marker set: the obstacles (sorted by (ns,
    id)), the safety-zone radius (None without zone markers), the markers it skipped, each
    as (ns, id, reason), and the (ns, id) of each obstacle (``core.world.World`` keys)."""

    specs: list
    safety_zone_m: float | None
    skipped: tuple[tuple[str, int, str], ...] = ()
    keys: tuple[tuple[str, int], ...] = ()  # (ns, id) of each of ``specs`` (the world's keys)


def read_obstacle_markers(
    markers: Any, world_frame: str | None = None, namespaces: Iterable[str] | None = None
) -> MarkerObstacles:
    """Obstacles and the safety-zone radius encoded by markers (see :func:`obstacle_markers`);
    a marker that cannot be used is skipped and reported by its (ns, id), the rest kept.

    ``markers``: a MarkerArray-like object (its ``markers`` are applied in order with
    DELETE/DELETEALL semantics, starting from an empty set), a list of markers, or the dict
    of :func:`apply_marker_array`. Markers of namespace ``safety_zones`` give the zone radius
    (half their diameter; they must all agree: a zone marker that disagrees with the first is
    skipped); every other SPHERE/CYLINDER/CUBE/profiled TRIANGLE_LIST (any namespace) is an
    obstacle; TEXT_VIEW_FACING labels are ignored. ``world_frame``: when given, a marker whose
    frame id is neither empty nor this is skipped. ``namespaces``: when given, only markers of
    these namespaces are read (for example ``("obstacles", "safety_zones")`` out of
    ``/planner/robot_markers``).

    Skipped (with the reason): a SPHERE without equal x/y/z scale, a CYLINDER with scale.x !=
    scale.y or a tilted axis, a CUBE that is tilted (not turned about the vertical only),
    non-positive or non-finite sizes, a non-finite pose, an unsupported type or action, a zone
    of another radius, an obstacle whose radius is not inside the zone radius.
    """
    skipped: list[tuple[str, int, str]] = []
    current = markers if isinstance(markers, Mapping) else apply_marker_array({}, markers, skipped)
    wanted = None if namespaces is None else set(namespaces)
    found: list[tuple[ObstacleSpec, float, tuple[str, int]]] = []
    zone: float | None = None
    zone_where = ""
    for key in sorted(current, key=lambda k: (k[0], k[1])):
        if wanted is not None and key[0] not in wanted:
            continue
        try:
            v = _view(current[key])
            if v["type"] == TEXT_VIEW_FACING:
                continue
            where = f"{v['ns']}/{v['id']}"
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
        except (ValueError, TypeError, AttributeError) as exc:
            skipped.append((str(key[0]), int(key[1]), _reason(exc, key)))
            continue
        found.append((spec, radius, key))
    specs: list[ObstacleSpec] = []
    keys: list[tuple[str, int]] = []
    for spec, radius, key in found:
        if zone is not None and zone <= radius:
            reason = (
                f"marker {key[0]}/{key[1]}: safety-zone radius {zone} m (of {zone_where}) does not exceed "
                f"the radius {radius} m of this obstacle at {spec.center}"
            )
            skipped.append((key[0], key[1], reason))
            continue
        specs.append(spec)
        keys.append((str(key[0]), int(key[1])))
    return MarkerObstacles(specs, zone, tuple(skipped), tuple(keys))


def _reason(exc: BaseException, key) -> str:
    text = str(exc)
    return text if text.startswith("marker ") else f"marker {key[0]}/{key[1]}: {text}"


def obstacles_from_markers(
    markers: Any, world_frame: str | None = None, namespaces: Iterable[str] | None = None
) -> tuple[list[ObstacleSpec], float | None]:
    """Strict :func:`read_obstacle_markers`: ``(specs, safety_zone_m)``, or
    ``ValueError('marker ns/id: reason')`` for the first marker it would skip (offline readers
    of recordings that the project wrote itself)."""
    result = read_obstacle_markers(markers, world_frame, namespaces)
    if result.skipped:
        raise ValueError(result.skipped[0][2])
    return result.specs, result.safety_zone_m
