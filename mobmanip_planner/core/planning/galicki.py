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

**A moving target.** (32) is a point-to-point law: fed a route's moving target P(t) alone, it
trails it by |e| = 2 |P_dot| / sigma (alpha = 1: |e| decays at sigma / 2), 4.8 m at 0.55 m/s,
and the planner's target waits for a robot that lags it (``Planner._lag_factor``, zero at
0.3 m): in the paper scene the lag sat at 0.29 m, the target crawled at 0.04-0.07 m/s, was at
5.9 m of the 6.3 m route at 120 s, and the run ended ``stuck`` 0.49 m short. Here the
target's velocity is fed forward, q_dot = N (eta + eta_P), with eta_P the least-norm solution of

.. math::  j N \eta_P = \dot P, \qquad
           \langle N^T \partial (A + B)/\partial q, \eta_P \rangle = 0,

so that the end-effector moves with the target and, V_c now depending on t through e,
dV_c/dt = <dV_c/dq, q_dot> - <e, P_dot> = -sigma V_c^alpha still holds exactly (the second
condition is met in what the first leaves free, damped where that freedom is nearly orthogonal
to it, ``ORTHOGONALITY_DAMPING``). For a fixed target (P_dot = 0) it is (32) itself.

**A route that reverses or spins** (``platform_target``, as for law (26) in
``law/platform_task.py``): V_c gains w_theta (1 - cos(theta - theta_r(t))) and eta_P the row
theta_dot = theta_r_dot, so the platform turns with the route and the decay above still holds.
Without it, on the Reeds-Shepp route of the paper scene (turns in place, reversing) the arm
drifted to its fold q3 = 0 (w^r = 0) at t = 15-18 s, where j N is singular and the least-norm
feed-forward spun the platform at 8-14 rad/s against the arm's yaw: planned controls 95 times
their limits, T = 77 s; with it 0.55 times, T = 54 s.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..base.codegen import CompiledFunction
from ..law.planning_law import PlanningLaw
from ..law.platform_task import weights_of


