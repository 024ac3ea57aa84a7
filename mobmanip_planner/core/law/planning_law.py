r"""The planning law of Sec. 3.1-3.2: transversality (11), error E (12)-(13), law (26).

Everything is built symbolically from a :class:`~mobmanip_planner.core.model.robot_model.RobotModel`
and differentiated exactly by CasADi; the numeric functions are generated C code
(:mod:`..base.codegen`). The law knows nothing about a particular robot.

With J = [j; A] split into J^R (columns not in ``model.free_columns``) and J^F, the
transversality conditions (11) are

.. math::  E^T(q) = \left[(J^{R\,-1} J^F)^T \;\; -1\right] I_q(q),

(the negative reduced gradient of the index I on the directions allowed by the
constraints), and the error is E^I = (f(q) - P, E^T(q)), E^II = A(q) q_dot. The law (26)

.. math::

    \ddot q = -\begin{bmatrix} E^I_q \\ A \end{bmatrix}^{-1}
              \begin{bmatrix} \dot E^I_q \dot q + \Lambda_V \dot E^I + \Lambda_L E^I \\
                              \dot A \dot q + \Lambda_{LL} A \dot q \end{bmatrix}
              + (1 - A^\# A)\,\ddot q_o

makes E^I obey (14): \ddot E^I + \Lambda_V \dot E^I + \Lambda_L E^I = 0, and
\dot E^{II} + \Lambda_{LL} E^{II} = 0 (when q_o = 0).

Beyond the paper, the target P may move (P, dP/dt, d2P/dt2 are inputs): the first m rows then
use e = f(q) - P(t), and (14) holds for that error. The global layer uses this to hand over
intermediate targets smoothly; for a fixed goal dP = d2P = 0 and the law is exactly (26).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..base.codegen import CompiledFunction
from ..base.integrator import rk4_step
from ..model.index import JointLimitPenalty, performance_index
from ..model.robot_model import RobotModel


@dataclass(frozen=True)
class Gains:
    """Diagonal gains of (14): Lambda_V^I, Lambda_L^I (n - k values each), Lambda_L^II (k)."""

    lambda_v: np.ndarray
    lambda_l: np.ndarray
    lambda_ll: np.ndarray

    @classmethod
    def uniform(cls, model: RobotModel, lambda_v: float, lambda_l: float, lambda_ll: float = 1.0) -> "Gains":
        nk = model.n - model.k
        return cls(
            np.full(nk, float(lambda_v)), np.full(nk, float(lambda_l)), np.full(model.k, float(lambda_ll))
        )


class PlanningLaw:
    """Compiled numeric functions of the law for one robot model.

    Attributes (all :class:`CompiledFunction`):

    ``acceleration(q, q_dot, P, P_dot, P_ddot, lambda_v, lambda_l, lambda_ll, q_ddot_o) -> (q_ddot,)``
        law (26).
    ``rk4(same inputs, h, scale) -> (q_next, q_dot_next, q_ddot at the start)``
        one RK4 step of (26) (targets, gains and q_ddot_o held over the step); ``scale`` < 1
        scales the acceleration beyond q_ddot_c = N_dot eta (see ``_rk4_function``).
    ``acceleration_damped(same inputs) -> (q_ddot, K)``
        law (26) with a damped least-squares inverse of K = [E^I_q; A], and K itself: the
        planner's fallback where K is nearly singular (see ``Planner``).
    ``terms(q, q_dot, P, P_dot, P_ddot, lambda_ll, q_ddot_o) -> (q_ddot_free, G, E_dot, E)``
        the law split as q_ddot = q_ddot_free - G (lambda_v * E_dot + lambda_l * E), which is
        linear in the gains (used by the control scaling (31)); G = K^-1[:, :n-k].
    ``errors(q, q_dot, P, P_dot) -> (E^I, dE^I/dt, A q_dot, f(q), w(q), K = [E^I_q; A], I(q))``
        for monitoring: stop criterion, Lyapunov function (15), reports.
    ``kinematics(q) -> (f(q), j(q), A(q), N(q), projector 1 - A#A)``
    ``monitor(q, q_dot) -> (f(q), A q_dot, w(q))`` for reports, in one call
    ``actuated_lift(q) -> N N_act^-1``: constraint-consistent q_ddot from the actuated rows

    Collision points: ``collision_points(q) -> (P (L, 3), dP/dq)``, ``collision_points_only``,
    ``collision_vjp``; ``collision_body`` (L,) names their bodies and ``collision_radii`` (L,) (an
    array, m) the radii of the spheres they are the centres of (``RobotModel.collision_radii``):
    the clearance (20) is measured from those spheres' surfaces.
    """

    #: damping mu of the fallback inverse of [E^I_q; A] (``acceleration_damped``)
    DAMPING = 1e-2

    def __init__(self, model: RobotModel, penalty: JointLimitPenalty = JointLimitPenalty()):
        self.model = model
        n, m, k = model.n, model.m, model.k
        nk = n - k
        q, qd, qdd_o = ca.SX.sym("q", n), ca.SX.sym("q_dot", n), ca.SX.sym("q_ddot_o", n)
        target, target_d, target_dd = ca.SX.sym("P", m), ca.SX.sym("P_dot", m), ca.SX.sym("P_ddot", m)
        lam_v, lam_l, lam_ll = ca.SX.sym("lambda_v", nk), ca.SX.sym("lambda_l", nk), ca.SX.sym("lambda_ll", k)

        f = model.end_effector(q)
        j = ca.jacobian(f, q)
        A = model.pfaffian(q)
        J = ca.vertcat(j, A)
        free = list(model.free_columns)
        rest = [i for i in range(n) if i not in free]
        if len(rest) != m + k:
            raise ValueError(
                f"{type(model).__name__}: free_columns must leave m + k = {m + k} columns for J^R"
            )
        index = performance_index(model, q, penalty)
        index_q = ca.gradient(index, q)
        # transversality conditions (11)
        transversality = ca.mtimes(ca.solve(J[:, rest], J[:, free]).T, index_q[rest]) - index_q[free]
        e_task = f - target
        E = ca.vertcat(e_task, transversality)  # E^I of (12)-(13)
        E_q = ca.jacobian(E, q)
        E_dot = ca.jtimes(E, q, qd) - ca.vertcat(target_d, ca.SX.zeros(nk - m))
        # (dE^I_q/dt) q_dot, plus the target's acceleration for the first m rows
        E_q_dot_qd = ca.jtimes(ca.jtimes(E, q, qd), q, qd) - ca.vertcat(target_dd, ca.SX.zeros(nk - m))
        A_qd = ca.mtimes(A, qd)  # E^II
        A_dot_qd = ca.jtimes(A_qd, q, qd)
        K = ca.vertcat(E_q, A)
        projector = ca.SX.eye(n) - ca.mtimes(A.T, ca.solve(ca.mtimes(A, A.T), A))
        qdd_o_projected = ca.mtimes(projector, qdd_o)

        rhs = ca.vertcat(E_q_dot_qd + lam_v * E_dot + lam_l * E, A_dot_qd + lam_ll * A_qd)
        qdd = -ca.solve(K, rhs) + qdd_o_projected
        # near a singularity of K (a fold of the transversality conditions), the damped least
        # squares inverse (K^T K + mu^2 1)^-1 K^T keeps the accelerations bounded (|.| <= 1/(2 mu))
        damped_inv = ca.solve(ca.mtimes(K.T, K) + self.DAMPING**2 * ca.SX.eye(n), K.T)
        qdd_damped = -ca.mtimes(damped_inv, rhs) + qdd_o_projected
        rhs_free = ca.vertcat(E_q_dot_qd, A_dot_qd + lam_ll * A_qd)
        K_inv = ca.solve(K, ca.SX.eye(n))
        qdd_free = -ca.mtimes(K_inv, rhs_free) + qdd_o_projected
        G = K_inv[:, :nk]

        args = [q, qd, target, target_d, target_dd]
        self.acceleration = CompiledFunction(
            ca.Function(
                "mm_law",
                args + [lam_v, lam_l, lam_ll, qdd_o],
                [qdd],
                ["q", "q_dot", "P", "P_dot", "P_ddot", "lambda_v", "lambda_l", "lambda_ll", "q_ddot_o"],
                ["q_ddot"],
            )
        )
        self.acceleration_damped = CompiledFunction(
            ca.Function("mm_law_damped", args + [lam_v, lam_l, lam_ll, qdd_o], [qdd_damped, K])
        )
        self.terms = CompiledFunction(
            ca.Function("mm_law_terms", args + [lam_ll, qdd_o], [qdd_free, G, E_dot, E])
        )
        self.errors = CompiledFunction(
            ca.Function(
                "mm_errors", [q, qd, target, target_d], [E, E_dot, A_qd, f, model.manipulability(q), K, index]
            )
        )
        self.kinematics = CompiledFunction(
            ca.Function("mm_kinematics", [q], [f, j, A, model.null_space(q), projector])
        )
        # N(q) N_act(q)^-1: full accelerations from accelerations of the actuated coordinates
        actuated = [i for i in range(n) if np.any(model.input_matrix()[i] != 0)]
        N_full = model.null_space(q)
        self.actuated_lift = CompiledFunction(
            ca.Function("mm_actuated_lift", [q], [ca.mtimes(N_full, ca.inv(N_full[actuated, :]))])
        )
        self.monitor = CompiledFunction(
            ca.Function("mm_monitor", [q, qd], [f, A_qd, model.manipulability(q)])
        )
        # q_ddot = N eta_dot + N_dot eta: N_dot eta (eta = N^+ q_dot held constant) is the
        # acceleration that keeps A q_dot = 0 with eta_dot = 0 (used to scale accelerations)
        N = model.null_space(q)
        eta_const = ca.SX.sym("eta", N.shape[1])
        n_dot_eta = ca.jtimes(ca.mtimes(N, eta_const), q, qd)
        eta = ca.solve(ca.mtimes(N.T, N), ca.mtimes(N.T, qd))
        self.constraint_acceleration = CompiledFunction(
            ca.Function("mm_constraint_acc", [q, qd], [ca.substitute(n_dot_eta, eta_const, eta)])
        )
        self.rk4 = CompiledFunction(
            self._rk4_function(
                ca.Function("mm_law_f", args + [lam_v, lam_l, lam_ll, qdd_o], [qdd]),
                self.constraint_acceleration.function,
                n,
                m,
                nk,
                k,
            )
        )
        geometry = model.collision_geometry(q)
        self.collision_body = geometry.body
        points = geometry.points
        self.collision_points = CompiledFunction(
            ca.Function("mm_collision_points", [q], [points, ca.jacobian(ca.vec(points.T), q)])
        )
        self.n_collision_points = points.shape[0]
        # radii r_l of the collision points' spheres: clearance (20) is c = S(P_l) - r_l - delta
        radii = np.asarray(model.collision_radii(), dtype=float).reshape(-1)
        if radii.shape != (self.n_collision_points,) or not np.all(np.isfinite(radii)) or np.any(radii < 0):
            raise ValueError(
                f"{type(model).__name__}.collision_radii() must give {self.n_collision_points} finite "
                f"radii >= 0, got {radii.tolist()}"
            )
        self.collision_radii = radii
        self.collision_radii.setflags(write=False)
        # for the compiled obstacle kernel: the points alone, and J^T g by reverse-mode AD
        forces = ca.SX.sym("g", 3, points.shape[0])
        self.collision_points_only = CompiledFunction(ca.Function("mm_points", [q], [points]))
        self.collision_vjp = CompiledFunction(
            ca.Function("mm_points_vjp", [q, forces], [ca.jtimes(ca.vec(points.T), q, ca.vec(forces), True)])
        )

    @staticmethod
    def _rk4_function(
        acceleration: ca.Function, constraint_acceleration: ca.Function, n: int, m: int, nk: int, k: int
    ) -> ca.Function:
        """One RK4 step of (26) with the targets, gains and q_ddot_o held: the four
        evaluations of the law in one generated function (as ``integrator.rk4_step``).

        ``scale`` s in [0, 1] integrates q_ddot_c + s (q_ddot - q_ddot_c) instead, with
        q_ddot_c = N_dot eta the acceleration that only keeps the constraints (the planner's
        scaling to the control limits); s = 1 is the law itself."""
        q, qd = ca.MX.sym("q", n), ca.MX.sym("q_dot", n)
        P, Pd, Pdd = ca.MX.sym("P", m), ca.MX.sym("P_dot", m), ca.MX.sym("P_ddot", m)
        lv, ll, lll, qo = (
            ca.MX.sym("lambda_v", nk),
            ca.MX.sym("lambda_l", nk),
            ca.MX.sym("lambda_ll", k),
            ca.MX.sym("q_ddot_o", n),
        )
        h, scale = ca.MX.sym("h"), ca.MX.sym("scale")

        def a(qq, vv):
            base = constraint_acceleration(qq, vv)
            return base + scale * (acceleration(qq, vv, P, Pd, Pdd, lv, ll, lll, qo) - base)

        q_next, qd_next, a1 = rk4_step(a, q, qd, h)  # the same scheme, on MX symbols
        return ca.Function(
            "mm_law_rk4", [q, qd, P, Pd, Pdd, lv, ll, lll, qo, h, scale], [q_next, qd_next, a1]
        )

    def points_vjp(self, q: np.ndarray, forces: np.ndarray) -> np.ndarray:
        """sum_l (dP_l/dq)^T forces_l for per-point vectors ``forces`` (L, 3): exact, no Jacobian."""
        return self.collision_vjp(q, forces.reshape(-1))[0]  # (L, 3) C order = vec of the 3 x L input

    def points_and_jacobians(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Collision points P_l(q) (L, 3) and their Jacobians dP_l/dq (L, 3, n)."""
        points, jac = self.collision_points(q)
        return points, jac.reshape(self.n_collision_points, 3, self.model.n)
