"""``/obstacles`` beside the control loop: deserialise, apply, cull, cap, build; hand over atomically.

The planner node subscribes to ``/obstacles`` *raw* (serialized CDR bytes: taking a message
costs no Python objects) and queues the bytes here. A worker thread then, for each array in
order of arrival:

1. deserialises it with ``rosbags`` (pure Python, so the control thread gets the interpreter
   every few milliseconds; rclpy's C deserialiser holds it for ~0.5 s for 10,000 markers);
2. applies it to the current marker set (ADD/DELETE/DELETEALL by (ns, id), as RViz does);
3. reads the obstacles (``visual.markers.obstacles_from_markers``: a malformed array is
   ignored as a whole and reported);
4. culls: an obstacle whose bounding sphere, enlarged by the safety zone, ends farther than
   ``range_m`` from the segment from the platform to the goal (or above ``max_z_m``) cannot
   matter to this task; of the rest the ``cap`` nearest are kept (the status reports how many);
5. builds the obstacle set of the core and publishes the result (:class:`ObstacleUpdate`) in
   one reference, which the control thread swaps into the planner at its next period.

The worker re-culls the retained set when the goal changes (``retarget``).
"""
from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class ObstacleUpdate:
    """One processed ``/obstacles`` state: what the planner gets, and what the status reports."""

    specs: tuple                    # kept obstacles (core ObstacleSpec), nearest first
    zone: float                     # safety-zone radius, m
    obstacle_set: object            # core ObstacleSet of ``specs`` (None when empty)
    received: int                   # obstacles in the marker set before culling
    culled: int                     # dropped as out of range
    capped: int                     # dropped by the cap
    error: str = ""                 # why the latest array was ignored ('' when accepted)
    seconds: float = 0.0            # processing time of the latest array
    markers: int = 0                # markers in the latest array
    sequence: int = 0
    when: float = field(default_factory=time.monotonic)


def _bounding_radius(spec) -> float:
    if spec.type == "sphere":
        return float(spec.radius)
    if spec.type == "cylinder":
        return float(np.hypot(spec.radius, 0.5 * spec.height))
    profile = np.asarray(spec.profile, dtype=float)
    return float(np.hypot(profile[:, 1].max(), profile[:, 0].max() - profile[:, 0].min()))


def _centre(spec) -> np.ndarray:
    c = np.asarray(spec.center, dtype=float)
    if spec.type == "revolution":
        profile = np.asarray(spec.profile, dtype=float)
        c = c + [0.0, 0.0, 0.5 * (profile[0, 0] + profile[-1, 0])]
    return c


def cull(specs, zone: float, start_xy, goal, range_m: float, max_z_m: float, cap: int):
    """(kept specs nearest first, culled count, capped count); see the module docstring."""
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
    return tuple(specs[i] for i in index[:cap]), culled, capped


class ObstacleIntake:
    """The worker of the module docstring. ``submit(data)`` from the subscription callback;
    ``latest`` (an :class:`ObstacleUpdate` or None) read by the control thread."""

    def __init__(self, build_set, zone_default: float, world_frame: str, range_m: float, max_z_m: float,
                 cap: int, where, logger, initial_markers=None, max_queue: int = 64):
        from ..recording.mcap_io import typestore

        self._typestore = typestore()
        self._build_set = build_set          # (specs, zone) -> ObstacleSet
        self._zone_default = zone_default
        self._world_frame = world_frame
        self._range_m, self._max_z_m, self._cap = range_m, max_z_m, cap
        self._where = where                  # () -> (platform xy, goal or None)
        self._log = logger
        self._queue: deque = deque(maxlen=max_queue)
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._markers = dict(initial_markers or {})
        self._all = ()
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
            self.dropped += 1                # the oldest array is lost; the status says so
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
        while not self._stop.is_set():
            self._wake.wait(0.5)
            self._wake.clear()
            while self._queue and not self._stop.is_set():
                kind, data = self._queue.popleft()
                try:
                    if kind == "array":
                        self._process_array(data)
                    else:
                        self._publish(self._all, self._zone, self.latest.error if self.latest else "", 0, 0.0)
                except Exception as exc:  # noqa: BLE001 - the worker must survive anything
                    self._log.error(f"/obstacles processing failed: {exc!r}")

    def _process_array(self, data: bytes) -> None:
        from ..visual.markers import apply_marker_array

        start = time.monotonic()
        try:
            msg = self._typestore.deserialize_cdr(bytes(data), "visualization_msgs/msg/MarkerArray")
            markers = apply_marker_array(self._markers, msg)
        except Exception as exc:  # noqa: BLE001 - malformed bytes or unknown action: keep the previous set
            self._reject(f"/obstacles update ignored, previous set of {len(self._all)} kept: {exc}", start)
            return
        self._process_markers(markers, len(msg.markers), start)

    def _process_markers(self, markers, count: int, start: float) -> None:
        from ..visual.markers import obstacles_from_markers

        try:
            specs, zone = obstacles_from_markers(markers, world_frame=self._world_frame)
        except Exception as exc:  # noqa: BLE001 - any malformed marker: the whole array is ignored
            self._reject(f"/obstacles update ignored, previous set of {len(self._all)} kept: {exc}", start)
            return
        self._markers = markers
        self._all = tuple(specs)
        self._zone = self._zone_default if zone is None else zone
        self._publish(self._all, self._zone, "", count, start)

    def _reject(self, error: str, start: float) -> None:
        self._log.warn(error)
        previous = self.latest
        if previous is None:
            self._publish((), self._zone, error, 0, start)
            return
        self._sequence += 1
        self.latest = ObstacleUpdate(previous.specs, previous.zone, previous.obstacle_set, previous.received,
                                     previous.culled, previous.capped, error, time.monotonic() - start,
                                     previous.markers, self._sequence)

    def _publish(self, specs, zone: float, error: str, count: int, start: float) -> None:
        start_xy, goal = self._where()
        kept, culled, capped = cull(specs, zone, start_xy, goal, self._range_m, self._max_z_m, self._cap)
        obstacle_set = self._build_set(kept, zone) if kept else None
        self._sequence += 1
        self.latest = ObstacleUpdate(kept, zone, obstacle_set, len(specs), culled, capped, error,
                                     time.monotonic() - start if start else 0.0, count, self._sequence)
