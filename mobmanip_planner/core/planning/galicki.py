r"""Galicki's controller (32), the paper's comparison (Sec. 4, ref. [9]).

[9] solves inverse kinematics at the velocity level: (32) gives the auxiliary velocities
eta of the platform wheels and the arm joints, q_dot = N(q) eta,

.. math::  \eta = -\sigma \frac{N^T \partial V_c/\partial q \; V_c^\alpha}
                         {\langle N^T \partial V_c/\partial q,
                          N^T \partial V_c/\partial q\rangle},

with V_c = 1/2 |e|^2 + mu (w - w_max)^2 [w <= w_max] + sum kappa (the obstacle penalties (22)),
e = f(q) - P_f. Along it dV_c/dt = -sigma V_c^alpha, so V_c decays (exponentially for alpha = 1).
The torques are those of (29) along the resulting motion; the velocity starts from rest with a
jump, which is why (32) needs large torques at the start (paper, Fig. 9).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..base.codegen import CompiledFunction
from ..base.integrator import rk4_first_order
from ..law.planning_law import PlanningLaw


class GalickiController:
    """Velocity field q_dot(q) of (32) for a robot model (compiled)."""

    def __init__(self, law: PlanningLaw, sigma: float, mu: float, alpha: float):
        model = law.model
        n = model.n
        q, target = ca.SX.sym("q", n), ca.SX.sym("P", model.m)
        obstacle_grad, obstacle_penalty = ca.SX.sym("dkappa_dq", n), ca.SX.sym("kappa_sum")
        params = ca.SX.sym("params", 4)  # sigma, mu, alpha, w_max
        sigma_s, mu_s, alpha_s, w_max = params[0], params[1], params[2], params[3]
        e = model.end_effector(q) - target
        w = model.manipulability(q)
        shortfall = ca.fmin(w - w_max, 0)  # A(q) = mu (w - w_max)^2 for w <= w_max
        V = 0.5 * ca.dot(e, e) + mu_s * shortfall**2 + obstacle_penalty
        grad = ca.gradient(0.5 * ca.dot(e, e) + mu_s * shortfall**2, q) + obstacle_grad
        N = model.null_space(q)
        reduced = ca.mtimes(N.T, grad)
        eta = -sigma_s * reduced * V**alpha_s / (ca.dot(reduced, reduced) + 1e-12)
        self._velocity = CompiledFunction(
            ca.Function(
                "mm_galicki", [q, target, obstacle_grad, obstacle_penalty, params], [ca.mtimes(N, eta), V]
            )
        )
        self._params = np.array([sigma, mu, alpha, model.manipulability_max()])

    def velocity(self, q, target, obstacle_grad, obstacle_penalty):
        """(q_dot, V_c) of (32) at q."""
        q_dot, V = self._velocity(q, target, obstacle_grad, obstacle_penalty, self._params)
        return q_dot, float(V[0])

    def advance(self, q, q_dot, target, gains, push, damping, control_map, model, h, avoidance=None):
        """One control period of (32): q_dot = N eta(q) integrated with RK4; the planned
        acceleration of the period is its velocity change (the velocity leaves rest with a
        jump, as in [9]). Same signature as ``LawController.advance``; gains, push, damping
        and control_map do not enter (32)."""
        from .law_controller import Advance

        def velocity(qq):
            grad, penalty = (
                avoidance.penalty_gradient(qq) if avoidance is not None else (np.zeros(model.n), 0.0)
            )
            return self.velocity(qq, target[0], grad, penalty)[0]

        q_next = rk4_first_order(velocity, q, h)
        q_dot_next = velocity(q_next)
        return Advance(q_next, q_dot_next, (q_dot_next - q_dot) / h)

    def reset(self) -> None:
        """No state between periods."""
