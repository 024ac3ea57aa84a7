"""A simulated mobile manipulator (no ROS): the "true robot" the planner drives.

The plant integrates the dynamics (8) in the reduced coordinates of ``core/sim/dynamics.py``:
state (q, eta), q_dot = N(q) eta, so the nonholonomic constraints A(q) q_dot = 0 hold by
construction (to rounding), and

    eta_dot = (N^T M N)^{-1} (N^T B u - N^T M N_dot eta - N^T F - N^T D(q_dot, t)).

Integration: classical fixed-step RK4. :meth:`Plant.step` holds u constant over the whole
call (zero-order hold) and splits ``duration_s`` into ceil(duration_s / step_s) equal
sub-steps (exactly ``step_s`` when the duration is a multiple of it). One RK4 sub-step is one
generated-C call (``core/base/codegen.py``).

The plant never runs away (issue "Bad input and faults"):

* **end stops** at the model's joint limits q_min/q_max, for every limited coordinate whose
  velocity is one reduced velocity (q_dot_i = +-eta_j; the arm joints of the paper robot, which
  the constraints A do not involve): an inelastic stop, the position is clamped to the limit
  and the velocity component into the stop set to zero, after every RK4 sub-step in which the
  joint would pass it (q_dot = N(q) eta is recomputed, so A(q) q_dot = 0 still holds);
* **torques saturate** at the control limits (``saturate=True``) and, in every case, at the
  actuators' physical ceiling of ``max_control_ratio`` (10) times those limits: a case that
  records violations (simulation 1) still cannot apply 1e300 N m;
* a **non-finite** control, a non-finite state or a speed beyond ``max_speed`` (1000 m/s or
  rad/s) raise a :class:`PlantFault` subclass that the runner turns into the state ``fault``.

The disturbance D of the paper's simulation 3 (Sec. 4, "real case") enters the left-hand
side of (8) like F; see :class:`Disturbance`. Measurement noise is optional and seeded.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from typing import Sequence

import casadi as ca
import numpy as np

from ..base.codegen import CompiledFunction
from .dynamics import Dynamics
from ..model.robot_model import RobotModel


class PlantFault(RuntimeError):
    """The simulated plant cannot go on; the message says why (the run ends ``fault``)."""


class PlantInputFault(PlantFault, ValueError):
    """A control the plant cannot apply (wrong size, not finite)."""


class PlantDiverged(PlantFault, FloatingPointError):
    """The state became non-finite or faster than any real robot moves."""


def actuated_mask(model: RobotModel) -> np.ndarray:
    """1.0 for coordinates driven by an actuator (a nonzero row of B), else 0.0."""
    B = np.asarray(model.input_matrix(), dtype=float)
    return (np.abs(B).sum(axis=1) > 0).astype(float)


@dataclass(frozen=True)
class Disturbance:
    """D(q_dot, t) of the paper's simulation 3, a generalised force on the LHS of (8):

        D = mask * (c1 q_dot + c2 smooth_sign(q_dot)) + cos(w t) * (a_i sin(t + p_i))_i,
        smooth_sign(v) = tanh(v / v_eps),

    with, for the paper's robot (q = x_c, y_c, theta, phi_1, phi_2, q_1, q_2, q_3),
    a = (0, 0, 0, 0.2, 0.2, 10, 50, 10), p = (0, 0, 0, 0, pi/6, pi/3, pi/4, pi/2), w = 25.

    The paper gives no values for the viscous and Coulomb coefficients c1, c2. Defaults here:
    c1 = 0.5 (N m s/rad on wheels and revolute joints, N s/m on the prismatic joint) and
    c2 = 0.5 (N m, resp. N): a few percent of the control limits (25 N m wheels, 30 N m
    joint 1, 20 N m joint 3, 450 N prismatic), i.e. a mild mismatch that the planner's
    margin ("rounded down gains") should absorb. Either may be a scalar or an (n,) vector.
    ``sign`` is replaced by tanh(v / v_eps) (v_eps = 0.01 rad/s or m/s) so the RK4 plant
    stays smooth. The friction part acts only where ``mask`` is 1: the plant passes
    :func:`actuated_mask` (wheels and arm joints; x, y, theta get none, they are not
    joints). The time term is applied along the generalised coordinates as printed in the
    paper (its q3 entry is a generalised force along +q3, i.e. it changes the joint-3
    control of the paper's convention by the opposite sign, see ``msg_docs/controls.md``).
    """

    c1: float | Sequence[float] = 0.5
    c2: float | Sequence[float] = 0.5
    v_eps: float = 0.01
    carrier_rad_s: float = 25.0
    amplitudes: tuple[float, ...] = (0.0, 0.0, 0.0, 0.2, 0.2, 10.0, 50.0, 10.0)
    phases: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, math.pi / 6, math.pi / 3, math.pi / 4, math.pi / 2)

    def _vectors(self, n: int, mask):
        c1 = np.broadcast_to(np.asarray(self.c1, dtype=float), (n,))
        c2 = np.broadcast_to(np.asarray(self.c2, dtype=float), (n,))
        amp, ph = np.asarray(self.amplitudes, dtype=float), np.asarray(self.phases, dtype=float)
        if amp.shape != (n,) or ph.shape != (n,):
            raise ValueError(f"Disturbance: amplitudes/phases need {n} entries")
        m = np.ones(n) if mask is None else np.asarray(mask, dtype=float)
        return c1 * m, c2 * m, amp, ph

    def __call__(self, q_dot, t_s: float, mask=None) -> np.ndarray:
        """Numeric D (n,) at velocity ``q_dot`` and time ``t_s``."""
        q_dot = np.asarray(q_dot, dtype=float)
        c1, c2, amp, ph = self._vectors(q_dot.size, mask)
        return (
            c1 * q_dot
            + c2 * np.tanh(q_dot / self.v_eps)
            + math.cos(self.carrier_rad_s * t_s) * amp * np.sin(t_s + ph)
        )

    def sx(self, q_dot, t, mask=None):
        """The same D as a CasADi expression (``q_dot`` (n,) and ``t`` scalar SX/MX)."""
        c1, c2, amp, ph = self._vectors(q_dot.shape[0], mask)
        return (
            ca.DM(c1) * q_dot
            + ca.DM(c2) * ca.tanh(q_dot / self.v_eps)
            + ca.cos(self.carrier_rad_s * t) * ca.DM(amp) * ca.sin(t + ca.DM(ph))
        )


@dataclass(frozen=True)
class MeasurementNoise:
    """Additive zero-mean Gaussian noise on the measured q and q_dot (scalar or (n,) std)."""

    position_std: float | Sequence[float] = 0.0
    velocity_std: float | Sequence[float] = 0.0
    seed: int | None = 0


@dataclass(frozen=True)
class PlantState:
    q: np.ndarray  # (n,) generalised coordinates
    q_dot: np.ndarray  # (n,) = N(q) eta, satisfies A(q) q_dot = 0
    eta: np.ndarray  # (n-k,) reduced velocities
    t_s: float  # simulated time


class StepChecks:
    """What both plants check before and after they integrate u (needs ``nu``, ``u_min``,
    ``u_max``, ``u_ceiling_min``, ``u_ceiling_max``, ``saturate``, ``step_s``, ``clip_count``,
    ``max_speed`` and ``model``)."""

    def saturate_controls(self, u) -> tuple[np.ndarray, np.ndarray]:
        """(u clipped to [u_min, u_max], mask of the clipped entries)."""
        u = np.asarray(u, dtype=float)
        clipped = np.minimum(np.maximum(u, self.u_min), self.u_max)
        return clipped, clipped != u

    def _take_controls(self, u) -> np.ndarray:
        """u checked (:class:`PlantInputFault`), clipped if ``saturate`` (counted) and held within
        the ceilings: the u that is applied."""
        try:
            u = np.array(u, dtype=float).reshape(-1)
        except (TypeError, ValueError, OverflowError):
            raise PlantInputFault(f"u must be {self.nu} finite values") from None
        if u.size != self.nu or not math.isfinite(u.sum()):
            raise PlantInputFault(
                f"u must be {self.nu} finite values, got {np.array2string(u[:8], precision=4)}"
            )
        if self.saturate:
            u, self.last_clipped = self.saturate_controls(u)
            self.clip_count += int(self.last_clipped.any())
        else:
            self.last_clipped = np.zeros(self.nu, dtype=bool)
        u = np.minimum(np.maximum(u, self.u_ceiling_min), self.u_ceiling_max)
        self.last_u_applied = u
        return u

    def _substeps(self, duration_s: float | None) -> tuple[float, int]:
        """(duration, number of integration steps) of a step of ``duration_s`` (default one
        ``step_s``); no step for a zero duration."""
        duration = self.step_s if duration_s is None else float(duration_s)
        if duration < 0:
            raise ValueError("duration_s must be >= 0")
        if duration == 0:
            return 0.0, 0
        return duration, max(1, math.ceil(duration / self.step_s - 1e-9))

    def _check_state(self, finite: bool, q_dot: np.ndarray, t_s: float) -> None:
        """:class:`PlantDiverged` if the state at ``t_s`` is not ``finite`` or a speed in ``q_dot``
        is beyond ``max_speed``."""
        if not finite:
            raise PlantDiverged(f"plant state is not finite at t = {t_s:.4g} s")
        speed = float(np.max(np.abs(q_dot)))
        if speed > self.max_speed:
            i = int(np.argmax(np.abs(q_dot)))
            raise PlantDiverged(
                f"plant diverged at t = {t_s:.4g} s: speed of "
                f"{self.model.joint_names[i]} {q_dot[i]:.3g} beyond {self.max_speed:g}"
            )


class Plant(StepChecks):
    """Fixed-step RK4 simulation of (8) with optional disturbance, noise and saturation.

    ``Plant(model, dynamics, step_s=0.001, disturbance=None, noise=None, saturate=True)``;
    ``reset(q, eta=None)``; ``step(u, duration_s)`` -> :class:`PlantState`; ``state``;
    ``measure()`` -> (q, q_dot). With ``saturate`` the applied u is clipped to
    [u_min, u_max] of the model (last guard); ``last_clipped`` is the per-actuator mask of
    the latest step, ``clip_count`` counts steps that clipped, ``last_u_applied`` the u used.
    """

    def __init__(
        self,
        model: RobotModel,
        dynamics: Dynamics | None = None,
        step_s: float = 0.001,
        disturbance: Disturbance | None = None,
        noise: MeasurementNoise | None = None,
        saturate: bool = True,
        compile_c: bool = True,
        end_stops: bool = True,
        max_control_ratio: float = 10.0,
        max_speed: float = 1e3,
    ):
        if not step_s > 0 or not math.isfinite(step_s):
            raise ValueError(f"step_s must be positive, got {step_s!r}")
        self.max_speed = float(max_speed)
        self.model = model
        self.dynamics = dynamics if dynamics is not None else Dynamics(model)
        self.step_s = float(step_s)
        self.disturbance = disturbance
        self.noise = noise
        self.saturate = saturate
        self.n, self.nu = model.n, model.n - model.k
        self.u_min = np.asarray(model.u_min, dtype=float)
        self.u_max = np.asarray(model.u_max, dtype=float)
        self.mask = actuated_mask(model)
        # the actuators' physical ceiling, whatever ``saturate`` says
        ratio = float(max_control_ratio)
        self.u_ceiling_min = np.where(
            self.u_min < 0, ratio * self.u_min, self.u_min - (ratio - 1) * (self.u_max - self.u_min)
        )
        self.u_ceiling_max = np.where(
            self.u_max > 0, ratio * self.u_max, self.u_max + (ratio - 1) * (self.u_max - self.u_min)
        )
        self._compile_c = compile_c
        self._kernels = self._build_rk4()
        self._p = np.zeros(self.nu + 1)
        self._p_rest = np.zeros(self.nu + 1)
        self.stops = self._end_stops() if end_stops else ()
        self.stop_count = 0  # RK4 sub-steps in which an end stop acted
        self.last_clipped = np.zeros(self.nu, dtype=bool)
        self.last_u_applied = np.zeros(self.nu)
        self.clip_count = 0
        self.reset(np.zeros(self.n))

    def _end_stops(self) -> tuple[tuple[int, int, float, float, float], ...]:
        """(i, j, q_min_i, q_max_i, s) for each limited coordinate i with q_dot_i = s eta_j
        (a row of N(q) that is +-e_j at any q: checked at three random configurations)."""
        dyn = self.dynamics
        N_fn = ca.Function("plant_null_space", [dyn.q], [dyn.N_sx])
        rng = np.random.default_rng(0)
        samples = [np.asarray(N_fn(rng.uniform(-1.0, 1.0, self.n))) for _ in range(3)]
        stops = []
        lo_all, hi_all = np.asarray(self.model.q_min, dtype=float), np.asarray(self.model.q_max, dtype=float)
        for i in range(self.n):
            if not (np.isfinite(lo_all[i]) or np.isfinite(hi_all[i])):
                continue
            row = samples[0][i]
            j = int(np.argmax(np.abs(row)))
            s = float(np.sign(row[j]))
            unit = np.zeros(self.nu)
            unit[j] = s
            if s != 0 and all(np.allclose(N[i], unit, atol=1e-12) for N in samples):
                stops.append((i, j, float(lo_all[i]), float(hi_all[i]), s))
        return tuple(stops)

    #: sub-step counts of the generated RK4 kernels (a call runs `count` sub-steps in C)
    CHUNKS = (100, 10, 5, 1)

    def _build_rk4(self) -> dict[int, CompiledFunction]:
        """One RK4 sub-step G(x, p) -> x+ on the packed state x = (q, eta, t), p = (u, h),
        and kernels that run K sub-steps in one C call; they also return q_dot = N(q) eta."""
        dyn = self.dynamics
        n, nu = self.n, self.nu
        q, eta, u = dyn.q, dyn.eta, dyn.u
        t = ca.SX.sym("t")
        q_dot = dyn.N_sx @ eta
        d = self.disturbance.sx(q_dot, t, self.mask) if self.disturbance is not None else ca.SX.zeros(n)
        qd, ed = dyn.reduced_rhs_function(q, eta, u, d)
        tag = "d" if self.disturbance is not None else "nd"
        if self.disturbance is not None:  # distinct names for distinct disturbance parameters
            tag += hashlib.sha1(repr(self.disturbance).encode()).hexdigest()[:8]
        rhs = ca.Function(f"{dyn._prefix}_plant_rhs_{tag}", [q, eta, u, t], [qd, ed])
        X, P = ca.MX.sym("x", n + nu + 1), ca.MX.sym("p", nu + 1)
        Q, E, T, U, H = X[:n], X[n : n + nu], X[n + nu], P[:nu], P[nu]
        k1q, k1e = rhs(Q, E, U, T)
        k2q, k2e = rhs(Q + H / 2 * k1q, E + H / 2 * k1e, U, T + H / 2)
        k3q, k3e = rhs(Q + H / 2 * k2q, E + H / 2 * k2e, U, T + H / 2)
        k4q, k4e = rhs(Q + H * k3q, E + H * k3e, U, T + H)
        G = ca.Function(
            f"{dyn._prefix}_plant_rk4_{tag}",
            [X, P],
            [
                ca.vertcat(
                    Q + H / 6 * (k1q + 2 * k2q + 2 * k3q + k4q),
                    E + H / 6 * (k1e + 2 * k2e + 2 * k3e + k4e),
                    T + H,
                )
            ],
        )
        N_fn = ca.Function(f"{dyn._prefix}_null_space", [q], [dyn.N_sx])
        kernels = {}
        for K in self.CHUNKS:
            x = X
            for _ in range(K):
                x = G(x, P)
            kernels[K] = CompiledFunction(
                ca.Function(f"{dyn._prefix}_plant_rk4x{K}_{tag}", [X, P], [x, N_fn(x[:n]) @ x[n : n + nu]]),
                compile_c=self._compile_c,
            )
        return kernels

    # --- state -----------------------------------------------------------------------------
    def reset(self, q, eta=None, t_s: float = 0.0) -> PlantState:
        """Set the state (eta defaults to zeros: at rest) and re-seed the measurement noise."""
        q = np.array(q, dtype=float).reshape(-1)
        if q.size != self.n:
            raise ValueError(f"q needs {self.n} entries")
        eta = np.zeros(self.nu) if eta is None else np.array(eta, dtype=float).reshape(-1)
        if eta.size != self.nu:
            raise ValueError(f"eta needs {self.nu} entries")
        self._x = np.concatenate([q, eta, [float(t_s)]])
        self._t = float(t_s)
        self._x, self._q_dot = self._kernels[1](self._x, np.zeros(self.nu + 1))  # h = 0: q_dot only
        self._rng = np.random.default_rng(self.noise.seed) if self.noise is not None else None
        return self.state

    @property
    def state(self) -> PlantState:
        n = self.n
        return PlantState(self._x[:n].copy(), self._q_dot.copy(), self._x[n : n + self.nu].copy(), self._t)

    @property
    def t_s(self) -> float:
        return self._t

    # --- simulation ------------------------------------------------------------------------
    def step(self, u, duration_s: float | None = None) -> PlantState:
        """Apply u (held constant) for ``duration_s`` (default one ``step_s``); new true state."""
        u = self._take_controls(u)
        duration, count = self._substeps(duration_s)
        if count == 0:
            return self.state
        p = self._p
        p[: self.nu] = u
        p[self.nu] = duration / count
        x, q_dot = self._advance(self._x, self._q_dot, p, count)
        if self.stops and self._beyond_stop(x):
            # a joint would pass its stop during this call: again, one sub-step at a time
            x, q_dot = self._advance_with_stops(self._x, self._q_dot, p, count)
        self._check_state(math.isfinite(x.sum()) and math.isfinite(q_dot.sum()), q_dot, self._t + duration)
        self._t += duration
        x[-1] = self._t
        self._x, self._q_dot = x, q_dot
        return self.state

    def _advance(self, x, q_dot, p, count: int):
        for K in self.CHUNKS:
            kernel = self._kernels[K]
            for _ in range(count // K):
                x, q_dot = kernel(x, p)
            count %= K
        return x, q_dot

    def _beyond_stop(self, x) -> bool:
        return any(not lo <= x[i] <= hi for i, _, lo, hi, _ in self.stops)

    def _advance_with_stops(self, x, q_dot, p, count: int):
        kernel, n = self._kernels[1], self.n
        for _ in range(count):
            x, q_dot = kernel(x, p)
            hit = False
            for i, j, lo, hi, s in self.stops:
                v = s * x[n + j]  # q_dot_i
                if x[i] < lo or (x[i] == lo and v < 0):
                    x[i], hit = lo, True
                    if v < 0:
                        x[n + j] = 0.0
                elif x[i] > hi or (x[i] == hi and v > 0):
                    x[i], hit = hi, True
                    if v > 0:
                        x[n + j] = 0.0
            if hit:
                self.stop_count += 1
                self._p_rest[: self.nu] = p[: self.nu]
                x, q_dot = kernel(x, self._p_rest)  # h = 0: q_dot = N(q) eta of the clamped state
        return x, q_dot

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, q_dot) as a sensor would report them: true state plus the optional noise."""
        q, q_dot = self._x[: self.n].copy(), self._q_dot.copy()
        if self._rng is not None:
            q = q + self._rng.normal(0.0, 1.0, self.n) * np.asarray(self.noise.position_std, dtype=float)
            q_dot = q_dot + self._rng.normal(0.0, 1.0, self.n) * np.asarray(
                self.noise.velocity_std, dtype=float
            )
        return q, q_dot
