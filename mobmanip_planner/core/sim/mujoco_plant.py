"""MuJoCo as the plant (``engine: mujoco``): the robot of ``core/sim/mujoco_model.py``, integrated by
MuJoCo, behind the interface of :class:`~.plant.Plant` (``reset``, ``step(u, duration_s)``,
``measure``, ``state``).

MuJoCo computes the rigid-body dynamics from the URDF (M(q) and the bias forces
C(q, q_dot) q_dot + G(q); ``test/test_mujoco_dynamics.py`` checks them against (8)) and integrates
them (``mj_step``, MuJoCo's RK4). What MuJoCo has no element for is the platform's nonholonomic
rolling constraints A(q) q_dot = 0 (MuJoCo's equality constraints are holonomic). They enter as
generalised forces ``qfrc_applied`` computed at **every RK4 stage** (``mjcb_control``, called
inside ``mj_forward`` after M and the bias forces and before the accelerations):

    f = B u - D(q_dot, t) - friction(q_dot),
    M q_ddot + bias + A^T lambda = f,     A q_ddot = -A_dot q_dot - k A q_dot,
    lambda = (A M^-1 A^T)^-1 (A M^-1 (f - bias) + A_dot q_dot + k A q_dot),
    qfrc_applied = f - A^T lambda,

i.e. the Lagrange multipliers of (8) (the constraint forces of ideal rolling wheels), with a
Baumgarte term k A q_dot (``stabilization_1_s``, default 20 1/s) that pulls the rounding and
integration drift of the constraint back to zero. ``max_constraint_residual`` is the largest
|A(q) q_dot| seen after any MuJoCo step (``test/test_mujoco_plant.py`` measures it).

As the built-in plant: u is held constant over a call (zero-order hold), ``duration_s`` split
into ceil(duration_s / step_s) equal MuJoCo steps; torques saturate at the control limits
(``saturate``) and always at ``max_control_ratio`` times them; the joints that the constraints do
not involve (the arm) stop inelastically at their limits (``end_stops``); a non-finite control
or state, or a speed beyond ``max_speed``, raise the :class:`~.plant.PlantFault` subclasses;
the disturbance D of simulation 3 and measurement noise are the same objects.

``mjcb_control`` is one callback per process: :meth:`MujocoPlant.step` sets it for the duration of
its MuJoCo steps and clears it after, so plants must not step in two threads at once (the plant
node and the offline runner step from one thread).

The MuJoCo model has no contacts (``core/sim/mujoco_model.py``): the robot's mass
properties, its joints and MuJoCo's integrator are what differs from the hand-written plant.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..model.robot_model import RobotModel
from .plant import (
    StepChecks,
    Disturbance,
    MeasurementNoise,
    PlantState,
    actuated_mask,
)

ENGINES = ("builtin", "mujoco")


def robot_urdf_for_mujoco(model: RobotModel) -> tuple[str, float]:
    """(URDF text, gravity m/s^2) of a model as MuJoCo must read it: a URDF robot's URDF with its
    held joints fixed at their held values (what its dynamics compute with), else the paper
    robot's generated URDF."""
    text = getattr(model, "dynamics_urdf_text", None)
    if text is not None:
        return text, float(model.robot_file.gravity_m_s2)
    from ..model.paper_urdf import paper_robot_urdf
    from ..model.paper_robot import GRAVITY_M_S2

    return paper_robot_urdf(getattr(model, "params", None)), GRAVITY_M_S2


