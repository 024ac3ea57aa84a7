"""Lagrangian dynamics (8) and its constraint-free form (29) for any :class:`RobotModel`.

From the model's kinetic energy T(q, q_dot), potential energy V(q) and nominal friction,
this module builds, symbolically (CasADi ``SX``), the terms of the paper's eq. (8)

    M(q) q_ddot + F(q, q_dot) + A^T(q) lambda = B u,

    M(q)       = d^2 T / d q_dot^2                                  (inertia matrix)
    F(q, q_dot) = [d/dt(dT/dq_dot) - M q_ddot] - dT/dq + dV/dq + friction(q_dot)
               = (dT/dq_dot)_q q_dot - dT/dq + dV/dq + friction(q_dot),

and, with the null-space matrix N(q) of (27)-(28) (A N = 0),

    u = N^# (M q_ddot + F),   N^# = (N^T B)^{-1} N^T                (29)

the controls that realise a given constraint-consistent motion (q, q_dot, q_ddot).

For simulation the Lagrange multipliers are eliminated in the reduced coordinates
eta (q_dot = N(q) eta, so q_ddot = N eta_dot + N_dot eta):

    eta_dot = (N^T M N)^{-1} (N^T B u - N^T M N_dot eta - N^T F - N^T D),

where N_dot eta = d(N(q) eta)/dq * q_dot with eta held constant, and D(q, q_dot, t) is an
extra generalised force on the left-hand side of (8) (the disturbance of the paper's
simulation 3, see ``core/sim/plant.py``). The constraints A q_dot = 0 then hold by construction.

All numeric entry points are compiled C (``core/base/codegen.py``); their CasADi functions are
built lazily on first use, so code that only needs the symbolic pieces (e.g. the control
scaling (31)) pays no compile time.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..base.codegen import CompiledFunction
from ..model.robot_model import RobotModel


class Dynamics:
    """Symbolic and compiled dynamics (8)/(29) of a :class:`RobotModel`.

    Symbolic attributes (CasADi ``SX``, functions of the symbols ``q``, ``q_dot``,
    ``q_ddot``, ``eta``, ``u``, ``d``):

    ``q, q_dot, q_ddot``   (n,) symbols; ``eta`` (n-k,), ``u`` (n-k,), ``d`` (n,) symbols
    ``T_sx, V_sx``         kinetic and potential energy
    ``M_sx``               (n, n) inertia matrix
    ``C_sx``               Coriolis/centrifugal vector (dT/dq_dot)_q q_dot - dT/dq
    ``G_sx``               gravity vector dV/dq
    ``friction_sx``        the model's nominal friction (zeros if ``include_friction`` is False)
    ``F_sx``               C + G + friction, the F of (8)
    ``N_sx``               N(q), (n, n-k)
    ``B``                  numpy (n, n-k) input matrix
    ``NtB_inv_sx``         (N^T B)^{-1}
    ``N_pinv_sx``          N^# = (N^T B)^{-1} N^T, (n-k, n)
    ``NpinvM_sx``          N^# M  (multiplies q_ddot in (30))
    ``NpinvF_sx``          N^# F  (the velocity-dependent part of (30))
    ``u_sx``               N^# (M q_ddot + F), the controls (29)
    ``Mr_sx``              N^T M N, the reduced inertia matrix
    ``Ndot_eta_sx``        N_dot eta (eta constant, q_dot = N eta)
    ``eta_dot_sx``         reduced-coordinate acceleration (function of q, eta, u, d)

    ``reduced_rhs_function`` is the CasADi ``Function`` (q, eta, u, d) -> (q_dot, eta_dot),
    callable with SX/MX arguments to compose integrators (``core/sim/plant.py`` does).

    Compiled numeric methods: :meth:`mass_matrix`, :meth:`bias`, :meth:`controls`,
    :meth:`energy`, :meth:`reduced_rhs`, :meth:`eta_from_q_dot`.
    """

    def __init__(self, model: RobotModel, include_friction: bool = True, compile_c: bool = True):
        self.model = model
        self.include_friction = include_friction
        self.compile_c = compile_c
        n, nu = model.n, model.n - model.k
        self.n, self.nu = n, nu
        self._prefix = f"{type(model).__name__.lower()}_dyn{'' if include_friction else '_nf'}"

        q = self.q = ca.SX.sym("q", n)
        q_dot = self.q_dot = ca.SX.sym("q_dot", n)
        q_ddot = self.q_ddot = ca.SX.sym("q_ddot", n)
        eta = self.eta = ca.SX.sym("eta", nu)
        u = self.u = ca.SX.sym("u", nu)
        d = self.d = ca.SX.sym("d", n)

        # --- (8) -------------------------------------------------------------------------
        self.T_sx = model.kinetic_energy(q, q_dot)
        self.V_sx = model.potential_energy(q)
        dT_dqdot = ca.gradient(self.T_sx, q_dot)
        self.M_sx = ca.jacobian(dT_dqdot, q_dot)
        # d/dt(dT/dq_dot) = M q_ddot + (d(dT/dq_dot)/dq) q_dot
        self.C_sx = ca.jtimes(dT_dqdot, q, q_dot) - ca.gradient(self.T_sx, q)
        self.G_sx = ca.gradient(self.V_sx, q)
        self.friction_sx = ca.SX(model.friction(q_dot)) if include_friction else ca.SX.zeros(n)
        self.F_sx = self.C_sx + self.G_sx + self.friction_sx

        # --- (29) ------------------------------------------------------------------------
        self.B = np.asarray(model.input_matrix(), dtype=float)
        self.N_sx = ca.SX(model.null_space(q))
        NtB = self.N_sx.T @ ca.SX(self.B)
        if not ca.depends_on(NtB, q):
            # constant (the paper's case): invert numerically, keeps the expressions small
            self.NtB_inv_sx = ca.SX(np.linalg.inv(np.array(ca.evalf(NtB))))
        else:
            self.NtB_inv_sx = ca.solve(NtB, ca.SX.eye(nu))
        self.N_pinv_sx = self.NtB_inv_sx @ self.N_sx.T
        self.NpinvM_sx = self.N_pinv_sx @ self.M_sx
        self.NpinvF_sx = self.N_pinv_sx @ self.F_sx
        self.u_sx = self.NpinvM_sx @ q_ddot + self.NpinvF_sx

        # --- reduced coordinates ---------------------------------------------------------
        q_dot_eta = self.N_sx @ eta
        subs = lambda expr: ca.substitute(expr, q_dot, q_dot_eta)  # noqa: E731
        self.Mr_sx = self.N_sx.T @ self.M_sx @ self.N_sx
        self.Ndot_eta_sx = ca.jtimes(q_dot_eta, q, q_dot_eta)
        rhs = (
            self.N_sx.T @ (ca.SX(self.B) @ u)
            - self.N_sx.T @ (self.M_sx @ self.Ndot_eta_sx)
            - self.N_sx.T @ subs(self.F_sx)
            - self.N_sx.T @ d
        )
        self.eta_dot_sx = ca.solve(self.Mr_sx, rhs)
        self.reduced_rhs_function = ca.Function(
            f"{self._prefix}_rhs",
            [q, eta, u, d],
            [q_dot_eta, self.eta_dot_sx],
            ["q", "eta", "u", "d"],
            ["q_dot", "eta_dot"],
        )

        self._compiled: dict[str, CompiledFunction] = {}

    # --- compiled functions ----------------------------------------------------------------
    def _function(self, name: str) -> CompiledFunction:
        f = self._compiled.get(name)
        if f is None:
            q, q_dot, q_ddot = self.q, self.q_dot, self.q_ddot
            full = f"{self._prefix}_{name}"
            if name == "mass_matrix":
                fn = ca.Function(full, [q], [self.M_sx])
            elif name == "bias":
                fn = ca.Function(full, [q, q_dot], [self.F_sx])
            elif name == "controls":
                fn = ca.Function(full, [q, q_dot, q_ddot], [self.u_sx])
            elif name == "control_map":
                fn = ca.Function(full, [q, q_dot], [self.NpinvM_sx, self.NpinvF_sx])
            elif name == "energy":
                fn = ca.Function(full, [q, q_dot], [self.T_sx + self.V_sx, self.T_sx, self.V_sx])
            elif name == "reduced_rhs":
                fn = self.reduced_rhs_function
            elif name == "eta_from_q_dot":
                N = self.N_sx
                fn = ca.Function(full, [q, q_dot], [ca.solve(N.T @ N, N.T @ q_dot)])
            else:  # pragma: no cover
                raise KeyError(name)
            f = self._compiled[name] = CompiledFunction(fn, compile_c=self.compile_c)
        return f

    def compile_all(self) -> None:
        """Build every compiled function now (otherwise each is built on first use)."""
        for name in ("mass_matrix", "bias", "controls", "energy", "reduced_rhs", "eta_from_q_dot"):
            self._function(name)

    def mass_matrix(self, q) -> np.ndarray:
        """M(q), (n, n)."""
        return self._function("mass_matrix")(q)[0]

    def bias(self, q, q_dot) -> np.ndarray:
        """F(q, q_dot) of (8): Coriolis/centrifugal + gravity + nominal friction, (n,)."""
        return self._function("bias")(q, q_dot)[0]

    def control_map(self, q, q_dot) -> tuple[np.ndarray, np.ndarray]:
        """(N^# M, N^# F) of (29)-(30): u = N^# M q_ddot + N^# F, affine in q_ddot."""
        return self._function("control_map")(q, q_dot)

    def controls(self, q, q_dot, q_ddot) -> np.ndarray:
        """u = (N^T B)^{-1} N^T (M q_ddot + F), eq. (29), (n-k,), paper sign convention."""
        return self._function("controls")(q, q_dot, q_ddot)[0]

    @staticmethod
    def affine_controls(control_map, q_ddot) -> np.ndarray:
        """(29) from its affine form ``control_map`` = (N^# M, N^# F) at (q, q_dot) (see
        :meth:`control_map`): u = N^# M q_ddot + N^# F, the same u as :meth:`controls`, for
        callers that evaluate several accelerations at one state."""
        NM, NF = control_map
        return NM @ q_ddot + NF

    def energy(self, q, q_dot) -> float:
        """Total mechanical energy T + V [J]."""
        return float(self._function("energy")(q, q_dot)[0][0])

    def energies(self, q, q_dot) -> tuple[float, float, float]:
        """(T + V, T, V) [J]."""
        e, t, v = self._function("energy")(q, q_dot)
        return float(e[0]), float(t[0]), float(v[0])

    def reduced_rhs(self, q, eta, u, d=None) -> tuple[np.ndarray, np.ndarray]:
        """(q_dot, eta_dot) of the reduced model; ``d`` is the generalised disturbance D (n,)."""
        if d is None:
            d = np.zeros(self.n)
        return self._function("reduced_rhs")(q, eta, u, d)

    def eta_from_q_dot(self, q, q_dot) -> np.ndarray:
        """Least-squares eta with N(q) eta = q_dot (exact when A(q) q_dot = 0)."""
        return self._function("eta_from_q_dot")(q, q_dot)[0]
