"""Plain values <-> ROS 2 messages, and the checks of every message the nodes receive.

Building: :func:`marker_msg` / :func:`marker_array_msg` (from
:class:`~mobmanip_planner.recording.mcap_io.MarkerSpec`), :func:`joint_state_msg`,
:func:`float64_array_msg`, :func:`point_stamped_msg`, :func:`status_msg`.

The planner's step: :func:`command_msgs`, :func:`planner_status_values`, :func:`status_msgs`
and :func:`safe_controls` turn a ``StepOutput`` into messages; :func:`obstacle_input` makes the
obstacle part of a ``StepInput`` (``ros/measurement.py``'s ``MeasurementStream`` the rest).

Checking: :func:`measurement_from_joint_state`, :func:`goal_from_point_stamped` and
:func:`controls_from_float64_array` return numpy vectors or raise :class:`InputError` whose
message names the offending field, so a node can log it and report it on ``/planner/status``
instead of crashing.
"""

from __future__ import annotations

import importlib
from typing import Iterable, Sequence

import numpy as np
from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Float64MultiArray
from visualization_msgs.msg import Marker, MarkerArray

from ..core.planning.command import STATE_LEVEL

from .goal_frames import GoalFrameError, goal_in_world
from ..core.planning.step_io import ObstacleUpdate
from ..recording.mcap_io import MARKER_TYPES, MarkerSpec

#: contract joint order of every JointState that lists all coordinates (shared/CONTRACT.md)
JOINT_NAMES = (
    "base_x",
    "base_y",
    "base_theta",
    "wheel_right",
    "wheel_left",
    "arm_joint1",
    "arm_joint2",
    "arm_joint3",
)
#: contract order of the controls u on /effort_controller/commands
ACTUATOR_NAMES = ("wheel_right", "wheel_left", "arm_joint1", "arm_joint2", "arm_joint3")

_ACTIONS = {
    "add": Marker.ADD,
    "modify": Marker.MODIFY,
    "delete": Marker.DELETE,
    "delete_all": Marker.DELETEALL,
    "deleteall": Marker.DELETEALL,
}


class InputError(ValueError):
    """A received message that cannot be used; the message says which field and why."""