def _ceilings(u_min: np.ndarray, u_max: np.ndarray, ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """The actuators' physical ceiling (as :class:`~.plant.Plant`): ``ratio`` times the limits."""
    low = np.where(u_min < 0, ratio * u_min, u_min - (ratio - 1) * (u_max - u_min))
    high = np.where(u_max > 0, ratio * u_max, u_max + (ratio - 1) * (u_max - u_min))
    return low, high


class MujocoPlant(StepChecks):
    """The robot integrated by MuJoCo, with the rolling constraints as applied forces.

    ``MujocoPlant(model, step_s=0.002, disturbance=None, noise=None, saturate=True)``; the same
    methods and attributes as :class:`~.plant.Plant` (``reset``, ``step``, ``state``,
    ``measure``, ``last_clipped``, ``last_u_applied``, ``clip_count``, ``stop_count``).
    """

    engine = "mujoco"

    def __init__(
        self,
        model: RobotModel,
        step_s: float = 0.002,
        disturbance: Disturbance | None = None,
        noise: MeasurementNoise | None = None,
        saturate: bool = True,
        end_stops: bool = True,
        max_control_ratio: float = 10.0,
        max_speed: float = 1e3,
        stabilization_1_s: float = 20.0,
        urdf_text: str | None = None,
    ):
        try:
            import mujoco
        except ImportError as exc:
            raise ImportError(f"engine mujoco needs the mujoco package (requirements.txt): {exc}") from exc

        from .mujoco_model import consistent_inertias, mujoco_robot

        if not step_s > 0 or not math.isfinite(step_s):
            raise ValueError(f"step_s must be positive, got {step_s!r}")
        self.model = model
        self.step_s = float(step_s)
        self.disturbance, self.noise, self.saturate = disturbance, noise, saturate
        self.max_speed = float(max_speed)
        self.stabilization_1_s = float(stabilization_1_s)
        self.n, self.nu = model.n, model.n - model.k
        self.u_min = np.asarray(model.u_min, dtype=float)
        self.u_max = np.asarray(model.u_max, dtype=float)
        self.u_ceiling_min, self.u_ceiling_max = _ceilings(self.u_min, self.u_max, float(max_control_ratio))
        self.mask = actuated_mask(model)
        self.B = np.asarray(model.input_matrix(), dtype=float)

        text, gravity = robot_urdf_for_mujoco(model)
        if urdf_text is not None:
            text = urdf_text
        try:
            self.engine_robot = mujoco_robot(text, tuple(model.joint_names), gravity)
        except ValueError:  # an inertia MuJoCo refuses (TIAGo's antennas): the nearest valid one
            self.engine_robot = mujoco_robot(consistent_inertias(text)[0], tuple(model.joint_names), gravity)
        self._mj = mujoco
        self.mj_model, self.mj_data = self.engine_robot.model, self.engine_robot.data
        self.mj_model.opt.integrator = int(mujoco.mjtIntegrator.mjINT_RK4)
        self.mj_model.opt.timestep = self.step_s
        self._qpos = np.asarray(self.engine_robot.qpos_index)
        self._dof = np.asarray(self.engine_robot.dof_index)
        if self.mj_model.nv != self.n or self.mj_model.nq != self.n:
            raise ValueError(
                f"MuJoCo model has nq = {self.mj_model.nq}, nv = {self.mj_model.nv}; q has {self.n}"
            )

        q, q_dot = ca.SX.sym("q", self.n), ca.SX.sym("q_dot", self.n)
        A = ca.SX(model.pfaffian(q))
        N = ca.SX(model.null_space(q))
        self._constraint_fn = ca.Function(
            "mujoco_plant_constraints",
            [q, q_dot],
            [A, ca.jtimes(A @ q_dot, q, q_dot), ca.SX(model.friction(q_dot))],
        )
        self._eta_fn = ca.Function("mujoco_plant_eta", [q, q_dot], [ca.solve(N.T @ N, N.T @ q_dot)])
        self.stops = self._end_stops() if end_stops else ()
        self._full_m = np.zeros((self.mj_model.nv, self.mj_model.nv))
        self._u = np.zeros(self.nu)
        self.stop_count = 0
        self.clip_count = 0
        self.last_clipped = np.zeros(self.nu, dtype=bool)
        self.last_u_applied = np.zeros(self.nu)
        self.max_constraint_residual = 0.0
        self.reset(np.zeros(self.n))

    def _end_stops(self) -> tuple[tuple[int, float, float], ...]:
        """(i, q_min_i, q_max_i) of each limited coordinate that no constraint involves (its column
        of A(q) is zero at three random configurations)."""
        lo, hi = np.asarray(self.model.q_min, dtype=float), np.asarray(self.model.q_max, dtype=float)
        rng = np.random.default_rng(0)
        samples = [
            np.asarray(self._constraint_fn(rng.uniform(-1.0, 1.0, self.n), np.zeros(self.n))[0])
            for _ in range(3)
        ]
        return tuple(
            (i, float(lo[i]), float(hi[i]))
            for i in range(self.n)
            if (np.isfinite(lo[i]) or np.isfinite(hi[i])) and all(np.all(A[:, i] == 0) for A in samples)
        )

    # --- the constraint forces, at every RK4 stage --------------------------------------------
    def _control_callback(self, m, d) -> None:
        q = d.qpos[self._qpos]
        q_dot = d.qvel[self._dof]
        A, Adot_qdot, friction = (np.asarray(x, dtype=float) for x in self._constraint_fn(q, q_dot))
        Adot_qdot, friction = Adot_qdot.reshape(-1), friction.reshape(-1)
        f = self.B @ self._u - friction
        if self.disturbance is not None:
            f = f - self.disturbance(q_dot, float(d.time), self.mask)
        self._mj.mj_fullM(m, d, self._full_m)
        P = np.ix_(self._dof, self._dof)
        M = self._full_m[P]
        bias = d.qfrc_bias[self._dof]
        Minv_At = np.linalg.solve(M, A.T)
        Minv_f = np.linalg.solve(M, f - bias)
        lam = np.linalg.solve(A @ Minv_At, A @ Minv_f + Adot_qdot + self.stabilization_1_s * (A @ q_dot))
        applied = np.zeros(m.nv)
        applied[self._dof] = f - A.T @ lam
        d.qfrc_applied[:] = applied

    # --- state ------------------------------------------------------------------------------
    def reset(self, q, eta=None, t_s: float = 0.0) -> PlantState:
        """Set the state (at rest unless ``eta``, the reduced velocities, is given)."""
        q = np.array(q, dtype=float).reshape(-1)
        if q.size != self.n:
            raise ValueError(f"q needs {self.n} entries")
        d = self.mj_data
        self._mj.mj_resetData(self.mj_model, d)
        d.qpos[self._qpos] = q
        if eta is not None:
            eta = np.array(eta, dtype=float).reshape(-1)
            if eta.size != self.nu:
                raise ValueError(f"eta needs {self.nu} entries")
            q_sx = ca.SX.sym("q", self.n)
            N = np.asarray(ca.Function("N", [q_sx], [ca.SX(self.model.null_space(q_sx))])(q))
            d.qvel[self._dof] = N @ eta
        d.time = float(t_s)
        self._mj.mj_forward(self.mj_model, d)
        self._rng = np.random.default_rng(self.noise.seed) if self.noise is not None else None
        return self.state

    @property
    def state(self) -> PlantState:
        q = self.mj_data.qpos[self._qpos].copy()
        q_dot = self.mj_data.qvel[self._dof].copy()
        eta = np.asarray(self._eta_fn(q, q_dot), dtype=float).reshape(-1)
        return PlantState(q, q_dot, eta, float(self.mj_data.time))

    @property
    def t_s(self) -> float:
        return float(self.mj_data.time)

    def constraint_residual(self) -> float:
        """|A(q) q_dot| of the current state."""
        q, q_dot = self.mj_data.qpos[self._qpos], self.mj_data.qvel[self._dof]
        A = np.asarray(self._constraint_fn(q, q_dot)[0], dtype=float)
        return float(np.linalg.norm(A @ q_dot))

    # --- simulation -------------------------------------------------------------------------
    def step(self, u, duration_s: float | None = None) -> PlantState:
        """Apply u (held constant) for ``duration_s`` (default one ``step_s``); the new true state."""
        u = self._take_controls(u)
        duration, count = self._substeps(duration_s)
        if count == 0:
            return self.state
        self._u = u
        m, d = self.mj_model, self.mj_data
        m.opt.timestep = duration / count
        t_end = float(d.time) + duration
        mj = self._mj
        mj.set_mjcb_control(self._control_callback)
        try:
            for _ in range(count):
                mj.mj_step(m, d)
                if self.stops:
                    self._apply_stops()
                self.max_constraint_residual = max(self.max_constraint_residual, self.constraint_residual())
        finally:
            mj.set_mjcb_control(None)
        d.time = t_end
        q_dot = d.qvel[self._dof]
        finite = math.isfinite(float(np.sum(d.qpos))) and math.isfinite(float(np.sum(d.qvel)))
        self._check_state(finite, q_dot, t_end)
        return self.state

    def _apply_stops(self) -> None:
        d, hit = self.mj_data, False
        for i, lo, hi in self.stops:
            a, v = self._qpos[i], self._dof[i]
            if d.qpos[a] < lo or (d.qpos[a] == lo and d.qvel[v] < 0):
                d.qpos[a], hit = lo, True
                d.qvel[v] = max(0.0, d.qvel[v])
            elif d.qpos[a] > hi or (d.qpos[a] == hi and d.qvel[v] > 0):
                d.qpos[a], hit = hi, True
                d.qvel[v] = min(0.0, d.qvel[v])
        self.stop_count += hit

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, q_dot) as a sensor would report them: true state plus the optional noise."""
        q = self.mj_data.qpos[self._qpos].copy()
        q_dot = self.mj_data.qvel[self._dof].copy()
        if self._rng is not None:
            q = q + self._rng.normal(0.0, 1.0, self.n) * np.asarray(self.noise.position_std, dtype=float)
            q_dot = q_dot + self._rng.normal(0.0, 1.0, self.n) * np.asarray(
                self.noise.velocity_std, dtype=float
            )
        return q, q_dot
