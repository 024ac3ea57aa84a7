"""Collision avoidance for the law: perturbation (21)-(22) from the robot's collision points,
with a joint-limit guard.

The guard: the push of (21) is an acceleration on all coordinates, so near an obstacle it can
drive a joint through its limit (q0 starts the prismatic joint at q2 = q_min; with the literal
(21) q2 fell to 0.22 m). Within ``margin`` of a limit the component of q_ddot_o towards the
limit is scaled by s = (d / margin)^2 (d the distance to the limit) and a braking term
-(1 - s) k q_dot_i stops any motion towards it, so the perturbation can never carry a joint
beyond its limit. The arm coordinates are untouched by the projection (1 - A#A) of (26)
(A has no arm columns), so the guard survives the projection.

Clearances are measured from the surface of each collision point's sphere, c = S - r_l - delta
(20), with the radii r_l of the law (``PlanningLaw.collision_radii``), in the compiled kernel
and in numpy alike.

Many obstacles: from :data:`~.local_selection.MIN_OBSTACLES_TO_SELECT` obstacles on, the law
sees only those the robot can reach before it has moved a margin (``local_selection.py``):
the kernel's small table is taken from those rows when the selection is made, and made again
(before the step) once some collision point has moved ``RESELECT_AFTER_M`` from where it was
made (the kernel reports that displacement in the same call; the selection stays valid up to
twice that). The cost per step depends on the obstacles near
the robot, not on their total number. :meth:`Avoidance.clearance_per_obstacle` (the referee)
still measures every obstacle.
"""

from __future__ import annotations

import numpy as np

from ..law.planning_law import PlanningLaw
from . import pair_kernel
from .local_selection import MIN_OBSTACLES_TO_SELECT, RESELECT_AFTER_M, LocalSelection
from .obstacle_set import ObstacleSet


_KERNELS: dict[int, object] = {}


def _fused_kernel(law: PlanningLaw):
    """The compiled obstacle term of a law (built once per law and process)."""
    if id(law) not in _KERNELS:
        _KERNELS[id(law)] = pair_kernel.build(law)
    return _KERNELS[id(law)]