class GalickiController:
    """Velocity field q_dot(q) of (32) for a robot model (compiled), with a moving target's
    velocity fed forward (module docstring)."""

    #: Tikhonov term of the feed-forward's least-norm solve (the rows of j N are O(1))
    REGULARISATION = 1e-10
    #: damping of the feed-forward's orthogonality to the gradient of A + B, relative to its
    #: size: bounds the correction by 50 |eta_P| where the two nearly align
    ORTHOGONALITY_DAMPING = 1e-4
    #: RK4 steps per control period: near the goal (32) is stiff (V_c ~ 1e-5, its gradient in
    #: the manipulability term flat), and one RK4 step per 10 ms made the wheels chatter at
    #: +-0.04 rad/s, so the run never came to rest (paper scene: at the time limit 0.05 mm
    #: from the goal); 10 steps of 1 ms follow the field's own decay
    SUBSTEPS = 10

    def __init__(self, law: PlanningLaw, sigma: float, mu: float, alpha: float):
        model = law.model
        n = model.n
        q, target, target_d = ca.SX.sym("q", n), ca.SX.sym("P", model.m), ca.SX.sym("P_dot", model.m)
        obstacle_grad, obstacle_penalty = ca.SX.sym("dkappa_dq", n), ca.SX.sym("kappa_sum")
        params = ca.SX.sym("params", 4)  # sigma, mu, alpha, w_max
        heading = ca.SX.sym("heading", 3)  # theta_r, theta_r_dot, w_theta of a platform target
        sigma_s, mu_s, alpha_s, w_max = params[0], params[1], params[2], params[3]
        e = model.end_effector(q) - target
        w = model.manipulability(q)
        shortfall = ca.fmin(w - w_max, 0)  # A(q) = mu (w - w_max)^2 for w <= w_max
        route_term = heading[2] * (1 - ca.cos(q[2] - heading[0]))  # zero without a platform target
        V = 0.5 * ca.dot(e, e) + mu_s * shortfall**2 + obstacle_penalty + route_term
        grad_rest = ca.gradient(mu_s * shortfall**2, q) + obstacle_grad  # of A + B
        grad = ca.mtimes(ca.jacobian(e, q).T, e) + grad_rest + ca.gradient(route_term, q)
        N = model.null_space(q)
        reduced = ca.mtimes(N.T, grad)
        eta = -sigma_s * reduced * V**alpha_s / (ca.dot(reduced, reduced) + 1e-12)
        self._velocity = CompiledFunction(
            ca.Function(
                "mm_galicki_moving",
                [q, target, target_d, obstacle_grad, obstacle_penalty, heading, params],
                [ca.mtimes(N, eta + self._feed_forward(model, q, N, target_d, heading, grad_rest)), V],
            )
        )
        self._params = np.array([sigma, mu, alpha, model.manipulability_max()])

    @classmethod
    def _feed_forward(cls, model, q, N, target_d, heading, grad_rest):
        """eta_P of the module docstring: j N eta_P = P_dot and, with a platform target, the
        heading's rate theta_dot = theta_r_dot (least norm); then, in what these leave free,
        <N^T d(A + B)/dq, eta_P> = 0, damped where that freedom is nearly orthogonal to it."""
        theta_row = heading[2] * N[2, :]  # a zero row without a platform target
        R = ca.vertcat(ca.mtimes(ca.jacobian(model.end_effector(q), q), N), theta_row)
        gram = ca.mtimes(R, R.T) + cls.REGULARISATION * ca.SX.eye(R.shape[0])
        eta_1 = ca.mtimes(R.T, ca.solve(gram, ca.vertcat(target_d, heading[2] * heading[1])))
        r = ca.mtimes(N.T, grad_rest)
        free_r = r - ca.mtimes(R.T, ca.solve(gram, ca.mtimes(R, r)))
        damping = cls.ORTHOGONALITY_DAMPING * ca.dot(r, r) + 1e-30
        return eta_1 - free_r * ca.dot(r, eta_1) / (ca.dot(r, free_r) + damping)

    def velocity(self, q, target, obstacle_grad, obstacle_penalty, target_dot=None, heading=None):
        """(q_dot, V_c) of (32) at q, the target moving at ``target_dot`` (None: at rest);
        ``heading`` (theta_r, theta_r_dot, w_theta) of a platform target (None: none)."""
        target_dot = np.zeros(len(target)) if target_dot is None else target_dot
        heading = np.zeros(3) if heading is None else heading
        q_dot, V = self._velocity(
            q, target, target_dot, obstacle_grad, obstacle_penalty, heading, self._params
        )
        return q_dot, float(V[0])

    def advance(
        self,
        q: np.ndarray,
        q_dot: np.ndarray,
        target: tuple,
        gains,
        push,
        damping,
        control_map,
        model,
        h: float,
        avoidance=None,
        platform_target=None,
    ):
        """One control period of (32): q_dot = N eta(q, t) integrated with RK4, the target
        moving over the period as P + P_dot tau + P_ddot tau^2 / 2; the planned acceleration of
        the period is its velocity change (the velocity leaves rest with a jump, as in [9]).
        ``SUBSTEPS`` RK4 steps per period.
        Same signature as ``LawController.advance``; gains, push, damping and control_map do
        not enter (32); ``platform_target`` (X_r, X_r_dot, X_r_ddot[, weights]) adds the route's
        heading (module docstring)."""
        from .law_controller import Advance

        P, P_dot, P_ddot = (np.asarray(x, dtype=float) for x in target)
        if platform_target is not None:
            X, X_dot, X_ddot = (np.asarray(x, dtype=float)[2] for x in platform_target[:3])
            w_theta = float(weights_of(platform_target)[0])
        else:
            X = X_dot = X_ddot = w_theta = 0.0

        def velocity(qq, tau):
            grad, penalty = (
                avoidance.penalty_gradient(qq) if avoidance is not None else (np.zeros(model.n), 0.0)
            )
            moved, rate = P + tau * P_dot + 0.5 * tau**2 * P_ddot, P_dot + tau * P_ddot
            heading = (X + tau * X_dot + 0.5 * tau**2 * X_ddot, X_dot + tau * X_ddot, w_theta)
            return self.velocity(qq, moved, grad, penalty, rate, heading)[0]

        q_next, substep = q, h / self.SUBSTEPS
        for i in range(self.SUBSTEPS):
            q_next = rk4_timed(lambda qq, tau: velocity(qq, i * substep + tau), q_next, substep)
        q_dot_next = velocity(q_next, h)
        return Advance(q_next, q_dot_next, (q_dot_next - q_dot) / h)

    def reset(self) -> None:
        """No state between periods."""


def rk4_timed(rate, x: np.ndarray, h: float) -> np.ndarray:
    """One RK4 step of x_dot = rate(x, tau), tau in [0, h] from the start of the step (as
    ``integrator.rk4_first_order``, with time: the target moves over the period)."""
    k1 = rate(x, 0.0)
    k2 = rate(x + 0.5 * h * k1, 0.5 * h)
    k3 = rate(x + 0.5 * h * k2, 0.5 * h)
    k4 = rate(x + h * k3, h)
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
