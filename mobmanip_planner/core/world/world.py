"""One world model: the obstacles, built once per update, and the view each consumer needs.

Followed as data, a scenario's obstacles used to take many forms on their way to the kernel
(issue 18, item 4). A :class:`World` owns them: each :class:`WorldObstacle` is a shape
(``core/obstacles``: Sphere, Cylinder, Box, RevolutionSolid), its key (a scenario obstacle's
``id`` or ``obstacles[i]``, a marker's ``(ns, id)``), its safety-zone radius, and its velocity
and the time it was seen (moving obstacles; zero and the build time for a static scene). A
world is immutable; an update builds a new one (:meth:`World.changed`). Views, each computed
once per world on first use:

* :attr:`World.obstacle_set`: the :class:`~..obstacles.obstacle_set.ObstacleSet` of the law
  (clearances (20), penalty (22), perturbation (21)) and with it the compiled kernel's table
  (``ObstacleSet.kernel_table``), in the order of :attr:`World.keys`;
* :meth:`World.for_goal`: that set with the zones shrunk about a goal (the near-goal rule);
* :meth:`World.floor_footprints` / :meth:`World.floor_rectangles`: what the route search
  avoids on the floor (discs, oriented rectangles), and :meth:`World.keys_near_segment` (a
  k-d tree) to take only those near the way from start to goal;
* :meth:`World.marker_geometries`: what the markers draw (``visual/markers.py``);
* the feasibility checks take :attr:`World.obstacle_set` (``planning/feasibility.py``).

Built by ``io/scenario.py`` (:meth:`Scenario.world <..io.scenario.Scenario.world>`) and from
markers with their keys (``visual.markers.read_obstacle_markers``: ``keys``).
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from dataclasses import dataclass
from functools import cached_property
from typing import Hashable, Iterable, Sequence

import numpy as np

from ..obstacles.obstacle_set import ObstacleSet
from ..obstacles.penalty import PenaltyFn, cubic_penalty
from ..obstacles.solid import FloorFootprint, FloorRectangle, MarkerGeometry, Solid

__all__ = ["World", "WorldObstacle"]


@dataclass(frozen=True)
class WorldObstacle:
    """One obstacle of the world: its key, shape, zone radius (m), velocity (m/s) and when it
    was seen (s)."""

    key: Hashable
    shape: Solid
    safety_zone_m: float
    velocity_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seen_s: float = 0.0

    def at(self, t_s: float) -> "WorldObstacle":
        """The obstacle moved at its velocity to time ``t_s`` (constant-velocity prediction)."""
        if not any(self.velocity_m_s) or t_s == self.seen_s:
            return self
        shift = np.asarray(self.velocity_m_s, dtype=float) * (t_s - self.seen_s)
        name = "base" if hasattr(self.shape, "base") else "center"
        position = tuple(float(v) for v in np.asarray(getattr(self.shape, name)) + shift)
        return dataclasses.replace(
            self, shape=dataclasses.replace(self.shape, **{name: position}), seen_s=t_s
        )


class World:
    """The obstacles of one update and their derived views (module docstring).

    ``delta_m``, ``rho`` and ``penalty`` are those of the law's :class:`ObstacleSet`;
    ``stamp_s`` is the time of the update, ``frame_id`` the world frame.
    """

    def __init__(
        self,
        obstacles: Iterable[WorldObstacle] = (),
        delta_m: float = 0.005,
        rho: float = 1.0,
        penalty: PenaltyFn = cubic_penalty,
        frame_id: str = "world",
        stamp_s: float = 0.0,
    ):
        self.obstacles: tuple[WorldObstacle, ...] = tuple(obstacles)
        keys = [o.key for o in self.obstacles]
        twice = next((key for key, count in Counter(keys).items() if count > 1), None)
        if twice is not None:
            raise ValueError(f"obstacle keys must be unique, got {twice!r} twice")
        self.delta_m, self.rho, self.penalty = float(delta_m), float(rho), penalty
        self.frame_id, self.stamp_s = frame_id, float(stamp_s)
        self._index = {key: j for j, key in enumerate(keys)}

    @classmethod
    def of_shapes(
        cls,
        shapes: Sequence[Solid],
        safety_zone_m: float | Sequence[float],
        delta_m: float = 0.005,
        rho: float = 1.0,
        keys: Sequence[Hashable] | None = None,
        **kwargs,
    ) -> "World":
        """A static world of ``shapes`` (keys default to their indices)."""
        zones = np.broadcast_to(np.asarray(safety_zone_m, dtype=float), (len(shapes),))
        keys = range(len(shapes)) if keys is None else keys
        if len(keys) != len(shapes):
            raise ValueError(f"{len(keys)} keys for {len(shapes)} shapes")
        stamp = float(kwargs.get("stamp_s", 0.0))
        items = (WorldObstacle(k, s, float(z), seen_s=stamp) for k, s, z in zip(keys, shapes, zones))
        return cls(items, delta_m, rho, **kwargs)

    # --- the obstacles -----------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.obstacles)

    def __iter__(self):
        return iter(self.obstacles)

    def __contains__(self, key) -> bool:
        return key in self._index

    def __getitem__(self, key) -> WorldObstacle:
        return self.obstacles[self._index[key]]

    def index_of(self, key) -> int:
        """Column of obstacle ``key`` in every per-obstacle view (e.g. the ObstacleSet)."""
        return self._index[key]

    @property
    def keys(self) -> tuple:
        return tuple(o.key for o in self.obstacles)

    @property
    def shapes(self) -> tuple[Solid, ...]:
        return tuple(o.shape for o in self.obstacles)

    @property
    def safety_zones_m(self) -> np.ndarray:
        return np.array([o.safety_zone_m for o in self.obstacles], dtype=float)

    def changed(self, added: Iterable[WorldObstacle] = (), removed: Iterable = (), stamp_s=None) -> "World":
        """A new world: ``removed`` keys dropped, ``added`` obstacles added or replacing those of
        the same key (moved, resized); the order of the others kept."""
        added = {o.key: o for o in added}
        gone = set(removed)
        missing = gone - set(self._index)
        if missing:
            raise KeyError(f"no obstacle {sorted(map(repr, missing))[0]} to remove")
        kept = [added.pop(o.key, o) for o in self.obstacles if o.key not in gone]
        stamp = self.stamp_s if stamp_s is None else stamp_s
        return World(kept + list(added.values()), self.delta_m, self.rho, self.penalty, self.frame_id, stamp)

    def at(self, t_s: float) -> "World":
        """Every obstacle moved at its velocity to time ``t_s``."""
        moved = [o.at(t_s) for o in self.obstacles]
        return World(moved, self.delta_m, self.rho, self.penalty, self.frame_id, t_s)

    # --- views -------------------------------------------------------------------------------
    @cached_property
    def obstacle_set(self) -> ObstacleSet:
        """The law's set (20)-(22), one column per obstacle in the order of :attr:`keys`."""
        return ObstacleSet(self.shapes, self.safety_zones_m, self.delta_m, self.rho, self.penalty)

    def for_goal(self, goal, **kwargs) -> ObstacleSet:
        """:meth:`ObstacleSet.for_goal`: the zones shrunk so that ``goal`` is outside them all."""
        return self.obstacle_set.for_goal(goal, **kwargs) if len(self) else self.obstacle_set

    def floor_footprints(self, platform_top_m: float) -> list[tuple[Hashable, FloorFootprint]]:
        """(key, disc) of each obstacle the platform can hit (``Solid.floor_footprint``)."""
        out = [(o.key, o.shape.floor_footprint(platform_top_m)) for o in self.obstacles]
        return [(key, disc) for key, disc in out if disc is not None]

    def floor_rectangles(self, platform_top_m: float) -> list[tuple[Hashable, FloorRectangle]]:
        """(key, oriented rectangle) of each obstacle the platform can hit (``Solid.floor_rectangle``)."""
        out = [(o.key, o.shape.floor_rectangle(platform_top_m)) for o in self.obstacles]
        return [(key, rect) for key, rect in out if rect is not None]

    @cached_property
    def _floor_tree(self):
        """k-d tree over the obstacles' reference points (x, y), and their largest horizontal reach."""
        from scipy.spatial import cKDTree

        xy = np.array([o.shape.reference_point[:2] for o in self.obstacles], dtype=float).reshape(-1, 2)
        reach = max((o.shape.bounding_radius_m for o in self.obstacles), default=0.0)
        return cKDTree(xy), float(reach)

    def keys_near_segment(self, a_xy, b_xy, within_m: float) -> list:
        """Keys of the obstacles whose bounding sphere comes within ``within_m`` (horizontally) of
        the segment a-b: a k-d tree query along the segment, O(log J + k) per sample, so a route
        search about start and goal need not look at the thousands of obstacles elsewhere."""
        if not len(self):
            return []
        tree, reach = self._floor_tree
        a, b = np.asarray(a_xy, dtype=float)[:2], np.asarray(b_xy, dtype=float)[:2]
        step = max(float(within_m), 0.25)
        samples = np.linspace(a, b, max(int(np.ceil(np.linalg.norm(b - a) / step)), 1) + 1)
        found = sorted({j for near in tree.query_ball_point(samples, within_m + reach + step) for j in near})
        if not found:
            return []
        ab = b - a
        t = np.clip(((tree.data[found] - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
        distance = np.linalg.norm(tree.data[found] - (a + t[:, None] * ab), axis=1)
        radius = np.array([self.obstacles[j].shape.bounding_radius_m for j in found])
        return [self.obstacles[j].key for j, d, r in zip(found, distance, radius) if d - r <= within_m]

    def marker_geometries(self) -> list[tuple[Hashable, MarkerGeometry, MarkerGeometry]]:
        """(key, obstacle marker, zone marker) of each obstacle."""
        return [
            (o.key, o.shape.marker_geometry(), o.shape.zone_marker_geometry(o.safety_zone_m))
            for o in self.obstacles
        ]

    def __repr__(self) -> str:
        return f"World({len(self)} obstacles, frame {self.frame_id!r}, t = {self.stamp_s:g} s)"