# ---------------------------------------------------------------------------------------
# time
def time_msg(t_s: float) -> Time:
    """builtin_interfaces/Time of ``t_s`` seconds (non-negative)."""
    ns = int(round(max(float(t_s), 0.0) * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _stamp(stamp) -> Time:
    if stamp is None:
        return Time()
    if isinstance(stamp, Time):
        return stamp
    if hasattr(stamp, "to_msg"):  # rclpy.time.Time
        return stamp.to_msg()
    return time_msg(stamp)


# ---------------------------------------------------------------------------------------
# building
def _marker_type_action(spec: MarkerSpec) -> tuple[int, int]:
    kind = spec.type
    forced = None
    if isinstance(kind, str):
        key = kind.lower()
        if key not in MARKER_TYPES:
            raise ValueError(
                f"marker {spec.ns}/{spec.id}: unknown type {kind!r}; expected one of {sorted(MARKER_TYPES)}"
            )
        if key in ("delete", "delete_all"):
            forced = _ACTIONS[key]
        kind = MARKER_TYPES[key]
    action = spec.action
    if isinstance(action, str):
        if action.lower() not in _ACTIONS:
            raise ValueError(
                f"marker {spec.ns}/{spec.id}: unknown action {action!r}; expected one of {sorted(_ACTIONS)}"
            )
        action = _ACTIONS[action.lower()]
    return int(kind), int(forced if forced is not None else action)


def _color(rgba: Sequence[float]) -> ColorRGBA:
    r, g, b, a = (float(v) for v in rgba)
    return ColorRGBA(r=r, g=g, b=b, a=a)


def marker_msg(spec: MarkerSpec, stamp=None, default_frame: str = "world") -> Marker:
    """visualization_msgs/Marker of a :class:`MarkerSpec` (``frame_id=None``: ``default_frame``)."""
    m = Marker()
    m.header.stamp = _stamp(stamp)
    m.header.frame_id = default_frame if spec.frame_id is None else str(spec.frame_id)
    m.ns = str(spec.ns)
    m.id = int(spec.id)
    m.type, m.action = _marker_type_action(spec)
    px, py, pz = (float(v) for v in spec.position)
    m.pose.position.x, m.pose.position.y, m.pose.position.z = px, py, pz
    ox, oy, oz, ow = (float(v) for v in spec.orientation_xyzw)
    o = m.pose.orientation
    o.x, o.y, o.z, o.w = ox, oy, oz, ow
    sx, sy, sz = (float(v) for v in spec.scale)
    m.scale.x, m.scale.y, m.scale.z = sx, sy, sz
    m.color = _color(spec.color_rgba)
    if spec.lifetime_s:
        ns = int(round(float(spec.lifetime_s) * 1e9))
        m.lifetime = Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
    m.frame_locked = bool(spec.frame_locked)
    if len(spec.points):
        m.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in spec.points]
    if len(spec.colors_rgba):
        m.colors = [_color(c) for c in spec.colors_rgba]
    m.text = str(spec.text)
    return m


def marker_array_msg(specs: Iterable[MarkerSpec], stamp=None, default_frame: str = "world") -> MarkerArray:
    """visualization_msgs/MarkerArray of MarkerSpec items, all with the same stamp."""
    stamp = _stamp(stamp)
    return MarkerArray(markers=[marker_msg(s, stamp, default_frame) for s in specs])


def joint_state_msg(
    names: Sequence[str],
    position: Sequence[float],
    velocity: Sequence[float] = (),
    effort: Sequence[float] = (),
    stamp=None,
    frame_id: str = "",
) -> JointState:
    """sensor_msgs/JointState; empty ``velocity`` / ``effort`` stay empty as ROS allows."""
    msg = JointState()
    msg.header.stamp = _stamp(stamp)
    msg.header.frame_id = frame_id
    msg.name = list(names)
    msg.position = np.asarray(position, dtype=float).tolist()
    msg.velocity = np.asarray(velocity, dtype=float).tolist()
    msg.effort = np.asarray(effort, dtype=float).tolist()
    return msg


def float64_array_msg(values: Sequence[float]) -> Float64MultiArray:
    """std_msgs/Float64MultiArray with an empty layout (what JointGroupEffortController takes)."""
    return Float64MultiArray(data=np.asarray(values, dtype=float).tolist())


def point_stamped_msg(xyz: Sequence[float], frame_id: str, stamp=None) -> PointStamped:
    msg = PointStamped()
    msg.header.stamp = _stamp(stamp)
    msg.header.frame_id = frame_id
    msg.point.x, msg.point.y, msg.point.z = (float(v) for v in xyz)
    return msg


def status_msg(level: int, name: str, message: str, values: dict, hardware_id: str = "") -> DiagnosticStatus:
    """diagnostic_msgs/DiagnosticStatus; ``level`` 0 OK, 1 WARN, 2 ERROR, 3 STALE."""
    return DiagnosticStatus(
        level=bytes([int(level)]),
        name=name,
        message=message,
        hardware_id=hardware_id,
        values=[KeyValue(key=str(k), value=str(v)) for k, v in values.items()],
    )


# ---------------------------------------------------------------------------------------
# checking
def _finite_vector(values, what: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float).reshape(-1)
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise InputError(f"{what}: non-finite value(s) at index {bad.tolist()}")
    return arr


def measurement_from_joint_state(
    msg: JointState, names: Sequence[str] = JOINT_NAMES
) -> tuple[np.ndarray, np.ndarray]:
    """(q, q_dot) in the order of ``names`` from a JointState that lists them in any order.

    Extra joints are ignored. Raises :class:`InputError` when a name is missing or repeated,
    when position or velocity does not have one value per name, or a needed value is not finite.
    """
    listed = list(msg.name)
    index = {}
    for i, name in enumerate(listed):
        if name in index:
            raise InputError(f"/joint_states: joint '{name}' is listed twice")
        index[name] = i
    missing = [n for n in names if n not in index]
    if missing:
        raise InputError(f"/joint_states: missing joint(s) {', '.join(missing)}")
    n = len(listed)
    if len(msg.position) != n:
        raise InputError(f"/joint_states: {len(msg.position)} positions for {n} names")
    if len(msg.velocity) != n:
        raise InputError(
            f"/joint_states: {len(msg.velocity)} velocities for {n} names (velocity is required)"
        )
    order = [index[name] for name in names]
    position = np.asarray(msg.position, dtype=float)[order]
    velocity = np.asarray(msg.velocity, dtype=float)[order]
    for label, arr in (("position", position), ("velocity", velocity)):
        bad = [names[i] for i in np.flatnonzero(~np.isfinite(arr))]
        if bad:
            raise InputError(f"/joint_states: non-finite {label} of {', '.join(bad)}")
    return position, velocity


def goal_from_point_stamped(
    msg: PointStamped, world_frame: str, base_frames=(), base_pose=None
) -> np.ndarray:
    """The goal P_f (3,) of a PointStamped in the world frame.

    An empty ``header.frame_id`` is the world frame (``msg_docs/topics.md``, as for obstacle
    markers); ``odom`` is the planner's world frame too; a goal in one of ``base_frames`` is
    transformed with the measured ``base_pose`` (x_c, y_c, theta) (``goal_frames.py``). Raises
    :class:`InputError` for another frame, a base-frame goal before any measurement, or a
    coordinate that is not finite.
    """
    frame = msg.header.frame_id
    p = msg.point
    goal = np.array([p.x, p.y, p.z], dtype=float)
    if not np.all(np.isfinite(goal)):
        raise InputError(f"goal ({p.x}, {p.y}, {p.z}) is not finite")
    try:
        return goal_in_world(goal, frame, world_frame, base_frames, base_pose)
    except GoalFrameError as exc:
        if frame in tuple(base_frames):
            raise InputError(str(exc)) from None
        raise InputError(f"goal frame '{frame}' is not the world frame '{world_frame}': {exc}") from None


def controls_from_float64_array(msg: Float64MultiArray, size: int) -> np.ndarray:
    """The control vector u (``size``,) of a Float64MultiArray; InputError on a wrong size or NaN."""
    data = msg.data
    if len(data) != size:
        raise InputError(f"command has {len(data)} values, expected {size} ({', '.join(ACTUATOR_NAMES)})")
    return _finite_vector(data, "command")


def all_finite(*arrays) -> bool:
    return all(bool(np.all(np.isfinite(np.asarray(a, dtype=float)))) for a in arrays)


# ---------------------------------------------------------------------------------------
# message types by name
def message_class(typename: str):
    """The rclpy message class of ``pkg/msg/Name`` (or ``pkg/Name``); ValueError if not importable."""
    parts = typename.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"message type {typename!r}: expected 'package/msg/Name'")
    pkg, kind, name = parts
    try:
        module = importlib.import_module(f"{pkg}.{kind}")
        return getattr(module, name)
    except (ImportError, AttributeError):
        raise ValueError(
            f"message type {typename!r} is not installed (no Python module {pkg}.{kind}.{name})"
        ) from None


