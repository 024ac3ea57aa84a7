"""Record runs to a single rosbag2-layout MCAP file, and read them back, without ROS.

The file is what ``ros2 bag record -s mcap`` writes into its bag directory, minus the
directory: profile ``ros2``, one ``ros2msg`` schema per message type (the concatenated
``.msg`` text, dependencies after ``====`` separators), channels with ``cdr`` message
encoding and the rosbag2 channel metadata (``offered_qos_profiles``, ``topic_type_hash``),
zstd-compressed chunks with message indexes and a summary section.

It opens in Foxglove, in ``rosbags`` (``rosbags.rosbag2.Reader`` and
``rosbags.highlevel.AnyReader`` accept a bare ``*.mcap`` file: the suffix selects the MCAP
storage reader, no ``metadata.yaml`` needed) and in ``mcap_ros2.reader``/``mcap_ros2.decoder``.

Messages are built and CDR-serialised with the ``rosbags`` typestore for ROS 2 Jazzy, so
this module imports neither rclpy nor any generated ``*_msgs`` package. Timestamps are
simulated time: ``t_s`` (float seconds) becomes the MCAP ``log_time``/``publish_time`` in
nanoseconds and the message's ``header.stamp``.

Crash safety: the writer ends its chunk and flushes the file every ``flush_period_s`` of wall
time (0.25 s), so a recorder killed with SIGKILL loses at most that much; the data written
before is recovered by :func:`read_run` / :func:`scan_mcap`, which read a file without its
summary (a run that never finished) with ``mcap``'s stream reader and say what was lost.
"""

from __future__ import annotations

import math
import os
import struct
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

__all__ = [
    "DEFAULT_QOS",
    "LATCHED_QOS",
    "MarkerSpec",
    "MARKER_TYPES",
    "RunRecorder",
    "RecordingError",
    "McapScan",
    "read_run",
    "read_run_report",
    "scan_mcap",
    "check_mcap_file",
    "typestore",
]

_MAGIC = b"\x89MCAP0\r\n"


class RecordingError(ValueError):
    """A file that is not a readable recording (empty, not MCAP, nothing recoverable)."""

_NS_PER_S = 1_000_000_000

# rosbag2 (Jazzy, metadata version 9) spelling of a QoS profile; "infinite" durations are
# RMW_DURATION_INFINITE split into sec/nsec, as rosbag2 writes them.
_INFINITE = {"sec": 9223372036, "nsec": 854775807}


def _qos_yaml(durability: str, depth: int) -> str:
    return (
        f"- history: keep_last\n"
        f"  depth: {depth}\n"
        f"  reliability: reliable\n"
        f"  durability: {durability}\n"
        f"  deadline:\n    sec: {_INFINITE['sec']}\n    nsec: {_INFINITE['nsec']}\n"
        f"  lifespan:\n    sec: {_INFINITE['sec']}\n    nsec: {_INFINITE['nsec']}\n"
        f"  liveliness: automatic\n"
        f"  liveliness_lease_duration:\n    sec: {_INFINITE['sec']}\n    nsec: {_INFINITE['nsec']}\n"
        f"  avoid_ros_namespace_conventions: false"
    )


DEFAULT_QOS = _qos_yaml("volatile", 10)
"""offered_qos_profiles of an ordinary topic (reliable, volatile, keep_last 10)."""
LATCHED_QOS = _qos_yaml("transient_local", 1)
"""offered_qos_profiles of a latched topic such as ``/obstacles`` (transient-local, depth 1)."""

MARKER_TYPES: dict[str, int] = {
    "arrow": 0,
    "cube": 1,
    "sphere": 2,
    "cylinder": 3,
    "line_strip": 4,
    "line_list": 5,
    "cube_list": 6,
    "sphere_list": 7,
    "points": 8,
    "text_view_facing": 9,
    "text": 9,
    "mesh_resource": 10,
    "triangle_list": 11,
    "arrow_strip": 12,
    # pseudo types: an action rather than a shape
    "delete": 0,
    "delete_all": 0,
}
_MARKER_ACTIONS: dict[str, int] = {"add": 0, "modify": 0, "delete": 2, "delete_all": 3, "deleteall": 3}
_STATUS_LEVELS: dict[str, int] = {"ok": 0, "warn": 1, "error": 2, "stale": 3}

_TYPESTORE = None


