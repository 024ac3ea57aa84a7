"""Obstacles tracked by key across updates: what really changed, and how fast each one moves.

Perception republishes its obstacles at 10-30 Hz, in any order, with a little jitter; ``ros2 topic
pub`` republishes the same goal and set every second. Only real changes may restart a search
(issue 17, item 4): :meth:`ObstacleTracks.update` compares each obstacle with the one of the same
key (a marker's ``(ns, id)``, a scenario obstacle's ``id``), not by position in a list, and counts
it as moved only when its reference point has left the pose last *reported* by more than
``position_tolerance_m`` (a slow drift adds up and is reported once it is that far), or its size
changed by more than ``size_tolerance_m``.

A marker has no velocity field, so each track estimates one from successive poses: the finite
difference over the update interval, low-pass filtered with weight ``velocity_weight`` (a
constant-velocity model; the estimate is reset when an obstacle is re-added or jumps).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Hashable, Mapping

import numpy as np

#: a jump above this speed (m/s) is a teleport (a re-used key), not a motion: the estimate restarts
MAX_TRACKED_SPEED_M_S = 5.0


def _size_values(shape) -> np.ndarray:
    """The shape's numeric parameters other than its position (radius, height, size, yaw, profile)."""
    values = []
    for f in dataclasses.fields(shape):
        if f.name == "center":
            continue
        values.extend(np.asarray(getattr(shape, f.name), dtype=float).ravel().tolist())
    return np.array(values)


@dataclass
class Track:
    """One obstacle's latest shape, its last reported position and its velocity estimate."""

    shape: object
    reported: np.ndarray  # reference point when it was last reported as changed
    position: np.ndarray  # latest reference point
    seen_s: float
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def predicted_position(self, t_s: float) -> np.ndarray:
        """Constant-velocity prediction of the reference point at ``t_s``."""
        return self.position + self.velocity * (t_s - self.seen_s)


@dataclass(frozen=True)
class Change:
    """Keys added, removed and moved (or resized) by an update; ``changed`` when any."""

    added: tuple = ()
    removed: tuple = ()
    moved: tuple = ()

    @property
    def changed(self) -> bool:
        return bool(self.added or self.removed or self.moved)


class ObstacleTracks:
    """Tracks keyed obstacles; see the module docstring."""

    def __init__(
        self, position_tolerance_m: float = 0.02, size_tolerance_m: float = 0.01, velocity_weight: float = 0.5
    ):
        if not (position_tolerance_m >= 0 and size_tolerance_m >= 0 and 0 < velocity_weight <= 1):
            raise ValueError("tolerances must be >= 0 and velocity_weight in (0, 1]")
        self.position_tolerance_m = float(position_tolerance_m)
        self.size_tolerance_m = float(size_tolerance_m)
        self.velocity_weight = float(velocity_weight)
        self.tracks: dict[Hashable, Track] = {}

    def update(self, obstacles: Mapping[Hashable, object], t_s: float) -> Change:
        """Take the full current set ``{key: shape}`` at time ``t_s``; returns what changed."""
        added, moved = [], []
        removed = tuple(sorted((k for k in self.tracks if k not in obstacles), key=repr))
        for key in removed:
            del self.tracks[key]
        for key in sorted(obstacles, key=repr):
            shape = obstacles[key]
            position = np.asarray(shape.reference_point, dtype=float)
            track = self.tracks.get(key)
            if track is None or type(track.shape) is not type(shape):
                self.tracks[key] = Track(shape, position.copy(), position.copy(), float(t_s))
                added.append(key)
                continue
            self._estimate_velocity(track, position, float(t_s))
            old_size, new_size = _size_values(track.shape), _size_values(shape)
            resized = old_size.shape != new_size.shape or bool(
                np.any(np.abs(old_size - new_size) > self.size_tolerance_m)
            )
            track.shape = shape
            if resized or np.linalg.norm(position - track.reported) > self.position_tolerance_m:
                track.reported = position.copy()
                moved.append(key)
        return Change(tuple(added), removed, tuple(moved))

    def _estimate_velocity(self, track: Track, position: np.ndarray, t_s: float) -> None:
        dt = t_s - track.seen_s
        if dt > 1e-6:
            sample = (position - track.position) / dt
            if np.linalg.norm(sample) > MAX_TRACKED_SPEED_M_S:
                track.velocity = np.zeros(3)
            else:
                track.velocity = track.velocity + self.velocity_weight * (sample - track.velocity)
        track.position, track.seen_s = position, t_s

    def speed_of(self, key) -> float:
        """The estimated speed of ``key`` (m/s; nan when unknown)."""
        track = self.tracks.get(key)
        return float(np.linalg.norm(track.velocity)) if track is not None else math.nan