def type_name(msg_class) -> str:
    """``pkg/msg/Name`` of an rclpy message class (``sensor_msgs/msg/JointState``)."""
    module = msg_class.__module__.split(".")
    return f"{module[0]}/{module[1]}/{msg_class.__name__}"


def finite_controls(u, last_u, size: int) -> tuple[np.ndarray, bool]:
    """``u`` with every non-finite value (or all of it, if it has the wrong size) replaced by the
    last published controls (zero before any); and whether anything was replaced."""
    u = np.asarray(u, dtype=float).reshape(-1)
    if u.shape == (size,) and np.all(np.isfinite(u)):
        return u, False
    fallback = np.asarray(last_u, dtype=float) if last_u is not None else np.zeros(size)
    return (np.where(np.isfinite(u), u, fallback) if u.shape == (size,) else fallback.copy()), True


# ---------------------------------------------------------------------------------------
# the planner's step: StepOutput -> messages
def obstacle_input(update) -> ObstacleUpdate:
    """An obstacle intake's update (``obstacle_intake.ObstacleUpdate``) as the step's input, with
    each marker's (ns, id) as its key, so the planner tracks obstacles by key across updates."""
    keys = tuple(update.keys) if len(update.keys) == len(update.specs) else None
    return ObstacleUpdate(tuple(update.specs), update.obstacle_set, update.zone, keys=keys or None)