class Avoidance:
    """q_ddot_o(q, q_dot) of (21) for a law and an obstacle set, with the joint-limit guard.

    Calling it returns (push, damping, min_clearance): q_ddot_o = push - damping * q_dot, where
    push = -sum_i dkappa_i/dq (guarded) and damping = sum_i kappa_i, the two terms of (21).
    ``min_clearance`` is the least c of (20) over the obstacles the law sees: all of them below
    ``MIN_OBSTACLES_TO_SELECT``, else the pairs within reach of a zone among the selection near
    the robot (inf when none is: every obstacle is then farther than its zone; exact whenever
    it is below the smallest eps, i.e. whenever a point is in a zone).
    They are returned apart because the damping term is stiff (sum kappa reaches hundreds of
    1/s deep in a zone): the planner integrates it exactly (see ``Planner.step``).
    """

    def __init__(
        self, law: PlanningLaw, obstacles: ObstacleSet, margin: float = 0.1, braking_per_s: float = 5.0
    ):
        self.law = law
        self.obstacles = obstacles
        self.margin = margin
        self.braking_per_s = braking_per_s
        self._kernel = _fused_kernel(law)
        self.point_radii = pair_kernel.collision_radii(law)
        self._radii_arg = self.point_radii if self.point_radii.any() else None
        self._selection = (
            LocalSelection(obstacles, float(self.point_radii.max(initial=0.0)))
            if len(obstacles) >= MIN_OBSTACLES_TO_SELECT
            else None
        )
        self._local = None  # (indices, kernel table rows or numpy subset) of the selection
        self._anchor = None  # (3, L) points where the selection was made (transposed: (L, 3))
        self._moved_sq = 0.0  # largest squared displacement from the anchor at the last call
        self.selections = 0  # how many times the selection was made (diagnostics, tests)
        model = law.model
        # (joint, limit, direction towards the limit) for every finite limit
        self._limits = [
            (int(i), float(model.q_min[i]), -1.0) for i in np.flatnonzero(np.isfinite(model.q_min))
        ] + [(int(i), float(model.q_max[i]), 1.0) for i in np.flatnonzero(np.isfinite(model.q_max))]

    def __call__(self, q: np.ndarray, q_dot: np.ndarray):
        dkappa_dq, kappa_sum, _, lowest = self._penalty_terms(q)
        push = -dkappa_dq
        if kappa_sum > 0.0:
            push = self._guard(q, q_dot, push)
        return push, kappa_sum, lowest

    @property
    def selected(self) -> np.ndarray | None:
        """Indices of the obstacles the law sees now (None: all of them)."""
        return None if self._local is None else self._local[0]

    def _select(self, points: np.ndarray, tabled: bool) -> None:
        """Make the selection at ``points`` (L, 3): its indices, and the kernel table rows
        (``tabled``) or the numpy subset of those obstacles."""
        index = self._selection.select(points)
        if tabled:
            rows = np.ascontiguousarray(self.obstacles.kernel_table[index])
        else:
            rows = self.obstacles.subset(index) if index.size else None
        self._local = (index, rows)
        self._anchor = np.array(np.asarray(points, dtype=float).T, order="C").T  # a copy, never a view
        self.selections += 1

    def _moved(self, points: np.ndarray) -> bool:
        d = points - self._anchor
        return float(np.einsum("lk,lk->l", d, d).max()) > RESELECT_AFTER_M**2

    def _penalty_terms(self, q: np.ndarray):
        """(sum_i dkappa_i/dq, sum_i kappa_i, min clearance per obstacle, min clearance) at q;
        per obstacle of the selection when there is one (:attr:`selected`).

        Spheres, cylinders and boxes go through the compiled pair kernel and J^T g by
        reverse-mode AD (``PlanningLaw.points_vjp``); other obstacles through the numpy
        ObstacleSet."""
        table = self.obstacles.kernel_table
        if table is not None and self._kernel is not None:
            if self._selection is None:
                return self._kernel(q, table)
            if self._local is None or self._moved_sq > RESELECT_AFTER_M**2:
                self._select(np.asarray(self.law.collision_points_only(q)[0]).reshape(-1, 3), True)
            result = self._kernel(q, self._local[1], self._anchor, True)
            self._moved_sq = self._kernel.moved_sq
            if self._moved_sq > self._selection.margin_m**2:  # a jump of more than the margin less
                self._select(self._kernel.points, True)  # RESELECT_AFTER_M in one step
                result = self._kernel(q, self._local[1], self._anchor, True)
                self._moved_sq = 0.0
            return result
        points, jac = self.law.points_and_jacobians(q)
        obstacles = self.obstacles
        if self._selection is not None:
            if self._local is None or self._moved(points):
                self._select(points, False)
            obstacles = self._local[1]
            if obstacles is None:
                return np.zeros(len(q)), 0.0, np.zeros(0), float("inf")
        return self._numpy_terms(obstacles, q, points, jac)

    def _numpy_terms(self, obstacles: ObstacleSet, q, points, jac):
        result = obstacles.perturbation(points, jac, np.zeros(len(q)), point_radii=self._radii_arg)
        clearance = (
            obstacles.clearance_values(points, self._radii_arg).min(axis=0) if len(obstacles) else np.zeros(0)
        )
        return (
            result.dkappa_dq,
            result.kappa_sum,
            clearance,
            float(clearance.min()) if clearance.size else float("inf"),
        )

    def _guard(self, q, q_dot, push):
        # a few limited joints: plain float arithmetic beats numpy's per-call overhead here
        q_list, q_dot_list, out = q.tolist(), q_dot.tolist(), push.tolist()
        for i, limit, towards in self._limits:
            distance = towards * (limit - q_list[i])
            if distance >= self.margin:
                continue
            s = (max(distance, 0.0) / self.margin) ** 2
            if towards * out[i] > 0:
                out[i] *= s
            if towards * q_dot_list[i] > 0:
                out[i] -= (1 - s) * self.braking_per_s * q_dot_list[i]
        return np.array(out)

    def penalty_gradient(self, q: np.ndarray):
        """(sum_i dkappa_i/dq, sum_i kappa_i): the obstacle term B(q) of Galicki's V_c (32)."""
        return self._penalty_terms(q)[:2]

    def clearance_per_obstacle(self, q: np.ndarray) -> np.ndarray:
        """min over the collision points of the clearance c = S - r_l - delta (20) to each
        obstacle (J,), every obstacle measured (not only the selection): the referee's."""
        table = self.obstacles.kernel_table
        if table is not None and self._kernel is not None:
            return self._kernel(q, table)[2]
        points, jac = self.law.points_and_jacobians(q)
        return self._numpy_terms(self.obstacles, q, points, jac)[2]
