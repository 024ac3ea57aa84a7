"""Record runs to a single rosbag2-layout MCAP file, without ROS (read back: ``mcap_reading``).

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
before is recovered by :func:`read_run` / :func:`scan_mcap` (``mcap_reading``), which read a file
without its summary (a run that never finished) with ``mcap``'s stream reader and say what was lost.

This module is the writer (:class:`RunRecorder`); the CDR encoders are in ``cdr``, the markers in
``marker_spec``, the reader in ``mcap_reading`` (their names are importable from here too).
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from .cdr import (
    ENCAP,
    F32X4,
    F64X3,
    F64X4,
    F64X7,
    I32X3,
    U32,
    ZEROS,
    as_f64,
    pad,
    put_f64_seq,
    put_stamp,
    put_str,
    put_str_cached,
    to_ns,
    typestore,
)
from .marker_spec import MARKER_TYPES, MarkerSpec, marker_type

# the reader's names, importable from here as before (the ROS nodes import them so)
from .mcap_reading import McapScan, RecordingError, check_mcap_file, read_run, read_run_report, scan_mcap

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

_STATUS_LEVELS: dict[str, int] = {"ok": 0, "warn": 1, "error": 2, "stale": 3}


def _status_level(level: int | str) -> int:
    if isinstance(level, str):
        try:
            return _STATUS_LEVELS[level.lower()]
        except KeyError:
            raise ValueError(
                f"status level {level!r}: expected 0..3 or one of {sorted(_STATUS_LEVELS)}"
            ) from None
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
                    raise ValueError(
                        f"message type {typename!r} is not in the ROS 2 Jazzy typestore; pass msgdef"
                    )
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
        self,
        topic: str,
        typename: str,
        t_s: float,
        data: bytes | bytearray | memoryview,
        msgdef: str | None = None,
    ) -> None:
        """Write an already CDR-serialised message (e.g. from an rclpy ``raw=True`` subscription).

        ``typename`` is the ROS 2 name (``sensor_msgs/msg/JointState``); a type outside the
        Jazzy typestore needs its ``ros2msg`` definition text in ``msgdef``.
        """
        ns = to_ns(t_s)
        self._channel(topic, typename, msgdef)
        self._put(topic, typename, ns, data)

    def write_message(self, topic: str, typename: str, t_s: float, msg: object) -> None:
        """Write a ``rosbags`` message object of type ``typename`` (e.g. one from :func:`read_run`)."""
        ns = to_ns(t_s)
        self._put(topic, typename, ns, self._ts.serialize_cdr(msg, typename))

    def _header(self, b: bytearray, ns: int, frame_id: str | None) -> None:
        # Header starts 4-aligned, so the encoded frame id does not depend on the offset.
        frame = self._frame_cache.get(frame_id)
        if frame is None:
            tmp = bytearray(ENCAP)
            put_str(tmp, self.world_frame if frame_id is None else str(frame_id))
            frame = self._frame_cache[frame_id] = bytes(tmp[4:])
        pad(b, 4)
        put_stamp(b, ns)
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
        ns = to_ns(t_s)
        key = tuple(names)
        blob = self._names_cache.get(key)
        if blob is None:
            tmp = bytearray(ENCAP)
            tmp += U32.pack(len(key))
            for name in key:
                put_str(tmp, str(name))
            blob = self._names_cache[key] = bytes(tmp[4:])
        n = len(key)
        pos, vel, eff = as_f64(position), as_f64(velocity), as_f64(effort)
        for label, arr in (("position", pos), ("velocity", vel), ("effort", eff)):
            if arr.shape[0] not in (0, n):
                raise ValueError(f"JointState on {topic!r}: {label} has {arr.shape[0]} values for {n} names")
        b = bytearray(ENCAP)
        self._header(b, ns, frame_id)
        pad(b, 4)
        b += blob
        put_f64_seq(b, pos)
        put_f64_seq(b, vel)
        put_f64_seq(b, eff)
        self._put(topic, "sensor_msgs/msg/JointState", ns, b)

    def float64_array(self, topic: str, t_s: float, values: Sequence[float]) -> None:
        """std_msgs/msg/Float64MultiArray with an empty layout, as JointGroupEffortController takes."""
        ns = to_ns(t_s)
        b = bytearray(ENCAP)
        b += ZEROS  # layout: dim = [] (count 0), data_offset = 0
        put_f64_seq(b, as_f64(values))
        self._put(topic, "std_msgs/msg/Float64MultiArray", ns, b)

    def point(self, topic: str, t_s: float, xyz: Sequence[float], frame_id: str | None = None) -> None:
        """geometry_msgs/msg/PointStamped in ``frame_id`` (default: the world frame)."""
        ns = to_ns(t_s)
        x, y, z = (float(v) for v in xyz)
        b = bytearray(ENCAP)
        self._header(b, ns, frame_id)
        pad(b, 8)
        b += F64X3.pack(x, y, z)
        self._put(topic, "geometry_msgs/msg/PointStamped", ns, b)

    def markers(self, topic: str, t_s: float, markers: Iterable[MarkerSpec]) -> None:
        """visualization_msgs/msg/MarkerArray from :class:`MarkerSpec` items."""
        ns = to_ns(t_s)
        markers = list(markers)
        b = bytearray(ENCAP)
        b += U32.pack(len(markers))
        for m in markers:
            self._marker(b, ns, m)
        self._put(topic, "visualization_msgs/msg/MarkerArray", ns, b)

    def _marker(self, b: bytearray, ns: int, m: MarkerSpec) -> None:
        mtype, action = marker_type(m)
        self._header(b, ns, m.frame_id)
        put_str(b, str(m.ns))
        pad(b, 4)
        b += I32X3.pack(int(m.id), mtype, action)
        pad(b, 8)
        b += F64X7.pack(*(float(v) for v in m.position), *(float(v) for v in m.orientation_xyzw))
        b += F64X3.pack(*(float(v) for v in m.scale))
        b += F32X4.pack(*(float(v) for v in m.color_rgba))
        lns = to_ns(m.lifetime_s) if m.lifetime_s else 0
        put_stamp(b, lns)
        b += b"\x01" if m.frame_locked else b"\x00"
        pad(b, 4)
        b += U32.pack(len(m.points))
        for p in m.points:
            pad(b, 8)
            b += F64X3.pack(float(p[0]), float(p[1]), float(p[2]))
        pad(b, 4)
        b += U32.pack(len(m.colors_rgba))
        for c in m.colors_rgba:
            b += F32X4.pack(float(c[0]), float(c[1]), float(c[2]), float(c[3]))
        # texture_resource "", texture {header {stamp 0, frame_id ""}, format "", data []},
        # uv_coordinates []: all 4-byte aligned words from here on.
        pad(b, 4)
        b += b"\x01\x00\x00\x00\x00\x00\x00\x00"  # texture_resource: length 1, NUL, pad
        b += ZEROS  # texture.header.stamp
        b += b"\x01\x00\x00\x00\x00\x00\x00\x00"  # texture.header.frame_id
        b += b"\x01\x00\x00\x00\x00\x00\x00\x00"  # texture.format
        b += b"\x00\x00\x00\x00"  # texture.data count
        b += b"\x00\x00\x00\x00"  # uv_coordinates count
        put_str(b, str(m.text))
        put_str(b, "")  # mesh_resource
        put_str(b, "")  # mesh_file.filename
        pad(b, 4)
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
        ns = to_ns(t_s)
        b = bytearray(ENCAP)
        b.append(_status_level(level))
        put_str_cached(b, str(name))
        put_str_cached(b, str(message))
        put_str_cached(b, str(hardware_id))
        values = values or {}
        pad(b, 4)
        b += U32.pack(len(values))
        for k, v in values.items():
            put_str_cached(b, str(k))
            put_str(b, str(v))
        self._put(topic, "diagnostic_msgs/msg/DiagnosticStatus", ns, b)

    def string(self, topic: str, t_s: float, text: str) -> None:
        """std_msgs/msg/String (e.g. the URDF on ``/robot_description``)."""
        ns = to_ns(t_s)
        b = bytearray(ENCAP)
        put_str(b, str(text))
        self._put(topic, "std_msgs/msg/String", ns, b)

    def tf(
        self, topic: str, t_s: float, transforms: Iterable[tuple[str, str, Sequence[float], Sequence[float]]]
    ) -> None:
        """tf2_msgs/msg/TFMessage: ``(parent, child, (x, y, z), (qx, qy, qz, qw))`` per transform,
        each stamped ``t_s`` (``parent`` None: the world frame)."""
        ns = to_ns(t_s)
        transforms = list(transforms)
        b = bytearray(ENCAP)
        b += U32.pack(len(transforms))
        for parent, child, xyz, quat in transforms:
            self._header(b, ns, parent)
            put_str(b, str(child))
            pad(b, 8)
            b += F64X3.pack(*(float(v) for v in xyz))
            b += F64X4.pack(*(float(v) for v in quat))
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
