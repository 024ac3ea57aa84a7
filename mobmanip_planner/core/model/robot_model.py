"""The robot-model interface that the planning law, the control scaling and the plant use.

A mobile manipulator is described once, symbolically (CasADi ``SX``), by a subclass of
:class:`RobotModel`. The law never looks inside: it asks for f(q), A(q), N(q), B, the
manipulability, limits and collision points, and differentiates them itself. A second robot
is a new subclass in ``core/model/``, nothing more.

Notation (paper, Sec. 2): q in R^n are the generalised coordinates, m the task-space
dimension, k the number of nonholonomic (Pfaffian) constraints, n - k the number of
actuators.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class CollisionGeometry:
    """Collision points of the robot as functions of q (paper Sec. 3.2, "discretisation").

    ``points`` is an (L, 3) SX matrix of world-frame points, ``body`` names the body of each
    point (``"platform"``, ``"link2"``...), used for reporting only.
    """

    points: ca.SX
    body: tuple[str, ...]


class RobotModel(abc.ABC):
    """A mobile manipulator: holonomic arm on a nonholonomic platform (paper Sec. 2)."""

    #: joint names in the order of q (length n)
    joint_names: tuple[str, ...]
    #: names of the actuated coordinates, in the order of u (length n - k)
    actuator_names: tuple[str, ...]
    #: task-space dimension m
    m: int
    #: number of Pfaffian constraints k
    k: int
    #: indices of q whose Jacobian columns form J^F in (11); the others form J^R
    free_columns: tuple[int, ...]
    #: joint limits, -inf/+inf where a coordinate is unlimited
    q_min: np.ndarray
    q_max: np.ndarray
    #: control limits (7), in the paper's sign convention
    u_min: np.ndarray
    u_max: np.ndarray

    @property
    def n(self) -> int:
        return len(self.joint_names)

    # --- kinematics -------------------------------------------------------------------
    @abc.abstractmethod
    def end_effector(self, q: ca.SX) -> ca.SX:
        """Forward kinematics f(q), an (m,) SX vector (paper eq. for f in Sec. 4)."""

    @abc.abstractmethod
    def pfaffian(self, q: ca.SX) -> ca.SX:
        """Pfaffian matrix A(q), (k, n): A(q) q_dot = 0 are the constraints (4)."""

    @abc.abstractmethod
    def null_space(self, q: ca.SX) -> ca.SX:
        """N(q), (n, n - k), full rank with A N = 0 (27)-(28)."""

    @abc.abstractmethod
    def input_matrix(self) -> np.ndarray:
        """B, (n, n - k): generalised forces B u of the actuators (8)."""

    @abc.abstractmethod
    def manipulability(self, q: ca.SX) -> ca.SX:
        """The manipulability measure the index (9) maximises (a smooth scalar)."""

    def manipulability_max(self) -> float:
        """Largest value of :meth:`manipulability` (for reports); NaN if unknown."""
        return float("nan")

    def posture_term(self, q: ca.SX) -> ca.SX:
        """Small secondary term of the index (10) that makes the final configuration unique.

        See ``core/model/index.py`` for why the index needs one. Default: none.
        """
        return ca.SX(0)

    # --- geometry ----------------------------------------------------------------------
    @abc.abstractmethod
    def collision_geometry(self, q: ca.SX) -> CollisionGeometry:
        """Collision points P_l(q) approximating platform and links (20)."""

    def collision_radii(self) -> np.ndarray:
        """Radius of each collision point of :meth:`collision_geometry` (m): the points are the
        centres of spheres that cover the robot (URDF robots). Default: zeros (points on the
        surface, as the paper's discretisation)."""
        geometry = self.collision_geometry(ca.SX.sym("q", self.n))
        return np.zeros(geometry.points.shape[0])

    def footprint_radius(self) -> float:
        """Radius of a disc around (x, y) that contains the platform (for the global layer)."""
        return 0.0

    def platform_box_m(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The platform's footprint as a box in its own frame: ((x_min, x_max), (y_min, y_max)),
        x forward from the axle midpoint (route planning). Default: the footprint disc's square."""
        r = self.footprint_radius()
        return (-r, r), (-r, r)

    def platform_top_m(self) -> float:
        """Height of the platform's top: obstacles above it can only meet the arm."""
        return 0.0

    def nominal_reach_m(self) -> float:
        """Horizontal distance from the platform centre to the end-effector in the posture the
        index prefers (global layer: where the platform must stand to reach a goal)."""
        return 0.0

    def end_effector_height_range(self) -> tuple[float, float]:
        """(z_min, z_max): the lowest and highest end-effector height any configuration
        within the joint limits reaches (feasibility of a goal, ``core/planning/feasibility.py``).

        Computed from f(q): the height over a grid of the coordinates it depends on (limited
        ones over their range, unlimited ones over one turn), each extreme then refined by a
        projected-gradient search within the limits from the 8 best grid points (~0.1 s for the
        paper robot, cached per model).
        """
        cached = getattr(self, "_height_range_cache", None)
        if cached is None:
            cached = _height_range(self)
            self._height_range_cache = cached
        return cached

    # --- dynamics (8) ------------------------------------------------------------------
    @abc.abstractmethod
    def kinetic_energy(self, q: ca.SX, q_dot: ca.SX) -> ca.SX:
        """Kinetic energy T(q, q_dot) of all bodies (the Lagrangian is T - V)."""

    @abc.abstractmethod
    def potential_energy(self, q: ca.SX) -> ca.SX:
        """Potential energy V(q) (gravity along -z)."""

    def friction(self, q_dot: ca.SX) -> ca.SX:
        """Nominal friction forces of the model, part of F in (8). Default: none."""
        return ca.SX.zeros(self.n)


def _height_range(model: RobotModel, grid_points: int = 20000) -> tuple[float, float]:
    """Extremes of the end-effector height f_z(q) over the joint-limit box (see
    :meth:`RobotModel.end_effector_height_range`). The planar base pose (the first three
    coordinates of a mobile manipulator) does not change the height and is held at 0."""
    n = model.n
    q = ca.SX.sym("q", n)
    z = model.end_effector(q)[model.m - 1]
    z_fn = ca.Function("ee_height", [q], [z, ca.gradient(z, q)])
    lo = np.asarray(model.q_min, dtype=float).copy()
    hi = np.asarray(model.q_max, dtype=float).copy()
    depends = [i for i in range(n) if ca.depends_on(z, q[i])]
    free = []
    for i in depends:
        if not np.isfinite(lo[i]) or not np.isfinite(hi[i]):
            lo[i], hi[i] = -np.pi, np.pi  # an unlimited coordinate the height depends on: a turning joint
        free.append(i)
    base = np.zeros(n)
    for i in range(n):
        if i not in free and np.isfinite(lo[i]) and np.isfinite(hi[i]):
            base[i] = 0.5 * (lo[i] + hi[i])
        elif i not in free:
            base[i] = 0.0 if not np.isfinite(lo[i]) else lo[i]
    if not free:
        value = float(z_fn(base)[0])
        return value, value
    per_axis = max(3, int(round(grid_points ** (1.0 / len(free)))))
    axes = [np.linspace(lo[i], hi[i], per_axis) for i in free]
    mesh = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(free))
    Q = np.tile(base, (mesh.shape[0], 1))
    Q[:, free] = mesh
    values = np.asarray(z_fn.map(Q.shape[0])(Q.T)[0]).reshape(-1)
    bounds = [(lo[i], hi[i]) for i in free]

    low, high = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])

    def objective(x):
        qq = base.copy()
        qq[free] = x
        value, grad = z_fn(qq)
        return float(value), np.asarray(grad).reshape(-1)[free]

    def extreme(sign: float, start: np.ndarray) -> float:
        """min of sign * z by projected gradient descent with backtracking (box constraints)."""
        x = start.astype(float)
        value, grad = objective(x)
        value, grad = sign * value, sign * grad
        step = 0.1 * float(np.max(high - low))
        for _ in range(200):
            while step > 1e-12:
                trial = np.clip(x - step * grad, low, high)
                trial_value, trial_grad = objective(trial)
                trial_value, trial_grad = sign * trial_value, sign * trial_grad
                if trial_value <= value - 1e-4 * float(grad @ (x - trial)):
                    break
                step *= 0.5
            if step <= 1e-12 or np.max(np.abs(trial - x)) < 1e-12:
                break
            x, value, grad = trial, trial_value, trial_grad
            step *= 2.0
        return sign * min(value, float(np.min(sign * values)))

    # several starts (the best grid points): a robot with many joints has local extremes
    starts = min(8, len(values))
    z_min = min(extreme(1.0, mesh[i]) for i in np.argsort(values)[:starts])
    z_max = max(extreme(-1.0, mesh[i]) for i in np.argsort(-values)[:starts])
    return float(z_min), float(z_max)
