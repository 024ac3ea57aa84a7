"""Which obstacles the robot can reach before it has moved a margin: the law's local table.

The perturbation (21) sums over point-obstacle pairs, but a pair contributes only while the
point is inside the obstacle's safety zone (kappa = 0 outside, (22)). Obstacle j's zone lies
within its reach  R_j = bounding radius + zone thickness (eps_j + delta) + r_max  of its
reference point (r_max the largest collision-point radius). So with points P^a (the *anchor*),
an obstacle whose reference point is farther than R_j + ``margin_m`` from every P^a_l has kappa =
0 for every point that has moved less than ``margin_m`` from its anchor (triangle inequality).
The law then needs only the selected obstacles: its cost per step depends on how many
obstacles are near the robot, not on how many there are.

:meth:`LocalSelection.select` finds them with a k-d tree (scipy ``cKDTree``) over the
reference points: one ball query about the points' bounding sphere, then (when there are
many) the exact test above on the candidates; obstacles of unusually large reach (walls, tables: above
:data:`LARGE_REACH_M`) are kept apart and tested directly, so that one long wall does not
widen the ball for all. The caller (``avoidance.Avoidance``) selects again only when some
point has moved :data:`RESELECT_AFTER_M` from its anchor (hysteresis; the selection stays
valid up to ``margin_m``): O(log J + k) then, nothing between.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from . import kernel_table as col

__all__ = [
    "LocalSelection",
    "SELECTION_MARGIN_M",
    "RESELECT_AFTER_M",
    "LARGE_REACH_M",
    "MIN_OBSTACLES_TO_SELECT",
    "EXACT_TEST_ABOVE",
]

#: a selection stays valid while every point is within this of its anchor (m)
SELECTION_MARGIN_M = 0.6
#: the selection is made again (at the current points) once a point has moved this far (m):
#: half the margin, so a step never has to be computed twice unless a point jumps 0.3 m at once
RESELECT_AFTER_M = 0.3
#: obstacles whose reach exceeds this (m) are tested one by one, not through the tree
LARGE_REACH_M = 1.5
#: below this many obstacles the whole set is the selection (a tree does not pay)
MIN_OBSTACLES_TO_SELECT = 64
#: the ball's candidates are tested one by one only when there are more than this many (fewer
#: cost the kernel less than the test)
EXACT_TEST_ABOVE = 24


class LocalSelection:
    """Selection of the obstacles of an :class:`~.obstacle_set.ObstacleSet` within reach of
    collision points (module docstring)."""

    def __init__(self, obstacles, point_radius_max_m: float = 0.0, margin_m: float = SELECTION_MARGIN_M):
        self.margin_m = float(margin_m)
        table = obstacles._tab
        bounding = np.array([ob.bounding_radius_m for ob in obstacles.obstacles], dtype=float)
        self.reach_m = bounding + obstacles.eps + obstacles.delta_m + float(point_radius_max_m)
        self.reference = np.ascontiguousarray(table[:, col.REFERENCE]) if len(obstacles) else np.zeros((0, 3))
        large = self.reach_m > LARGE_REACH_M
        self._large = np.flatnonzero(large)
        self._small = np.flatnonzero(~large)
        self._tree = cKDTree(self.reference[self._small]) if self._small.size else None
        self._ball_m = float(self.reach_m[self._small].max()) + self.margin_m if self._small.size else 0.0
        self.n_obstacles = len(obstacles)

    def select(self, points: np.ndarray) -> np.ndarray:
        """Sorted indices of the obstacles within reach + margin of some point of ``points`` (L, 3)."""
        P = np.asarray(points, dtype=float).reshape(-1, 3)
        if not P.shape[0] or not self.n_obstacles:
            return np.zeros(0, dtype=int)
        chosen = []
        if self._tree is not None:
            low, high = P.min(axis=0), P.max(axis=0)
            centre = 0.5 * (low + high)  # the points' bounding box, and a sphere about it
            spread = 0.5 * math.dist(low.tolist(), high.tolist())
            near = self._small[
                np.asarray(self._tree.query_ball_point(centre, spread + self._ball_m), dtype=int)
            ]
            if near.size > EXACT_TEST_ABOVE:
                near = near[self._within(P, near)]
            if near.size:
                chosen.append(near)
        if self._large.size:
            chosen.append(self._large[self._within(P, self._large)])
        if not chosen:
            return np.zeros(0, dtype=int)
        return np.sort(np.concatenate(chosen))

    def _within(self, P: np.ndarray, index: np.ndarray) -> np.ndarray:
        """Mask of ``index`` whose reference point is within reach + margin of some point."""
        d2 = cdist(P, self.reference[index], "sqeuclidean").min(axis=0)
        return d2 <= (self.reach_m[index] + self.margin_m) ** 2
