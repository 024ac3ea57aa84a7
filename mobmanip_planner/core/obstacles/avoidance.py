"""Collision avoidance for the law: perturbation (21)-(22) from the robot's collision points,
with a joint-limit guard.

The guard: the push of (21) is an acceleration on all coordinates, so near an obstacle it can
drive a joint through its limit (q0 starts the prismatic joint at q2 = q_min; with the literal
(21) q2 fell to 0.22 m). Within ``margin`` of a limit the component of q_ddot_o towards the
limit is scaled by s = (d / margin)^2 (d the distance to the limit) and a braking term
-(1 - s) k q_dot_i stops any motion towards it, so the perturbation can never carry a joint
beyond its limit. The arm coordinates are untouched by the projection (1 - A#A) of (26)
(A has no arm columns), so the guard survives the projection.
"""

from __future__ import annotations

import numpy as np

from ..law.planning_law import PlanningLaw
from . import pair_kernel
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

    def _penalty_terms(self, q: np.ndarray):
        """(sum_i dkappa_i/dq, sum_i kappa_i, min clearance per obstacle, min clearance) at q.

        Spheres and cylinders go through the compiled pair kernel and J^T g by reverse-mode
        AD (``PlanningLaw.points_vjp``); other obstacles through the numpy ObstacleSet."""
        table = self.obstacles.kernel_table
        if table is not None and self._kernel is not None:
            return self._kernel(q, table)
        points, jac = self.law.points_and_jacobians(q)
        result = self.obstacles.perturbation(points, jac, np.zeros(len(q)))
        clearance = (
            self.obstacles.clearance_values(points).min(axis=0) if len(self.obstacles) else np.zeros(0)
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
        """min over the collision points of the clearance to each obstacle (J,)."""
        return self._penalty_terms(q)[2]
