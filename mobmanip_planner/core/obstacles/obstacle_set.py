"""A set of obstacles with safety zones: clearances (20), penalty (22), perturbation (21). numpy.

* Clearance (20): c_lj = S_j(P_l) - r_l - delta; the constraint is c_lj >= 0 (obstacles
  enlarged by delta). r_l is the radius of collision point l (the centre of a sphere that
  covers part of the robot: ``RobotModel.collision_radii``; 0 for the paper's points, and the
  default of every method here), so c is measured from the sphere's surface.
* Penalty (22): kappa(c), > 0 exactly inside the safety zone c < eps_j (``penalty.py``; the
  default is the C^2 :func:`~.penalty.cubic_penalty`, any :data:`~.penalty.PenaltyFn` can be
  passed).
* Perturbation (21): qdd_o = -sum_i dkappa_i/dq - (sum_i kappa_i) q_dot, with
  dkappa_i/dq = kappa'(c_i) grad S(P_l)^T J_l, J_l = dP_l/dq (3, n); the sum runs over all
  point-obstacle pairs i = (l, j). Built by :func:`perturbation_21` only.

Speed (:meth:`ObstacleSet.perturbation`): the zone prefilter (``zone_prefilter.py``) selects
the pairs that can be inside a safety zone; exact distances and gradients are computed for
those only; the exact minimum clearance is computed lazily, on access. The compiled kernel
(``pair_kernel.py``) does the same from :attr:`ObstacleSet.kernel_table`.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from . import kernel_table as col
from .checks import as_points, non_negative_float, per_obstacle
from .penalty import COMPILED_PENALTY, PenaltyFn, cubic_penalty
from .box import rounded_box_distance
from .shapes import Obstacle, rounded_cylinder_distance
from .solid import Solid
from .zone_prefilter import ZonePrefilter

__all__ = [
    "ObstacleSet",
    "PerturbationResult",
    "perturbation_21",
    "table_clearance",
    "GOAL_ZONE_MARGIN_M",
    "MIN_ZONE_THICKNESS_M",
]

#: :meth:`ObstacleSet.for_goal`: the goal lies outside every shrunk zone by this much (m)
GOAL_ZONE_MARGIN_M = 0.05
#: :meth:`ObstacleSet.for_goal`: no zone is shrunk below this thickness beyond the surface (m)
MIN_ZONE_THICKNESS_M = 0.05


def perturbation_21(dkappa_dq: np.ndarray, kappa_sum: float, q_dot: np.ndarray) -> np.ndarray:
    """(21): q_ddot_o = -sum_i dkappa_i/dq - (sum_i kappa_i) q_dot."""
    return -dkappa_dq - kappa_sum * q_dot


def table_clearance(offset, columns, with_gradient: bool = True, kinds=(col.KIND_ROUNDED_CYLINDER,)):
    """c = S - offset column (...) and dS/dP (..., 3) (or None) of offsets P - reference point
    (3, ...) to the shapes whose kernel-table columns ``columns[k]`` (indexable by column
    number, each broadcasting against ``offset[0]``) describe them: rounded cylinders
    (``shapes.rounded_cylinder_distance``) and rounded boxes (``box.rounded_box_distance``).
    ``kinds``: the row kinds that occur (one kind: only its formula is evaluated)."""
    T = columns
    if col.KIND_BOX not in kinds:
        return rounded_cylinder_distance(
            *offset, T[col.CORE_RADIUS], T[col.CORE_HALF_HEIGHT], T[col.SURFACE_OFFSET], with_gradient
        )
    box = rounded_box_distance(
        *offset,
        T[col.BOX_HALF_X],
        T[col.BOX_HALF_Y],
        T[col.CORE_HALF_HEIGHT],
        T[col.YAW_COS],
        T[col.YAW_SIN],
        T[col.SURFACE_OFFSET],
        with_gradient,
    )
    if col.KIND_ROUNDED_CYLINDER not in kinds:
        return box
    cyl = rounded_cylinder_distance(
        *offset, T[col.CORE_RADIUS], T[col.CORE_HALF_HEIGHT], T[col.SURFACE_OFFSET], with_gradient
    )
    is_box = np.broadcast_to(T[col.KIND] == col.KIND_BOX, np.shape(box[0]))
    c = np.where(is_box, box[0], cyl[0])
    return c, None if not with_gradient else np.where(is_box[..., None], box[1], cyl[1])


class PerturbationResult:
    """Result of :meth:`ObstacleSet.perturbation`.

    Attributes: ``qdd_o`` (n,) the perturbation (21); ``kappa_sum`` = sum_i kappa_i (the penalty
    part of V_l (23)); ``dkappa_dq`` (n,) = sum_i dkappa_i/dq. Properties (computed on first
    access, so the planner's hot path does not pay for them): ``min_clearance`` = min over all
    point-obstacle pairs of c = S - delta (exact; inf with no obstacles or points) and
    ``n_active`` = number of pairs with kappa' != 0 (inside a safety zone).
    """

    __slots__ = ("qdd_o", "kappa_sum", "dkappa_dq", "_c", "_dk", "_cmin", "_owner", "_points", "_radii")

    def __init__(
        self,
        dkappa_dq,
        kappa_sum,
        q_dot,
        candidate_clearance=None,
        candidate_dkappa=None,
        owner=None,
        points=None,
        min_clearance=None,
        point_radii=None,
    ):
        self.qdd_o = perturbation_21(dkappa_dq, kappa_sum, q_dot)
        self.kappa_sum = kappa_sum
        self.dkappa_dq = dkappa_dq
        self._c = candidate_clearance  # clearances of the prefilter's candidate pairs
        self._dk = candidate_dkappa  # their kappa' (zero exactly outside the zones)
        self._cmin = min_clearance
        self._owner = owner
        self._points = points
        self._radii = point_radii

    @property
    def n_active(self) -> int:
        return 0 if self._dk is None else int(np.count_nonzero(self._dk))

    @property
    def min_clearance(self) -> float:
        if self._cmin is None:
            # pairs outside the prefilter have c > eps_j >= eps_min, so the candidates'
            # minimum is the global one when it is below eps_min
            lowest = math.inf if self._c is None or not self._c.size else float(self._c.min())
            if lowest >= self._owner.eps_min:
                lowest = self._owner.min_clearance(self._points, self._radii)
            self._cmin = lowest
            self._owner = self._points = self._radii = None
        return self._cmin

    def __repr__(self) -> str:
        return (
            f"PerturbationResult(qdd_o={self.qdd_o!r}, kappa_sum={self.kappa_sum!r}, "
            f"n_active={self.n_active}, min_clearance={self.min_clearance!r})"
        )


class ObstacleSet:
    """A fixed set of obstacles with safety zones, vectorised over point-obstacle pairs.

    Parameters
    ----------
    obstacles : sequence of shapes (Sphere / Cylinder / Box / RevolutionSolid)
    safety_zone_m : zone radius from the obstacle's centre/axis, scalar or one per obstacle
        (paper: 0.5).
    delta_m : enlargement delta of (20) (paper: 0.005), >= 0.
    rho : penalty strength of (22), scalar or one per obstacle (the paper does not state it).
    penalty : the penalty function (see :data:`~.penalty.PenaltyFn`), default
        :func:`~.penalty.cubic_penalty`.

    Column j of every (L, J) output is ``obstacles[j]``. Read-only attributes ``eps`` (J,)
    (thresholds of (22)), ``rho`` (J,), ``safety_zone_m`` (J,), ``delta_m``; build a new set
    to change them (:meth:`for_goal`, :meth:`subset`). Methods taking points also take
    ``point_radii`` (L,) (default 0), the radii r_l of (20) in the module docstring.
    """

    def __init__(
        self,
        obstacles: Sequence[Obstacle],
        safety_zone_m: float | Sequence[float] = 0.5,
        delta_m: float = 0.005,
        rho: float | Sequence[float] = 1.0,
        penalty: PenaltyFn = cubic_penalty,
    ):
        obstacles = tuple(obstacles)
        for j, ob in enumerate(obstacles):
            if not isinstance(ob, Solid):
                raise ValueError(
                    f"obstacles[{j}] must be a Sphere, Cylinder, Box or RevolutionSolid, got {ob!r}"
                )
        n_obstacles = len(obstacles)
        delta = non_negative_float("delta_m", delta_m)
        if not callable(penalty):
            raise ValueError(f"penalty must be callable, got {penalty!r}")
        self.obstacles = obstacles
        self.delta_m = delta
        self.safety_zone_m = per_obstacle("safety_zone_m", safety_zone_m, n_obstacles, positive=True)
        self.rho = per_obstacle("rho", rho, n_obstacles, positive=True)
        self.penalty_fn = penalty
        self.eps = np.array(
            [ob.zone_threshold(sz, delta) for ob, sz in zip(obstacles, self.safety_zone_m)], dtype=float
        ).reshape(n_obstacles)
        self.eps_min = float(self.eps.min()) if n_obstacles else math.inf
        self._prefilters: dict[float, ZonePrefilter] = {}
        self._tab = col.parameter_table(obstacles, self.eps, self.rho, delta)
        for arr in (self.eps, self.rho, self.safety_zone_m, self._tab):
            arr.setflags(write=False)  # baked into the tables
        kind = self._tab[:, col.KIND]
        is_tabled = kind != col.KIND_OTHER
        self._kinds = tuple(sorted({int(k) for k in kind[is_tabled]}))
        self._tabled_only = bool(is_tabled.all())
        self._is_tabled = is_tabled
        self._tabled_idx = np.flatnonzero(is_tabled)
        self._other_idx = np.flatnonzero(~is_tabled)
        # (N_COLUMNS, K, 1): all points against all tabled shapes, one contiguous row per column
        self._tabled_columns = np.ascontiguousarray(self._tab[self._tabled_idx].T[:, :, None])
        self._pair_cache: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    @property
    def kernel_table(self) -> np.ndarray | None:
        """(J, kernel_table.N_COLUMNS) parameter table for ``pair_kernel`` when it applies (rounded
        cylinders and boxes only, the penalty it compiles); None otherwise."""
        if self._tabled_only and self.penalty_fn is COMPILED_PENALTY and self.n_obstacles:
            return self._tab
        return None

    @property
    def n_obstacles(self) -> int:
        return len(self.obstacles)

    def __len__(self) -> int:
        return len(self.obstacles)

    def _rho_arg(self, rho) -> np.ndarray:
        return self.rho if rho is None else per_obstacle("rho", rho, self.n_obstacles, positive=True)

    def _prefilter(self, radius_max_m: float) -> ZonePrefilter:
        """The zone prefilter for points of radius up to ``radius_max_m`` (zones grown by it)."""
        prefilter = self._prefilters.get(radius_max_m)
        if prefilter is None:
            prefilter = ZonePrefilter(self.obstacles, self.eps + self.delta_m + radius_max_m)
            if len(self._prefilters) > 4:
                self._prefilters.clear()
            self._prefilters[radius_max_m] = prefilter
        return prefilter

    # --- derived sets ----------------------------------------------------------------------
    def subset(self, indices) -> "ObstacleSet":
        """The set of ``obstacles[indices]`` with their own zones and strengths (same delta, penalty)."""
        idx = np.asarray(indices, dtype=int).reshape(-1)
        return ObstacleSet(
            [self.obstacles[j] for j in idx],
            self.safety_zone_m[idx],
            self.delta_m,
            self.rho[idx],
            self.penalty_fn,
        )

    def for_goal(
        self,
        goal,
        margin_m: float = GOAL_ZONE_MARGIN_M,
        min_thickness_m: float = MIN_ZONE_THICKNESS_M,
        point_radius_m: float = 0.0,
    ) -> "ObstacleSet":
        r"""A copy whose safety zones are shrunk so that the goal P_f lies outside every zone by
        ``margin_m``, no zone thinner than ``min_thickness_m`` beyond its surface (the near-goal
        rule of issue 16).

        Zone j is {S_j(P) - r <= t_j} with thickness t_j = safety_zone_j - R_j (``solid.py``;
        r the radius ``point_radius_m`` of the collision point that reaches the goal, 0 for the
        paper robot's end-effector point). The copy uses

        .. math::  t'_j = \max(\min(t_j,\; S_j(P_f) - r - m),\; t_{min}),

        so an obstacle far from the goal keeps its zone, and one near it keeps only what does
        not cover the goal. Relation to the paper's argument: the stability proof of (26)
        with the perturbation (21) uses the Lyapunov function (23) V = 1/2 <q_dot, q_dot> +
        sum_i kappa_i; the goal is its minimum only if no kappa_i is positive there. With the
        paper's fixed zones a goal inside a zone makes kappa > 0 at the goal, so the push of
        (21) balances the law (14) at a point short of the goal (the arm stops off it). With
        t'_j, kappa_i = 0 and its push (21) are zero for the point at P_f (when S_j(P_f) - r >=
        t_min + m; ``feasibility.check_goal`` refuses goals closer than
        ``GOAL_SURFACE_CLEARANCE_M`` = 0.15 m > t_min + m to any surface), so V keeps its
        minimum at the goal and the argument (23)-(25) goes through with the smaller zones; every
        other point keeps a zone of at least ``min_thickness_m``, and obstacles away from the
        goal keep the paper's zones. The cost: near the goal the push starts later, so the
        links pass closer to those obstacles (never closer than the zone keeps them: the
        penalty still grows without bound towards the surface).
        """
        margin = non_negative_float("margin_m", margin_m)
        minimum = non_negative_float("min_thickness_m", min_thickness_m)
        radius = non_negative_float("point_radius_m", point_radius_m)
        if minimum <= self.delta_m:
            raise ValueError(
                f"min_thickness_m={minimum} must exceed delta_m={self.delta_m} (the zone threshold eps > 0)"
            )
        if not self.n_obstacles:
            return self
        goal_s = self.signed_distance(np.asarray(goal, dtype=float).reshape(1, 3))[0][0]
        size = np.array([ob.characteristic_radius_m for ob in self.obstacles])
        thickness = self.safety_zone_m - size
        shrunk = np.maximum(np.minimum(thickness, goal_s - radius - margin), minimum)
        shrunk = np.minimum(shrunk, thickness)  # never grown (a zone already thinner than t_min stays)
        if np.array_equal(shrunk, thickness):
            return self
        return ObstacleSet(self.obstacles, size + shrunk, self.delta_m, self.rho, self.penalty_fn)

    # --- distances (exact) -----------------------------------------------------------------
    def _tabled_clearance(self, P, with_gradient: bool):
        """c (L, K) and dc/dP (L, K, 3) (or None) of points P (L, 3) to the tabled shapes."""
        columns = self._tabled_columns
        offset = P.T[:, None, :] - columns[col.REFERENCE]  # (3, K, L): one block per coordinate
        c, grad = table_clearance(offset, columns, with_gradient, self._kinds)
        return c.T, None if grad is None else grad.transpose(1, 0, 2)

    @staticmethod
    def _radii(point_radii, L: int) -> np.ndarray | None:
        if point_radii is None:
            return None
        radii = np.asarray(point_radii, dtype=float).reshape(-1)
        if radii.shape != (L,):
            raise ValueError(f"point_radii must have one value per point ({L}), got shape {radii.shape}")
        return radii if radii.any() else None

    def clearance(self, points, point_radii=None) -> tuple[np.ndarray, np.ndarray]:
        """c_lj = S_j(P_l) - r_l - delta (20): (L, J), and its gradient dc/dP = dS/dP: (L, J, 3)."""
        P = as_points(points)
        c = np.empty((P.shape[0], self.n_obstacles))
        grad = np.empty((P.shape[0], self.n_obstacles, 3))
        if self._tabled_idx.size:
            c[:, self._tabled_idx], grad[:, self._tabled_idx] = self._tabled_clearance(P, True)
        for j in self._other_idx:
            S, grad[:, j, :] = self.obstacles[j].signed_distance(P)
            c[:, j] = S - self.delta_m
        radii = self._radii(point_radii, P.shape[0])
        if radii is not None:
            c -= radii[:, None]
        return c, grad

    def signed_distance(self, points) -> tuple[np.ndarray, np.ndarray]:
        """S_j(P_l) (19) as signed distance: (L, J), and dS/dP: (L, J, 3)."""
        c, g = self.clearance(points)
        return c + self.delta_m, g

    def clearance_values(self, points, point_radii=None) -> np.ndarray:
        """c (L, J) without gradients (cheaper)."""
        P = as_points(points)
        if self._tabled_only and self.n_obstacles:
            c = self._tabled_clearance(P, False)[0]
        else:
            c = np.empty((P.shape[0], self.n_obstacles))
            if self._tabled_idx.size:
                c[:, self._tabled_idx] = self._tabled_clearance(P, False)[0]
            for j in self._other_idx:
                c[:, j] = self.obstacles[j].signed_distance(P)[0] - self.delta_m
        radii = self._radii(point_radii, P.shape[0])
        return c if radii is None else c - radii[:, None]

    def min_clearance(self, points, point_radii=None) -> float:
        """min_{l,j} c_lj (inf with no obstacles or no points)."""
        c = self.clearance_values(points, point_radii)
        return float(c.min()) if c.size else math.inf

    def in_collision(self, points, point_radii=None) -> bool:
        """True iff some constraint (20) is violated: S_j(P_l) < r_l + delta for some pair."""
        return self.min_clearance(points, point_radii) < 0.0

    def in_zone(self, points, point_radii=None) -> np.ndarray:
        """(L, J) bool: point l inside the safety zone of obstacle j (c <= eps_j)."""
        return self.clearance_values(points, point_radii) <= self.eps

    def center_distance(self, points) -> np.ndarray:
        """(J,) min over points of |P_l - reference point of j| (the paper's Fig. 3 measure;
        reference point = centre; mid-height axis point for a revolution solid)."""
        diff = as_points(points)[:, None, :] - self._tab[:, col.REFERENCE]
        return np.sqrt(np.einsum("ljk,ljk->lj", diff, diff).min(axis=0))

    # --- penalty (22) and Lyapunov function (23) ------------------------------------------
    def penalty(self, c, rho=None) -> tuple[np.ndarray, np.ndarray]:
        """kappa(c) (22) and dkappa/dc for clearances c (..., J) (column j uses eps_j, rho_j)."""
        return self.penalty_fn(np.asarray(c, dtype=float), self.eps, self._rho_arg(rho))

    def penalty_sum(self, points, rho=None, point_radii=None) -> float:
        """sum_i kappa_i over all point-obstacle pairs (the penalty part of V_l (23))."""
        kappa, _ = self.penalty(self.clearance_values(points, point_radii), rho)
        return float(kappa.sum())

    def lyapunov(self, points, q_dot, rho=None, point_radii=None) -> float:
        """Local Lyapunov function (23): V_l = 1/2 <q_dot, q_dot> + sum_i kappa_i."""
        qd = np.asarray(q_dot, dtype=float)
        return 0.5 * float(qd @ qd) + self.penalty_sum(points, rho, point_radii)

    # --- perturbation (21) ----------------------------------------------------------------
    def perturbation(self, points, point_jacobians, q_dot, rho=None, point_radii=None) -> PerturbationResult:
        """Acceleration perturbation (21): qdd_o = -sum_i dkappa_i/dq - (sum_i kappa_i) q_dot.

        points (L, 3) world points P_l(q); point_jacobians (L, 3, n) = dP_l/dq; q_dot (n,);
        rho: None (the set's), scalar or (J,) override of the penalty strength; point_radii
        (L,) the radii r_l of (20) (default 0).

        The zone prefilter selects the candidate pairs; exact clearances, penalties and
        gradients are computed for those only, then dkappa/dq = sum_k kappa'_k grad S_k^T
        J_{l_k} in one matmul.
        """
        P = np.array(points, dtype=float)  # a copy: the result may use it lazily
        Jac = np.asarray(point_jacobians, dtype=float)
        qd = np.asarray(q_dot, dtype=float)
        if P.ndim != 2 or P.shape[1] != 3:
            raise ValueError(f"points must have shape (L, 3), got {P.shape}")
        L = P.shape[0]
        if Jac.ndim != 3 or Jac.shape[0] != L or Jac.shape[1] != 3:
            raise ValueError(f"point_jacobians must have shape (L={L}, 3, n), got {Jac.shape}")
        n_q = Jac.shape[2]
        if qd.shape != (n_q,):
            raise ValueError(f"q_dot must have shape ({n_q},), got {qd.shape}")
        radii = self._radii(point_radii, L)
        rho_all = None if rho is None else self._rho_arg(rho)
        if self.n_obstacles == 0 or L == 0:
            return PerturbationResult(np.zeros(n_q), 0.0, qd, min_clearance=math.inf)
        idx = self._prefilter(0.0 if radii is None else float(radii.max())).candidates(P)
        if idx.size == 0:
            return PerturbationResult(np.zeros(n_q), 0.0, qd, owner=self, points=P, point_radii=radii)
        l_of, j_of, tab_of = self._pair_index(L)
        li, ji = l_of.take(idx), j_of.take(idx)
        T = tab_of.take(idx, axis=0)  # (K, N_COLUMNS) per-pair parameters
        c, G = self._pair_clearance(P, li, ji, T)
        if radii is not None:
            c -= radii.take(li)
        rho_k = T[:, col.RHO] if rho_all is None else rho_all.take(ji)
        kappa, dkappa = self.penalty_fn(c, T[:, col.ZONE_EPS], rho_k)
        G *= dkappa[:, None]  # (K, 3): kappa'_k grad S_k
        dkappa_dq = G.reshape(-1) @ Jac.take(li, axis=0).reshape(-1, n_q)
        return PerturbationResult(
            dkappa_dq, float(np.add.reduce(kappa)), qd, c, dkappa, self, P, point_radii=radii
        )

    def _pair_index(self, L: int):
        """(l of pair, j of pair, parameter table row of pair) for flat pair index l * J + j."""
        index = self._pair_cache.get(L)
        if index is None:
            J = self.n_obstacles
            index = (np.repeat(np.arange(L), J), np.tile(np.arange(J), L), np.tile(self._tab, (L, 1)))
            if len(self._pair_cache) > 8:
                self._pair_cache.clear()
            self._pair_cache[L] = index
        return index

    def _pair_clearance(self, P, li, ji, T):
        """Exact clearance (K,) and dS/dP (K, 3) of the candidate pairs (l_k, j_k)."""
        offset = P.T.take(li, axis=1)  # (3, K)
        offset -= T[:, col.REFERENCE].T
        if self._tabled_only:
            return table_clearance(offset, T.T, True, self._kinds)
        c = np.empty(ji.size)
        G = np.empty((ji.size, 3))
        tabled = self._is_tabled.take(ji)
        if tabled.any():
            c[tabled], G[tabled] = table_clearance(offset[:, tabled], T[tabled].T, True, self._kinds)
        for j in np.unique(ji[~tabled]):
            sel = np.flatnonzero(ji == j)
            S, G[sel] = self.obstacles[j].signed_distance(P.take(li[sel], axis=0))
            c[sel] = S - self.delta_m
        return c, G

    def __repr__(self) -> str:
        return (
            f"ObstacleSet({len(self.obstacles)} obstacles, safety_zone_m={self.safety_zone_m.tolist()}, "
            f"delta_m={self.delta_m}, rho={self.rho.tolist()})"
        )