def typestore():
    """The shared ``rosbags`` typestore of ROS 2 Jazzy (built once, ~0.1 s)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import Stores, get_typestore

        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


@dataclass
class MarkerSpec:
    """One RViz/Foxglove marker, in plain Python values.

    ``type`` is a name from :data:`MARKER_TYPES` (``'sphere'``, ``'cylinder'``, ``'cube'``,
    ``'line_strip'``, ...) or the integer constant of visualization_msgs/msg/Marker.
    ``type='delete_all'`` (or ``action='delete_all'``) clears the namespace's markers.
    ``position`` is the volume centre and ``scale`` the full extents (diameters, height),
    as RViz draws them; ``frame_id=None`` means the recorder's world frame.
    """

    ns: str
    id: int
    type: str | int
    position: Sequence[float] = (0.0, 0.0, 0.0)
    orientation_xyzw: Sequence[float] = (0.0, 0.0, 0.0, 1.0)
    scale: Sequence[float] = (1.0, 1.0, 1.0)
    color_rgba: Sequence[float] = (1.0, 1.0, 1.0, 1.0)
    points: Sequence[Sequence[float]] = ()
    frame_id: str | None = None
    action: str | int = "add"
    text: str = ""
    lifetime_s: float = 0.0
    frame_locked: bool = False
    colors_rgba: Sequence[Sequence[float]] = ()


def _to_ns(t_s: float) -> int:
    t = float(t_s)
    if not math.isfinite(t) or t < 0.0:
        raise ValueError(f"timestamp t_s={t_s!r} must be a finite, non-negative number of seconds")
    return int(round(t * _NS_PER_S))


# ---------------------------------------------------------------------------------------
# CDR encoding of the recorded types.
#
# rosbags' generic serialiser costs ~20 us for a JointState; these hand-written encoders of
# the five hot message types cost a few us. test_recording.py checks them byte for byte
# against rosbags' serialize_cdr. Layout: XCDR1 little-endian (encapsulation 00 01 00 00),
# every primitive aligned to its size measured from the end of the encapsulation header;
# a sequence is a uint32 count, then its elements (no alignment when it is empty).
_ENCAP = b"\x00\x01\x00\x00"
_U32 = struct.Struct("<I")
_I32 = struct.Struct("<i")
_TIME = struct.Struct("<iI")
_I32X3 = struct.Struct("<iii")
_F64X3 = struct.Struct("<3d")
_F64X7 = struct.Struct("<7d")
_F64X4 = struct.Struct("<4d")
_F32X4 = struct.Struct("<4f")
_ZEROS = bytes(8)


def _pad(b: bytearray, n: int) -> None:
    # Offsets count from the end of the 4-byte encapsulation header.
    r = (len(b) - 4) % n
    if r:
        b += _ZEROS[: n - r]


def _str(b: bytearray, s: str) -> None:
    data = s.encode()
    r = len(b) & 3  # == (len(b) - 4) % 4
    if r:
        b += _ZEROS[: 4 - r]
    b += _U32.pack(len(data) + 1) + data + b"\x00"


_STR_CACHE: dict[str, bytes] = {}


def _str_cached(b: bytearray, s: str) -> None:
    """:func:`_str` for strings that recur (keys, names, states): encoded once."""
    enc = _STR_CACHE.get(s)
    if enc is None:
        data = s.encode()
        enc = _U32.pack(len(data) + 1) + data + b"\x00"
        if len(_STR_CACHE) < 4096:
            _STR_CACHE[s] = enc
    r = len(b) & 3
    if r:
        b += _ZEROS[: 4 - r]
    b += enc


def _f64_seq(b: bytearray, arr: np.ndarray) -> None:
    _pad(b, 4)
    n = arr.shape[0]
    b += _U32.pack(n)
    if n:
        _pad(b, 8)
        b += arr.tobytes()


def _stamp(b: bytearray, ns: int) -> None:
    b += _TIME.pack(ns // _NS_PER_S, ns % _NS_PER_S)


def _f64(values: Any) -> np.ndarray:
    """Values as a contiguous little-endian float64 vector."""
    return np.ascontiguousarray(values, dtype="<f8").reshape(-1)


def _marker_type(m: "MarkerSpec") -> tuple[int, int]:
    if isinstance(m.type, str):
        key = m.type.lower()
        try:
            mtype = MARKER_TYPES[key]
        except KeyError:
            raise ValueError(
                f"marker {m.ns!r}/{m.id}: unknown type {m.type!r}; expected one of {sorted(MARKER_TYPES)}"
            ) from None
    else:
        key = ""
        mtype = int(m.type)
    if key in ("delete", "delete_all"):
        return mtype, _MARKER_ACTIONS[key]
    if isinstance(m.action, str):
        try:
            action = _MARKER_ACTIONS[m.action.lower()]
        except KeyError:
            raise ValueError(
                f"marker {m.ns!r}/{m.id}: unknown action {m.action!r}; expected one of {sorted(_MARKER_ACTIONS)}"
            ) from None
    else:
        action = int(m.action)
    return mtype, action


def _status_level(level: int | str) -> int:
    if isinstance(level, str):
        try:
            return _STATUS_LEVELS[level.lower()]
        except KeyError:
            raise ValueError(f"status level {level!r}: expected 0..3 or one of {sorted(_STATUS_LEVELS)}") from None
    lvl = int(level)
    if not 0 <= lvl <= 3:
        raise ValueError(f"status level {level!r}: expected 0 (OK), 1 (WARN), 2 (ERROR) or 3 (STALE)")
    return lvl


class RunRecorder:
    """Write one run to a single MCAP file (rosbag2 layout), in simulated time.

    Use as a context manager::

        with RunRecorder("out/run.mcap") as rec:
            rec.joint_state("/joint_states", t, JOINT_NAMES, q, qd)
            rec.float64_array("/effort_controller/commands", t, u)

    Channels are created on first use of a topic; a topic keeps the type it was first
    written with. Topics in ``latched_topics`` are declared transient-local (depth 1) in
    their QoS metadata, so a replay re-offers them to late joiners as ``/obstacles`` is.
    The file is complete (summary and footer written) only after :meth:`close`.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        world_frame: str = "world",
        *,
        latched_topics: Iterable[str] = ("/obstacles", "/robot_description"),
        compression: str = "zstd",
        chunk_size: int = 1 << 20,
        metadata: Mapping[str, str] | None = None,
        flush_period_s: float | None = 0.25,
    ) -> None:
        from mcap.writer import CompressionType, Writer

        self.path = Path(path)
        if self.path.suffix != ".mcap":
            raise ValueError(
                f"recording path {str(self.path)!r} must end in '.mcap' "
                "(rosbags picks its MCAP reader by that suffix)"
            )
        self.world_frame = str(world_frame)
        self._latched = set(latched_topics)
        self._ts = typestore()
        try:
            comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}[
                compression
            ]
        except KeyError:
            raise ValueError(f"compression={compression!r}: expected 'zstd', 'lz4' or 'none'") from None
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=comp)
        self._writer.start(profile="ros2", library=_library_name())
        meta = {"time_source": "simulated", "world_frame": self.world_frame, "ros_distro": "jazzy"}
        meta.update({str(k): str(v) for k, v in (metadata or {}).items()})
        self._writer.add_metadata("mobmanip_planner", meta)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}
        self._seq: dict[int, int] = {}
        self._names_cache: dict[tuple[str, ...], bytes] = {}
        self._frame_cache: dict[str | None, bytes] = {}
        self.message_count = 0
        self._closed = False
        # end the chunk and flush every flush_period_s of wall time (loss on SIGKILL)
        self.flush_period_s = flush_period_s
        self.flush_count = 0
        self._unflushed = 0
        self._next_flush = time.monotonic() + flush_period_s if flush_period_s else math.inf

    # -- context manager -------------------------------------------------------------
    def __enter__(self) -> "RunRecorder":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close()

    # -- low level ------------------------------------------------------------------
    def _channel(self, topic: str, typename: str, msgdef: str | None = None) -> int:
        entry = self._channels.get(topic)
        if entry is not None:
            if entry[1] != typename:
                raise ValueError(f"topic {topic!r} was recorded as {entry[1]}, not {typename}")
            return entry[0]
        if self._closed:
            raise ValueError(f"recorder for {str(self.path)!r} is closed")
        known = typename in self._ts.fielddefs
        schema_id = self._schemas.get(typename)
        if schema_id is None:
            if msgdef is None:
                if not known:
                    raise ValueError(f"message type {typename!r} is not in the ROS 2 Jazzy typestore; pass msgdef")
                msgdef, _ = self._ts.generate_msgdef(typename, ros_version=2)
            schema_id = self._writer.register_schema(name=typename, encoding="ros2msg", data=msgdef.encode())
            self._schemas[typename] = schema_id
        meta = {"offered_qos_profiles": LATCHED_QOS if topic in self._latched else DEFAULT_QOS}
        if known:
            meta["topic_type_hash"] = self._ts.hash_rihs01(typename)
        channel_id = self._writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=schema_id, metadata=meta
        )
        self._channels[topic] = (channel_id, typename)
        self._seq[channel_id] = 0
        return channel_id

    def _put(self, topic: str, typename: str, ns: int, data: bytes | bytearray | memoryview) -> None:
        cid = self._channel(topic, typename)
        seq = self._seq[cid]
        self._seq[cid] = seq + 1
        self._writer.add_message(channel_id=cid, log_time=ns, data=data, publish_time=ns, sequence=seq)
        self.message_count += 1
        self._unflushed += 1
        if time.monotonic() >= self._next_flush:
            self.flush()

    def flush_if_due(self) -> bool:
        """Flush when messages wait and the flush period has passed (for a timer of a live
        recorder, so that the last messages before a quiet spell reach the disk too)."""
        if self._unflushed and not self._closed and time.monotonic() >= self._next_flush:
            self.flush()
            return True
        return False

    def flush(self) -> None:
        """End the current chunk and hand everything written so far to the operating system
        (what is flushed survives a SIGKILL of the process)."""
        if self._closed:
            return
        self._writer.flush()
        self.flush_count += 1
        self._unflushed = 0
        if self.flush_period_s:
            self._next_flush = time.monotonic() + self.flush_period_s

    def write_raw(
        self, topic: str, typename: str, t_s: float, data: bytes | bytearray | memoryview, msgdef: str | None = None
    ) -> None:
        """Write an already CDR-serialised message (e.g. from an rclpy ``raw=True`` subscription).

        ``typename`` is the ROS 2 name (``sensor_msgs/msg/JointState``); a type outside the
        Jazzy typestore needs its ``ros2msg`` definition text in ``msgdef``.
        """
        ns = _to_ns(t_s)
        self._channel(topic, typename, msgdef)
        self._put(topic, typename, ns, data)

    def write_message(self, topic: str, typename: str, t_s: float, msg: object) -> None:
        """Write a ``rosbags`` message object of type ``typename`` (e.g. one from :func:`read_run`)."""
        ns = _to_ns(t_s)
        self._put(topic, typename, ns, self._ts.serialize_cdr(msg, typename))

    def _header(self, b: bytearray, ns: int, frame_id: str | None) -> None:
        # Header starts 4-aligned, so the encoded frame id does not depend on the offset.
        frame = self._frame_cache.get(frame_id)
        if frame is None:
            tmp = bytearray(_ENCAP)
            _str(tmp, self.world_frame if frame_id is None else str(frame_id))
            frame = self._frame_cache[frame_id] = bytes(tmp[4:])
        _pad(b, 4)
        _stamp(b, ns)
        b += frame

    # -- typed helpers --------------------------------------------------------------
    def joint_state(
        self,
        topic: str,
        t_s: float,
        names: Sequence[str],
        position: Sequence[float],
        velocity: Sequence[float] = (),
        effort: Sequence[float] = (),
        frame_id: str = "",
    ) -> None:
        """sensor_msgs/msg/JointState; empty ``velocity``/``effort`` stay empty as ROS allows."""
        ns = _to_ns(t_s)
        key = tuple(names)
        blob = self._names_cache.get(key)
        if blob is None:
            tmp = bytearray(_ENCAP)
            tmp += _U32.pack(len(key))
            for name in key:
                _str(tmp, str(name))
            blob = self._names_cache[key] = bytes(tmp[4:])
        n = len(key)
        pos, vel, eff = _f64(position), _f64(velocity), _f64(effort)
        for label, arr in (("position", pos), ("velocity", vel), ("effort", eff)):
            if arr.shape[0] not in (0, n):
                raise ValueError(f"JointState on {topic!r}: {label} has {arr.shape[0]} values for {n} names")
        b = bytearray(_ENCAP)
        self._header(b, ns, frame_id)
        _pad(b, 4)
        b += blob
        _f64_seq(b, pos)
        _f64_seq(b, vel)
        _f64_seq(b, eff)
        self._put(topic, "sensor_msgs/msg/JointState", ns, b)

    def float64_array(self, topic: str, t_s: float, values: Sequence[float]) -> None:
        """std_msgs/msg/Float64MultiArray with an empty layout, as JointGroupEffortController takes."""
        ns = _to_ns(t_s)
        b = bytearray(_ENCAP)
        b += _ZEROS  # layout: dim = [] (count 0), data_offset = 0
        _f64_seq(b, _f64(values))
        self._put(topic, "std_msgs/msg/Float64MultiArray", ns, b)

    def point(self, topic: str, t_s: float, xyz: Sequence[float], frame_id: str | None = None) -> None:
        """geometry_msgs/msg/PointStamped in ``frame_id`` (default: the world frame)."""
        ns = _to_ns(t_s)
        x, y, z = (float(v) for v in xyz)
        b = bytearray(_ENCAP)
        self._header(b, ns, frame_id)
        _pad(b, 8)
        b += _F64X3.pack(x, y, z)
        self._put(topic, "geometry_msgs/msg/PointStamped", ns, b)

    def markers(self, topic: str, t_s: float, markers: Iterable[MarkerSpec]) -> None:
        """visualization_msgs/msg/MarkerArray from :class:`MarkerSpec` items."""
        ns = _to_ns(t_s)
        markers = list(markers)
        b = bytearray(_ENCAP)
        b += _U32.pack(len(markers))
        for m in markers:
            self._marker(b, ns, m)
        self._put(topic, "visualization_msgs/msg/MarkerArray", ns, b)

    def _marker(self, b: bytearray, ns: int, m: MarkerSpec) -> None:
        mtype, action = _marker_type(m)
        self._header(b, ns, m.frame_id)
        _str(b, str(m.ns))
        _pad(b, 4)
        b += _I32X3.pack(int(m.id), mtype, action)
        _pad(b, 8)
        b += _F64X7.pack(*(float(v) for v in m.position), *(float(v) for v in m.orientation_xyzw))
        b += _F64X3.pack(*(float(v) for v in m.scale))
        b += _F32X4.pack(*(float(v) for v in m.color_rgba))
        lns = _to_ns(m.lifetime_s) if m.lifetime_s else 0
        _stamp(b, lns)
        b += b"\x01" if m.frame_locked else b"\x00"
        _pad(b, 4)
        b += _U32.pack(len(m.points))
        for p in m.points:
            _pad(b, 8)
            b += _F64X3.pack(float(p[0]), float(p[1]), float(p[2]))
        _pad(b, 4)
        b += _U32.pack(len(m.colors_rgba))
        for c in m.colors_rgba:
            b += _F32X4.pack(float(c[0]), float(c[1]), float(c[2]), float(c[3]))
        # texture_resource "", texture {header {stamp 0, frame_id ""}, format "", data []},
        # uv_coordinates []: all 4-byte aligned words from here on.
        _pad(b, 4)
        b += b"\x01\x00\x00\x00\x00\x00\x00\x00"  # texture_resource: length 1, NUL, pad
        b += _ZEROS  # texture.header.stamp
        b += b"\x01\x00\x00\x00\x00\x00\x00\x00"  # texture.header.frame_id
        b += b"\x01\x00\x00\x00\x00\x00\x00\x00"  # texture.format
        b += b"\x00\x00\x00\x00"  # texture.data count
        b += b"\x00\x00\x00\x00"  # uv_coordinates count
        _str(b, str(m.text))
        _str(b, "")  # mesh_resource
        _str(b, "")  # mesh_file.filename
        _pad(b, 4)
        b += b"\x00\x00\x00\x00"  # mesh_file.data count
        b += b"\x00"  # mesh_use_embedded_materials

    def status(
        self,
        topic: str,
        t_s: float,
        level: int | str,
        name: str,
        message: str,
        values: Mapping[str, Any] | None = None,
        hardware_id: str = "",
    ) -> None:
        """diagnostic_msgs/msg/DiagnosticStatus; ``level`` 0..3 or 'ok'/'warn'/'error'/'stale'."""
        ns = _to_ns(t_s)
        b = bytearray(_ENCAP)
        b.append(_status_level(level))
        _str_cached(b, str(name))
        _str_cached(b, str(message))
        _str_cached(b, str(hardware_id))
        values = values or {}
        _pad(b, 4)
        b += _U32.pack(len(values))
        for k, v in values.items():
            _str_cached(b, str(k))
            _str(b, str(v))
        self._put(topic, "diagnostic_msgs/msg/DiagnosticStatus", ns, b)

    def string(self, topic: str, t_s: float, text: str) -> None:
        """std_msgs/msg/String (e.g. the URDF on ``/robot_description``)."""
        ns = _to_ns(t_s)
        b = bytearray(_ENCAP)
        _str(b, str(text))
        self._put(topic, "std_msgs/msg/String", ns, b)

    def tf(self, topic: str, t_s: float,
           transforms: Iterable[tuple[str, str, Sequence[float], Sequence[float]]]) -> None:
        """tf2_msgs/msg/TFMessage: ``(parent, child, (x, y, z), (qx, qy, qz, qw))`` per transform,
        each stamped ``t_s`` (``parent`` None: the world frame)."""
        ns = _to_ns(t_s)
        transforms = list(transforms)
        b = bytearray(_ENCAP)
        b += _U32.pack(len(transforms))
        for parent, child, xyz, quat in transforms:
            self._header(b, ns, parent)
            _str(b, str(child))
            _pad(b, 8)
            b += _F64X3.pack(*(float(v) for v in xyz))
            b += _F64X4.pack(*(float(v) for v in quat))
        self._put(topic, "tf2_msgs/msg/TFMessage", ns, b)

    def close(self) -> None:
        """Write the summary and footer and close the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.finish()
        finally:
            self._file.close()

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def topics(self) -> dict[str, str]:
        """Topic -> message type of the channels written so far."""
        return {topic: typ for topic, (_, typ) in self._channels.items()}


def _library_name() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return f"mobmanip_planner/{version('mobmanip_planner')}"
    except PackageNotFoundError:
        return "mobmanip_planner"


def read_run(path: str | os.PathLike, topics: Iterable[str] | None = None) -> dict[str, list[tuple[float, object]]]:
    """Read a recorded run: ``{topic: [(t_s, msg), ...]}`` in log-time order.

    Messages are decoded with the definitions embedded in the file (``rosbags``
    ``AnyReader``), so fields are attributes named as in the ``.msg`` files
    (``msg.position``, ``msg.header.stamp.sec``); numeric arrays come back as numpy arrays.
    ``path`` is a bare ``.mcap`` file or a rosbag2 directory with ``metadata.yaml``.
    ``topics`` restricts the result to those topics. A file without its summary (a writer
    that crashed or was killed) is salvaged: see :func:`read_run_report`, which also says
    what was lost. An empty or non-MCAP file raises :class:`RecordingError`.
    """
    return read_run_report(path, topics)[0]


@dataclass
class McapScan:
    """What a stream scan of an MCAP file recovered (:func:`scan_mcap`)."""

    path: Path
    complete: bool                       # summary and footer present: nothing lost
    schemas: dict = field(default_factory=dict)      # id -> mcap Schema record
    channels: dict = field(default_factory=dict)     # id -> mcap Channel record
    messages: list = field(default_factory=list)     # mcap Message records, log-time order
    size_bytes: int = 0
    readable_bytes: int = 0              # bytes up to the end of the last complete record
    problem: str = ""                    # why the scan stopped early
    damaged_chunks: int = 0              # chunks that could not be decompressed (skipped)
    footer: bool = False                 # the file ends with its footer (the writer finished)

    @property
    def lost(self) -> str:
        """One line on what is missing ('' for a complete file)."""
        if self.complete:
            return ""
        span = ""
        if self.messages:
            span = f" up to t = {self.messages[-1].log_time / _NS_PER_S:.3f} s"
        damaged = f", {self.damaged_chunks} damaged chunk(s) skipped" if self.damaged_chunks else ""
        what = ("damaged recording" if self.footer else
                "incomplete recording (no summary: the writer did not finish; " + self.problem + ")")
        return (f"{self.path}: {what}; "
                f"recovered {len(self.messages)} messages{span}{damaged}, "
                f"{self.size_bytes - self.readable_bytes} trailing bytes unreadable")


def _check_magic(path: Path) -> int:
    """Size of the file; :class:`RecordingError` when it is empty or not MCAP."""
    try:
        size = path.stat().st_size
        with open(path, "rb") as f:
            head = f.read(len(_MAGIC))
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if size == 0:
        raise RecordingError(f"{path}: empty file, not an MCAP recording")
    if head != _MAGIC[:len(head)] or len(head) < len(_MAGIC):
        if head == _MAGIC[:len(head)]:
            raise RecordingError(f"{path}: only {size} bytes, nothing recorded")
        raise RecordingError(f"{path}: not an MCAP file (starts with {head[:8]!r})")
    return size


check_mcap_file = _check_magic
"""``check_mcap_file(path) -> size``: :class:`RecordingError` unless the file starts as an MCAP file."""


def scan_mcap(path: str | os.PathLike) -> McapScan:
    """Read every record an MCAP file still holds, in file order, with ``mcap``'s stream reader
    (no summary needed): a crashed or truncated file yields what precedes the damage."""
    from mcap.records import Channel, Chunk, Footer, Message, Schema
    from mcap.stream_reader import StreamReader, breakup_chunk

    path = Path(path)
    size = _check_magic(path)
    scan = McapScan(path=path, complete=False, size_bytes=size)

    def take(record) -> None:
        if isinstance(record, Message):
            scan.messages.append(record)
        elif isinstance(record, Schema):
            scan.schemas[record.id] = record
        elif isinstance(record, Channel):
            scan.channels[record.id] = record

    with open(path, "rb") as f:
        reader = StreamReader(f, emit_chunks=True, record_size_limit=size)
        try:
            for record in reader.records:
                if isinstance(record, Chunk):
                    try:             # a damaged chunk (bad compression, CRC) is skipped, not the rest
                        inner = breakup_chunk(record, validate_crc=True)
                    except Exception:  # noqa: BLE001
                        scan.damaged_chunks += 1
                        inner = ()
                    for item in inner:
                        take(item)
                elif isinstance(record, Footer):
                    scan.complete = scan.footer = True
                else:
                    take(record)
                scan.readable_bytes = f.tell()
        except Exception as exc:  # noqa: BLE001 - damage to the record stream ends the scan; what came before is kept
            scan.problem = f"stopped at byte {scan.readable_bytes}: {type(exc).__name__}"
    if scan.complete and not scan.damaged_chunks:
        scan.readable_bytes = size
    elif not scan.problem:
        scan.problem = f"{scan.damaged_chunks} damaged chunk(s) skipped" if scan.damaged_chunks else "no footer"
    scan.complete = scan.complete and not scan.damaged_chunks
    scan.messages.sort(key=lambda m: m.log_time)
    return scan


def read_run_report(path: str | os.PathLike, topics: Iterable[str] | None = None
                    ) -> tuple[dict[str, list[tuple[float, object]]], str]:
    """:func:`read_run` and one line on what was lost ('' when the file is complete)."""
    path = Path(path)
    wanted = None if topics is None else set(topics)
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            raise RecordingError(f"{path}: a directory without metadata.yaml is not a rosbag2 bag")
        return _read_any(path, wanted), ""
    _check_magic(path)
    try:
        return _read_any(path, wanted), ""
    except Exception:  # noqa: BLE001 - no summary or a damaged index: salvage with the stream reader
        pass
    scan = scan_mcap(path)
    out: dict[str, list[tuple[float, object]]] = {}
    channels = {cid: ch for cid, ch in scan.channels.items() if wanted is None or ch.topic in wanted}
    for ch in channels.values():
        out.setdefault(ch.topic, [])
    ts = typestore()
    skipped: dict[str, int] = {}
    for message in scan.messages:
        ch = channels.get(message.channel_id)
        if ch is None:
            continue
        schema = scan.schemas.get(ch.schema_id)
        typename = schema.name if schema is not None else ""
        try:
            msg = ts.deserialize_cdr(bytes(message.data), typename)
        except Exception:  # noqa: BLE001 - unknown type or damaged bytes
            skipped[ch.topic] = skipped.get(ch.topic, 0) + 1
            continue
        out[ch.topic].append((message.log_time / _NS_PER_S, msg))
    lost = scan.lost
    if skipped:
        lost += "; undecodable: " + ", ".join(f"{t} {n}" for t, n in sorted(skipped.items()))
    if not scan.messages and not scan.complete:
        raise RecordingError(f"{lost}: nothing to read")
    return out, lost


def _read_any(path: Path, wanted) -> dict[str, list[tuple[float, object]]]:
    from rosbags.highlevel import AnyReader

    out: dict[str, list[tuple[float, object]]] = {}
    with AnyReader([path], default_typestore=typestore()) as reader:
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for c in conns:
            out.setdefault(c.topic, [])
        if not conns:
            return out
        deserialize = reader.deserialize
        for conn, ns, raw in reader.messages(connections=conns):
            out[conn.topic].append((ns / _NS_PER_S, deserialize(raw, conn.msgtype)))
    return out
