"""``/obstacles`` beside the control loop: deserialise, apply, cull, cap, build; hand over atomically.

The planner node subscribes to ``/obstacles`` *raw* (serialized CDR bytes: taking a message
costs no Python objects) and queues the bytes here. A worker thread then, for each array in
order of arrival:

1. reads it with :func:`parse_marker_array`, a CDR reader of the fields an obstacle needs
   that yields the interpreter every 128 markers (rclpy's C deserialiser holds the interpreter
   for ~0.5 s for 10,000 markers, ``rosbags``' for stretches of 0.2 s: either would stop the
   control thread that long);
2. applies it to the current marker set (ADD/DELETE/DELETEALL by (ns, id), as RViz does);
3. reads the obstacles (``visual.markers.read_obstacle_markers``: SPHERE, CYLINDER, CUBE and
   profiled TRIANGLE_LIST markers; a marker the planner cannot use, e.g. a tilted CUBE or an
   ARROW, is skipped and reported by its (ns, id) in :attr:`ObstacleUpdate.skipped`, the rest
   of the array is kept; only bytes that cannot be read at all are ignored as a whole);
4. culls: an obstacle whose bounding sphere, enlarged by the safety zone, ends farther than
   ``range_m`` from the segment from the platform to the goal (or above ``max_z_m``) cannot
   matter to this task; of the rest the ``cap`` nearest are kept (the status reports how many;
   the law itself needs no cap: it selects the obstacles near the robot, ``core/obstacles/
   local_selection.py``, so a cap of thousands costs only the set's construction);
5. builds the obstacle set of the core and publishes the result (:class:`ObstacleUpdate`) in
   one reference, which the control thread swaps into the planner at its next period.

The worker re-culls the retained set when the goal changes (``retarget``).
"""

from __future__ import annotations

import gc
import struct
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np


@dataclass(frozen=True)
class ObstacleUpdate:
    """One processed ``/obstacles`` state: what the planner gets, and what the status reports."""

    specs: tuple  # kept obstacles (core ObstacleSpec), nearest first
    zone: float  # safety-zone radius, m
    obstacle_set: object  # core ObstacleSet of ``specs`` (None when empty)
    received: int  # obstacles in the marker set before culling
    culled: int  # dropped as out of range
    capped: int  # dropped by the cap
    error: str = ""  # why the latest array was ignored ('' when accepted)
    seconds: float = 0.0  # processing time of the latest array
    markers: int = 0  # markers in the latest array
    sequence: int = 0
    when: float = field(default_factory=time.monotonic)
    skipped: tuple = ()  # markers of the latest array that were skipped: (ns, id, reason)
    keys: tuple = ()  # (ns, id) of each of ``specs`` (the keys of a ``core.world.World``)


#: markers read between two explicit yields of the interpreter
YIELD_EVERY = 128
#: arrays above this size (about 1,000 markers) are processed with the cyclic collector paused
LARGE_ARRAY_BYTES = 200_000


def parse_marker_array(data: bytes) -> SimpleNamespace:
    """A serialized visualization_msgs/MarkerArray (CDR, either byte order) as plain objects.

    Each marker has ``header.frame_id``, ``ns``, ``id``, ``type``, ``action``,
    ``pose.position.{x,y,z}``, ``pose.orientation.{x,y,z,w}``, ``scale`` (x, y, z) and
    ``text``; the other fields (colour, lifetime, points, colours, texture, uv coordinates,
    mesh) are skipped. Raises ValueError for a truncated or inconsistent buffer.
    """
    data = bytes(data)
    if len(data) < 8 or data[0] != 0 or data[1] not in (0, 1):
        raise ValueError("not a CDR-encoded message")
    e = "<" if data[1] == 1 else ">"
    u32, i32x3, f64x7, f64x3 = (
        struct.Struct(e + "I"),
        struct.Struct(e + "3i"),
        struct.Struct(e + "7d"),
        struct.Struct(e + "3d"),
    )
    body = data[4:]
    size = len(body)
    pos = 0

    def need(n: int) -> None:
        if pos + n > size:
            raise ValueError(f"truncated MarkerArray ({size} bytes)")

    def count(item_size: int, align_items: int = 4) -> int:
        nonlocal pos
        pos += (-pos) % 4
        need(4)
        n = u32.unpack_from(body, pos)[0]
        pos += 4
        if n:
            pos += (-pos) % align_items
            need(n * item_size)
        return n

    def string() -> str:
        nonlocal pos
        n = count(1)
        text = body[pos : pos + max(n - 1, 0)].decode("utf-8", "replace")
        pos += n
        return text

    def skip(item_size: int, align_items: int = 4) -> None:
        nonlocal pos
        n = count(item_size, align_items)  # (pos += count(...) would add to the old pos)
        pos += n * item_size

    markers = []
    total = count(1)
    if total * 120 > size:  # a marker takes at least 120 bytes
        raise ValueError(f"MarkerArray claims {total} markers in {size} bytes")
    for k in range(total):
        if k % YIELD_EVERY == YIELD_EVERY - 1:
            time.sleep(0)  # let the control thread run
        pos += (-pos) % 4
        pos += 8  # header.stamp
        frame_id = string()
        ns = string()
        pos += (-pos) % 4
        need(12)
        mid, mtype, action = i32x3.unpack_from(body, pos)
        pos += 12
        pos += (-pos) % 8
        need(80)
        px, py, pz, ox, oy, oz, ow = f64x7.unpack_from(body, pos)
        sx, sy, sz = f64x3.unpack_from(body, pos + 56)
        pos += 80 + 16 + 8 + 1  # pose, scale; color; lifetime; frame_locked
        skip(24, 8)  # points
        skip(16)  # colors
        string()  # texture_resource
        pos += (-pos) % 4
        pos += 8  # texture.header.stamp
        string()  # texture.header.frame_id
        string()  # texture.format
        skip(1)  # texture.data
        skip(8)  # uv_coordinates
        text = string()
        string()  # mesh_resource
        string()  # mesh_file.filename
        skip(1)  # mesh_file.data
        need(1)
        pos += 1  # mesh_use_embedded_materials
        markers.append(
            SimpleNamespace(
                header=SimpleNamespace(frame_id=frame_id),
                ns=ns,
                id=mid,
                type=mtype,
                action=action,
                pose=SimpleNamespace(
                    position=(px, py, pz), orientation=SimpleNamespace(x=ox, y=oy, z=oz, w=ow)
                ),
                scale=(sx, sy, sz),
                text=text,
            )
        )
    return SimpleNamespace(markers=markers)


