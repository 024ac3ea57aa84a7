r"""Law (26) with the route's platform pose as a secondary task: for routes that reverse or spin.

A route gives the platform's pose X_r(t) = (x_r, y_r, theta_r) beside the end-effector's
target P(t). Law (26) alone tracks P only; the redundancy is resolved by the transversality
conditions (11) of the index (10), which leave the platform's angle about P to the history of
the motion. On a route that backs up, the end-effector (the arm's tip, ahead of the axle)
trails the platform, and nothing pulls the heading back to the route's (paper robot, route cut
at its stops, ``target_path.py``): kinematically a heading 0.1 rad off stayed 0.039 rad off
after 1 m of reversing; with the plant (8) a turn in place and 1 m back ended 12 mm and
0.021 rad off the route (2.5 mm and 0.003 rad with the term below). On the Reeds-Shepp route
of the paper scene (sim2): 32.3 s, 0.146 m least clearance, control jumps 9.2 % without it;
28.1 s, 0.233 m, 1.6 % with it.

Here the route's heading enters the index (10) as one more penalty term, with the position
optionally,

.. math::  I_X(q, t) = I(q) + w_\theta (1 - \cos(\theta - \theta_r(t)))
                     + \tfrac{w_p}{2} |(x, y) - (x_r, y_r)(t)|^2,

and the transversality conditions (11) of I_X replace those of I in E^I (12). Both terms are
least on the route's pose; where the route is consistent with the index (the end-effector
``reach`` ahead of the platform, the arm at its preferred posture, as
``route_search.end_effector_path`` builds it) the optimum of (11) is the index's own, so the
term only takes the choice along the fibre f(q) = P that (11) leaves to the history of the
motion. E^I now depends on t through X_r, and (14) is imposed exactly: with z = (q, X_r),

.. math::  \dot E^I = E^I_z \dot z - (\dot P, 0), \quad
           \ddot E^I = E^I_q \ddot q + (d E^I_z/dt) \dot z + E^I_{X} \ddot X_r - (\ddot P, 0),

so law (26) becomes

.. math::  \ddot q = -\begin{bmatrix} E^I_q \\ A \end{bmatrix}^{-1}
    \begin{bmatrix} (dE^I_z/dt)\dot z + E^I_X \ddot X_r + \Lambda_V \dot E^I + \Lambda_L E^I \\
                    \dot A \dot q + \Lambda_{LL} A \dot q \end{bmatrix} + (1 - A^\# A)\ddot q_o,

all derivatives by CasADi (no finite differences). With w_theta = w_p = 0 it is exactly (26).

A nonholonomic platform cannot be pushed sideways: a lateral offset from the route is not seen
by (11) (its gradient along the wheels' directions is zero) and is kept, not corrected; the
heading is held to the route's, so the offset does not grow (it is taken up by the arm's yaw).
The platform pose is q[0:3] = (x, y, theta), as ``route_search.request_for`` assumes.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..base.codegen import CompiledFunction
from ..base.integrator import rk4_step
from ..model.index import JointLimitPenalty, performance_index
from ..model.robot_model import RobotModel

#: default weights (w_theta per rad, w_p per m^2) of the route's pose in the index: the arm's
#: yaw term of the paper robot is 0.01 q1^2 / 2, so w_theta = 1 holds the heading to the route
#: 100 times more firmly than the arm to its preferred yaw; the position is left to the index
#: (its reach) by default, a lateral offset cannot be corrected by (11) anyway
DEFAULT_WEIGHTS = (1.0, 0.0)


class PlatformTaskLaw:
    """Compiled law (26) with the route's platform pose in the index (module docstring).

    ``acceleration(q, q_dot, P, P_dot, P_ddot, X, X_dot, X_ddot, weights, lambda_v, lambda_l,
    lambda_ll, q_ddot_o) -> (q_ddot,)`` with X = (x_r, y_r, theta_r), weights = (w_theta, w_p);
    ``acceleration_damped(same) -> (q_ddot, K)``: with a damped least-squares inverse of K;
    ``rk4(same, h, scale) -> (q_next, q_dot_next, q_ddot at the start)``: one RK4 step with the
    inputs held, ``scale`` as ``PlanningLaw.rk4``;
    ``errors(q, q_dot, P, P_dot, X, X_dot, weights) -> (E^I, dE^I/dt)``.
    """

    #: damping mu of the fallback inverse (as ``PlanningLaw.DAMPING``)
    DAMPING = 1e-2

    def __init__(
        self,
        model: RobotModel,
        constraint_acceleration: ca.Function,
        penalty: JointLimitPenalty = JointLimitPenalty(),
    ):
        self.model = model
        n, m, k = model.n, model.m, model.k
        nk = n - k
        q, qd, qdd_o = ca.SX.sym("q", n), ca.SX.sym("q_dot", n), ca.SX.sym("q_ddot_o", n)
        P, Pd, Pdd = ca.SX.sym("P", m), ca.SX.sym("P_dot", m), ca.SX.sym("P_ddot", m)
        X, Xd, Xdd = ca.SX.sym("X", 3), ca.SX.sym("X_dot", 3), ca.SX.sym("X_ddot", 3)
        weights = ca.SX.sym("weights", 2)
        lam_v, lam_l, lam_ll = ca.SX.sym("lambda_v", nk), ca.SX.sym("lambda_l", nk), ca.SX.sym("lambda_ll", k)

        f = model.end_effector(q)
        A = model.pfaffian(q)
        J = ca.vertcat(ca.jacobian(f, q), A)
        free = list(model.free_columns)
        rest = [i for i in range(n) if i not in free]
        offset = q[0:2] - X[0:2]
        index = (
            performance_index(model, q, penalty)
            + weights[0] * (1 - ca.cos(q[2] - X[2]))
            + 0.5 * weights[1] * ca.dot(offset, offset)
        )
        index_q = ca.gradient(index, q)
        transversality = ca.mtimes(ca.solve(J[:, rest], J[:, free]).T, index_q[rest]) - index_q[free]  # (11)
        E = ca.vertcat(f - P, transversality)
        z, zd = ca.vertcat(q, X), ca.vertcat(qd, Xd)
        pad = ca.SX.zeros(nk - m)
        E_q = ca.jacobian(E, q)
        E_dot = ca.jtimes(E, z, zd) - ca.vertcat(Pd, pad)
        # everything of d2E/dt2 but E_q q_ddot: (dE_z/dt) z_dot + E_X X_ddot - (P_ddot, 0)
        E_ddot_rest = ca.jtimes(ca.jtimes(E, z, zd), z, zd) + ca.jtimes(E, X, Xdd) - ca.vertcat(Pdd, pad)
        A_qd = ca.mtimes(A, qd)
        K = ca.vertcat(E_q, A)
        rhs = ca.vertcat(E_ddot_rest + lam_v * E_dot + lam_l * E, ca.jtimes(A_qd, q, qd) + lam_ll * A_qd)
        projector = ca.SX.eye(n) - ca.mtimes(A.T, ca.solve(ca.mtimes(A, A.T), A))
        qdd_o_projected = ca.mtimes(projector, qdd_o)
        qdd = -ca.solve(K, rhs) + qdd_o_projected
        damped_inv = ca.solve(ca.mtimes(K.T, K) + self.DAMPING**2 * ca.SX.eye(n), K.T)
        qdd_damped = -ca.mtimes(damped_inv, rhs) + qdd_o_projected

        args = [q, qd, P, Pd, Pdd, X, Xd, Xdd, weights, lam_v, lam_l, lam_ll, qdd_o]
        law = ca.Function("mm_platform_law", args, [qdd])
        self.acceleration = CompiledFunction(law)
        self.acceleration_damped = CompiledFunction(
            ca.Function("mm_platform_law_damped", args, [qdd_damped, K])
        )
        self.errors = CompiledFunction(
            ca.Function("mm_platform_errors", [q, qd, P, Pd, X, Xd, weights], [E, E_dot])
        )
        self.rk4 = CompiledFunction(self._rk4_function(law, constraint_acceleration, [a.shape for a in args]))

    @staticmethod
    def _rk4_function(acceleration: ca.Function, constraint_acceleration: ca.Function, shapes) -> ca.Function:
        """One RK4 step of the law with its inputs held, the acceleration beyond
        q_ddot_c = N_dot eta scaled by ``scale`` (as ``PlanningLaw._rk4_function``)."""
        q, qd = ca.MX.sym("q", shapes[0][0]), ca.MX.sym("q_dot", shapes[1][0])
        held = [ca.MX.sym(f"u{i}", *shape) for i, shape in enumerate(shapes[2:])]
        h, scale = ca.MX.sym("h"), ca.MX.sym("scale")

        def a(qq, vv):
            base = constraint_acceleration(qq, vv)
            return base + scale * (acceleration(qq, vv, *held) - base)

        q_next, qd_next, a1 = rk4_step(a, q, qd, h)
        return ca.Function("mm_platform_law_rk4", [q, qd, *held, h, scale], [q_next, qd_next, a1])


def weights_of(platform_target) -> np.ndarray:
    """The weights (w_theta, w_p) of a platform target (X, X_dot, X_ddot[, weights])."""
    return np.asarray(platform_target[3] if len(platform_target) > 3 else DEFAULT_WEIGHTS, dtype=float)