def command_msgs(out, names: Sequence[str], u, stamp) -> tuple[Float64MultiArray, JointState | None]:
    """``effort_controller/commands`` (the published controls ``u``) and ``planner/reference``
    (planned q, q_dot; effort = u for the actuated joints, 0.0 before them) of a ``StepOutput``;
    no reference when the plan is not finite."""
    command = out.command
    if not all_finite(command.q_ref, command.q_dot_ref):
        return float64_array_msg(u), None
    effort = np.concatenate([np.zeros(len(names) - len(u)), u])
    return float64_array_msg(u), joint_state_msg(names, command.q_ref, command.q_dot_ref, effort, stamp)


def planner_status_values(diagnostics: dict, update, stream_values: dict, clipped: bool, loop: dict) -> dict:
    """``/planner/status`` values: the step's diagnostics (``StepOutput.diagnostics``), the
    obstacle intake's latest ``update`` (None before one; its error fills an empty reason), the
    measurement stream's and the control loop's values."""
    values = dict(diagnostics)
    error = update.error if update is not None else ""
    if not values.get("reason") and error:
        values["reason"] = error
    values.update(
        {
            "obstacles": str(len(update.specs) if update is not None else 0),
            "obstacles_received": str(update.received if update is not None else 0),
            "obstacles_culled": str(update.culled if update is not None else 0),
            "obstacles_capped": str(update.capped if update is not None else 0),
            "obstacles_processing_ms": f"{1e3 * update.seconds:.1f}" if update is not None else "0",
            "obstacle_error": error,
            # markers of the latest array skipped by the intake: "ns/id: reason", the rest kept
            "obstacles_skipped": "; ".join(
                f"{ns}/{key}: {reason}" for ns, key, reason in (update.skipped if update is not None else ())
            ),
            **stream_values,
            "controls_clipped": "true" if clipped else "false",
            **loop,
        }
    )
    return values


def status_msgs(
    state, values: dict, names: tuple[str, str], hardware_id: str, stamp
) -> tuple[DiagnosticStatus, DiagnosticArray]:
    """``/planner/status`` and ``/diagnostics`` (stamped) of ``state`` with its ``values``;
    ``names``: the two entries' names; the level from the state (``STATE_LEVEL``)."""
    level = STATE_LEVEL.get(state, 2)
    array = DiagnosticArray(status=[status_msg(level, names[1], state, values, hardware_id=hardware_id)])
    array.header.stamp = _stamp(stamp)
    return status_msg(level, names[0], state, values, hardware_id=hardware_id), array


def safe_controls(u, last_u, u_min, u_max) -> tuple[np.ndarray, bool, bool]:
    """u as published: finite (else the last published u, else zero: :func:`finite_controls`)
    and clipped to [u_min, u_max]; whether it was repaired, whether it was clipped."""
    u, repaired = finite_controls(u, last_u, len(u_min))
    clipped = np.clip(u, u_min, u_max)
    return clipped, repaired, bool(np.any(clipped != u))