def _bounding_radius(spec) -> float:
    """Radius of a sphere about :func:`_centre` that encloses the obstacle (the shape's own)."""
    return float(spec.shape.bounding_radius_m)


def _centre(spec) -> np.ndarray:
    return np.asarray(spec.shape.reference_point, dtype=float)


def cull(specs, zone: float, start_xy, goal, range_m: float, max_z_m: float, cap: int):
    """(kept specs nearest first, culled count, capped count); see the module docstring."""
    specs = list(specs)
    index, culled, capped = cull_index(specs, zone, start_xy, goal, range_m, max_z_m, cap)
    return tuple(specs[i] for i in index), culled, capped


def cull_index(specs, zone: float, start_xy, goal, range_m: float, max_z_m: float, cap: int):
    """:func:`cull` as (indices of the kept specs nearest first, culled count, capped count)."""
    specs = list(specs)
    if not specs:
        return (), 0, 0
    centres = np.array([_centre(s) for s in specs])
    radii = np.array([_bounding_radius(s) for s in specs]) + zone
    a = np.asarray(start_xy, dtype=float)[:2]
    b = a if goal is None else np.asarray(goal, dtype=float)[:2]
    ab = b - a
    denom = float(ab @ ab)
    p = centres[:, :2]
    s = np.clip(((p - a) @ ab) / denom, 0.0, 1.0) if denom > 1e-12 else np.zeros(len(specs))
    distance = np.linalg.norm(p - (a + s[:, None] * ab), axis=1) - radii
    bottom = centres[:, 2] - radii
    keep = (distance <= range_m) & (bottom <= max_z_m)
    index = np.flatnonzero(keep)
    culled = len(specs) - index.size
    index = index[np.argsort(distance[index], kind="stable")]
    capped = max(index.size - cap, 0)
    return tuple(int(i) for i in index[:cap]), culled, capped


