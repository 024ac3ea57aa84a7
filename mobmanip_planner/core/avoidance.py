"""Collision avoidance for the law: perturbation (21)-(22) from the robot's collision points,
with a joint-limit guard, and the conversion of scenario obstacles into obstacle objects.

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

from .law import PlanningLaw
from .obstacles import Cylinder, ObstacleSet, RevolutionSolid, Sphere
from .scenario import ObstacleSpec


def obstacle_from_spec(spec: ObstacleSpec):
    """The core obstacle object of a scenario / marker obstacle."""
    if spec.type == "sphere":
        return Sphere(center=spec.center, radius_m=spec.radius)
    if spec.type == "cylinder":
        return Cylinder(center=spec.center, radius_m=spec.radius, height_m=spec.height)
    if spec.type == "revolution":
        return RevolutionSolid(base=spec.center, profile=spec.profile)
    raise ValueError(f"unknown obstacle type {spec.type!r}")


def obstacle_set(specs, safety_zone_m: float, delta_m: float, rho: float) -> ObstacleSet:
    return ObstacleSet([obstacle_from_spec(s) for s in specs], safety_zone_m=safety_zone_m, delta_m=delta_m, rho=rho)


class Avoidance:
    """q_ddot_o(q, q_dot) of (21) for a law and an obstacle set, with the joint-limit guard.

    Calling it returns (push, damping, min_clearance): q_ddot_o = push - damping * q_dot, where
    push = -sum_i dkappa_i/dq (guarded) and damping = sum_i kappa_i, the two terms of (21).
    They are returned apart because the damping term is stiff (sum kappa reaches hundreds of
    1/s deep in a zone): the planner integrates it exactly (see ``Planner.step``).
    """

    def __init__(self, law: PlanningLaw, obstacles: ObstacleSet, margin: float = 0.1, braking_per_s: float = 5.0):
        self.law = law
        self.obstacles = obstacles
        self.margin = margin
        self.braking_per_s = braking_per_s
        model = law.model
        # (joint, limit, direction towards the limit) for every finite limit
        self._limits = [(int(i), float(model.q_min[i]), -1.0) for i in np.flatnonzero(np.isfinite(model.q_min))] + \
                       [(int(i), float(model.q_max[i]), 1.0) for i in np.flatnonzero(np.isfinite(model.q_max))]

    def __call__(self, q: np.ndarray, q_dot: np.ndarray):
        points, jac = self.law.points_and_jacobians(q)
        result = self.obstacles.perturbation(points, jac, q_dot)
        push = -result.dkappa_dq
        if result.kappa_sum > 0.0:
            push = self._guard(q, q_dot, push)
        return push, result.kappa_sum, result.min_clearance

    def _guard(self, q, q_dot, push):
        # a few limited joints: plain float arithmetic beats numpy's per-call overhead here
        for i, limit, towards in self._limits:
            distance = towards * (limit - q[i])
            if distance >= self.margin:
                continue
            s = (max(distance, 0.0) / self.margin) ** 2
            if towards * push[i] > 0:
                push[i] *= s
            if towards * q_dot[i] > 0:
                push[i] -= (1 - s) * self.braking_per_s * q_dot[i]
        return push

    def penalty_gradient(self, q: np.ndarray):
        """(sum_i dkappa_i/dq, sum_i kappa_i): the obstacle term B(q) of Galicki's V_c (32)."""
        points, jac = self.law.points_and_jacobians(q)
        result = self.obstacles.perturbation(points, jac, np.zeros(len(q)))
        return result.dkappa_dq, result.kappa_sum

    def clearance_per_obstacle(self, q: np.ndarray) -> np.ndarray:
        """min over the collision points of the clearance to each obstacle (J,)."""
        points, _ = self.law.points_and_jacobians(q)
        c = self.obstacles.clearance_values(points)
        return c.min(axis=0) if c.size else np.zeros(0)