class ObstacleIntake:
    """The worker of the module docstring. ``submit(data)`` from the subscription callback;
    ``latest`` (an :class:`ObstacleUpdate` or None) read by the control thread."""

    def __init__(
        self,
        build_set,
        zone_default: float,
        world_frame: str,
        range_m: float,
        max_z_m: float,
        cap: int,
        where,
        logger,
        initial_markers=None,
        max_queue: int = 64,
        on_start=None,
    ):
        self._build_set = build_set  # (specs, zone) -> ObstacleSet
        self._zone_default = zone_default
        self._world_frame = world_frame
        self._range_m, self._max_z_m, self._cap = range_m, max_z_m, cap
        self._where = where  # () -> (platform xy, goal or None)
        self._log = logger
        self._on_start = on_start  # called first in the worker thread (e.g. its scheduling)
        self._queue: deque = deque(maxlen=max_queue)
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._markers = dict(initial_markers or {})
        self._all = ()
        self._keys = ()
        self._zone = zone_default
        self._sequence = 0
        self.latest: ObstacleUpdate | None = None
        self.dropped = 0
        if initial_markers:
            self._process_markers(self._markers, 0, 0.0)
        self._thread = threading.Thread(target=self._run, name="obstacle-intake", daemon=True)
        self._thread.start()

    def submit(self, data: bytes) -> None:
        if len(self._queue) == self._queue.maxlen:
            self.dropped += 1  # the oldest array is lost; the status says so
        self._queue.append(("array", data))
        self._wake.set()

    def retarget(self) -> None:
        """The goal changed: cull the retained set again."""
        self._queue.append(("retarget", None))
        self._wake.set()

    def close(self) -> None:
        self._stop.set()
        self._wake.set()
        self._thread.join(timeout=0.5)

    def _run(self) -> None:
        if self._on_start is not None:
            self._on_start()
        while not self._stop.is_set():
            self._wake.wait(0.5)
            self._wake.clear()
            while self._queue and not self._stop.is_set():
                kind, data = self._queue.popleft()
                try:
                    if kind == "array":
                        self._process_array(data)
                    else:
                        latest = self.latest
                        error, skipped = (latest.error, latest.skipped) if latest else ("", ())
                        self._publish(self._all, self._zone, error, 0, 0.0, skipped)
                except Exception as exc:  # noqa: BLE001 - the worker must survive anything
                    self._log.error(f"/obstacles processing failed: {exc!r}")

    def _process_array(self, data: bytes) -> None:
        # A large array makes tens of thousands of objects; a full collection of the cyclic
        # garbage collector over them holds the interpreter ~80 ms (measured), so it is paused
        # while they are made and they are then moved out of its reach (gc.freeze: objects
        # without cycles are still freed by reference counting).
        large = len(data) > LARGE_ARRAY_BYTES
        paused = large and gc.isenabled()
        if paused:
            gc.disable()
        try:
            self._process_bytes(data)
        finally:
            if large:
                gc.freeze()
            if paused:
                gc.enable()

    def _process_bytes(self, data: bytes) -> None:
        from ..visual.markers import apply_marker_array

        start = time.monotonic()
        skipped: list = []
        try:
            msg = parse_marker_array(data)
            markers = apply_marker_array(self._markers, msg, skipped)
        except Exception as exc:  # noqa: BLE001 - bytes that cannot be read: keep the previous set
            self._reject(f"/obstacles update ignored, previous set of {len(self._all)} kept: {exc}", start)
            return
        self._process_markers(markers, len(msg.markers), start, skipped)

    def _process_markers(self, markers, count: int, start: float, skipped=()) -> None:
        from ..visual.markers import read_obstacle_markers

        try:
            result = read_obstacle_markers(markers, world_frame=self._world_frame)
        except Exception as exc:  # noqa: BLE001 - a failure of the reading itself: keep the previous set
            self._reject(f"/obstacles update ignored, previous set of {len(self._all)} kept: {exc}", start)
            return
        skipped = tuple(skipped) + result.skipped
        if skipped:
            self._log.warn(skipped_text(skipped))
        self._markers = markers
        self._all = tuple(result.specs)
        self._keys = tuple(result.keys)
        self._zone = self._zone_default if result.safety_zone_m is None else result.safety_zone_m
        self._publish(self._all, self._zone, "", count, start, skipped)

    def _reject(self, error: str, start: float) -> None:
        self._log.warn(error)
        previous = self.latest
        if previous is None:
            self._publish((), self._zone, error, 0, start)
            return
        self._sequence += 1
        self.latest = ObstacleUpdate(
            previous.specs,
            previous.zone,
            previous.obstacle_set,
            previous.received,
            previous.culled,
            previous.capped,
            error,
            time.monotonic() - start,
            previous.markers,
            self._sequence,
        )

    def _publish(self, specs, zone: float, error: str, count: int, start: float, skipped=()) -> None:
        start_xy, goal = self._where()
        index, culled, capped = cull_index(
            specs, zone, start_xy, goal, self._range_m, self._max_z_m, self._cap
        )
        kept = tuple(specs[i] for i in index)
        keys = tuple(self._keys[i] for i in index) if len(self._keys) == len(specs) else ()
        obstacle_set = self._build_set(kept, zone) if kept else None
        self._sequence += 1
        self.latest = ObstacleUpdate(
            kept,
            zone,
            obstacle_set,
            len(specs),
            culled,
            capped,
            error,
            time.monotonic() - start if start else 0.0,
            count,
            self._sequence,
            skipped=tuple(skipped),
            keys=keys,
        )


def skipped_text(skipped, limit: int = 5) -> str:
    """One line naming the skipped markers (ns/id) and why, the first ``limit`` of them."""
    shown = "; ".join(reason for _, _, reason in skipped[:limit])
    more = f" (and {len(skipped) - limit} more)" if len(skipped) > limit else ""
    return f"/obstacles: {len(skipped)} marker(s) skipped, the rest kept: {shown}{more}"
