"""A set of obstacles with safety zones: clearances (20), penalty (22), perturbation (21). numpy.

* Clearance (20): c_lj = S_j(P_l) - delta; the constraint is c_lj >= 0 (obstacles enlarged
  by delta).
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
from .shapes import Obstacle, rounded_cylinder_distance
from .solid import Solid
from .zone_prefilter import ZonePrefilter

__all__ = ["ObstacleSet", "PerturbationResult", "perturbation_21"]


def perturbation_21(dkappa_dq: np.ndarray, kappa_sum: float, q_dot: np.ndarray) -> np.ndarray:
    """(21): q_ddot_o = -sum_i dkappa_i/dq - (sum_i kappa_i) q_dot."""
    return -dkappa_dq - kappa_sum * q_dot


def _rounded_clearance_of_table(offset, T, with_gradient: bool = True):
    """c = S - delta (20) (...) and dS/dP (..., 3) of offsets P - reference point (3, ...) to
    rounded cylinders whose table rows T (..., N_COLUMNS) broadcast against ``offset[0]``."""
    return rounded_cylinder_distance(
        *offset,
        T[..., col.CORE_RADIUS],
        T[..., col.CORE_HALF_HEIGHT],
        T[..., col.SURFACE_OFFSET],
        with_gradient,
    )


class PerturbationResult:
    """Result of :meth:`ObstacleSet.perturbation`.

    Attributes: ``qdd_o`` (n,) the perturbation (21); ``kappa_sum`` = sum_i kappa_i (the penalty
    part of V_l (23)); ``dkappa_dq`` (n,) = sum_i dkappa_i/dq. Properties (computed on first
    access, so the planner's hot path does not pay for them): ``min_clearance`` = min over all
    point-obstacle pairs of c = S - delta (exact; inf with no obstacles or points) and
    ``n_active`` = number of pairs with kappa' != 0 (inside a safety zone).
    """

    __slots__ = ("qdd_o", "kappa_sum", "dkappa_dq", "_c", "_dk", "_cmin", "_owner", "_points")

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
    ):
        self.qdd_o = perturbation_21(dkappa_dq, kappa_sum, q_dot)
        self.kappa_sum = kappa_sum
        self.dkappa_dq = dkappa_dq
        self._c = candidate_clearance  # clearances of the prefilter's candidate pairs
        self._dk = candidate_dkappa  # their kappa' (zero exactly outside the zones)
        self._cmin = min_clearance
        self._owner = owner
        self._points = points

    @property
    def n_active(self) -> int:
        return 0 if self._dk is None else int(np.count_nonzero(self._dk))

    @property
    def min_clearance(self) -> float:
        if self._cmin is None:
            # pairs outside the prefilter have c > eps_j >= eps_min, so the candidates'
            # minimum is the global one when it is below eps_min
            lowest = math.inf if self._c is None or not self._c.size else float(self._c.min())
            self._cmin = lowest if lowest < self._owner.eps_min else self._owner.min_clearance(self._points)
            self._owner = self._points = None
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
    obstacles : sequence of shapes (Sphere / Cylinder / RevolutionSolid)
    safety_zone_m : zone radius from the obstacle's centre/axis, scalar or one per obstacle
        (paper: 0.5).
    delta_m : enlargement delta of (20) (paper: 0.005), >= 0.
    rho : penalty strength of (22), scalar or one per obstacle (the paper does not state it).
    penalty : the penalty function (see :data:`~.penalty.PenaltyFn`), default
        :func:`~.penalty.cubic_penalty`.

    Column j of every (L, J) output is ``obstacles[j]``. Read-only attributes ``eps`` (J,)
    (thresholds of (22)), ``rho`` (J,), ``safety_zone_m`` (J,), ``delta_m``; build a new set
    to change them.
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
                raise ValueError(f"obstacles[{j}] must be a Sphere, Cylinder or RevolutionSolid, got {ob!r}")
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
        self._prefilter = ZonePrefilter(obstacles, self.eps + delta)
        self._tab = col.parameter_table(obstacles, self.eps, self.rho, delta)
        for arr in (self.eps, self.rho, self.safety_zone_m, self._tab):
            arr.setflags(write=False)  # baked into the tables
        is_rounded = np.array([ob.rounded_cylinder_parameters() is not None for ob in obstacles], dtype=bool)
        self._rounded_only = bool(is_rounded.all())
        self._is_rounded = is_rounded
        self._rounded_idx = np.flatnonzero(is_rounded)
        self._other_idx = np.flatnonzero(~is_rounded)
        rounded_rows = self._tab[self._rounded_idx]
        # (3, K, 1) reference points and (K, 1) core parameters: all points against all rounded cylinders
        self._rounded_columns = (
            np.ascontiguousarray(rounded_rows[:, col.REFERENCE].T[:, :, None]),
            tuple(
                np.ascontiguousarray(rounded_rows[:, [k]])
                for k in (col.CORE_RADIUS, col.CORE_HALF_HEIGHT, col.SURFACE_OFFSET)
            ),
        )
        self._pair_cache: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    @property
    def kernel_table(self) -> np.ndarray | None:
        """(J, kernel_table.N_COLUMNS) parameter table for ``pair_kernel`` when it applies (rounded
        cylinders only, the penalty it compiles); None otherwise."""
        if self._rounded_only and self.penalty_fn is COMPILED_PENALTY and self.n_obstacles:
            return self._tab
        return None

    @property
    def n_obstacles(self) -> int:
        return len(self.obstacles)

    def __len__(self) -> int:
        return len(self.obstacles)

    def _rho_arg(self, rho) -> np.ndarray:
        return self.rho if rho is None else per_obstacle("rho", rho, self.n_obstacles, positive=True)

    # --- distances (exact) -----------------------------------------------------------------
    def _rounded_clearance(self, P, with_gradient: bool):
        """c (L, K) and dc/dP (L, K, 3) (or None) of points P (L, 3) to rounded cylinders."""
        reference, core = self._rounded_columns
        offset = P.T[:, None, :] - reference  # (3, K, L): one contiguous block per coordinate
        c, grad = rounded_cylinder_distance(*offset, *core, with_gradient)
        return c.T, None if grad is None else grad.transpose(1, 0, 2)

    def clearance(self, points) -> tuple[np.ndarray, np.ndarray]:
        """c_lj = S_j(P_l) - delta (20): (L, J), and its gradient dc/dP = dS/dP: (L, J, 3)."""
        P = as_points(points)
        c = np.empty((P.shape[0], self.n_obstacles))
        grad = np.empty((P.shape[0], self.n_obstacles, 3))
        if self._rounded_idx.size:
            c[:, self._rounded_idx], grad[:, self._rounded_idx] = self._rounded_clearance(P, True)
        for j in self._other_idx:
            S, grad[:, j, :] = self.obstacles[j].signed_distance(P)
            c[:, j] = S - self.delta_m
        return c, grad

    def signed_distance(self, points) -> tuple[np.ndarray, np.ndarray]:
        """S_j(P_l) (19) as signed distance: (L, J), and dS/dP: (L, J, 3)."""
        c, g = self.clearance(points)
        return c + self.delta_m, g

    def clearance_values(self, points) -> np.ndarray:
        """c (L, J) without gradients (cheaper)."""
        P = as_points(points)
        if self._rounded_only and self.n_obstacles:
            return self._rounded_clearance(P, False)[0]
        c = np.empty((P.shape[0], self.n_obstacles))
        if self._rounded_idx.size:
            c[:, self._rounded_idx] = self._rounded_clearance(P, False)[0]
        for j in self._other_idx:
            c[:, j] = self.obstacles[j].signed_distance(P)[0] - self.delta_m
        return c

    def min_clearance(self, points) -> float:
        """min_{l,j} c_lj (inf with no obstacles or no points)."""
        c = self.clearance_values(points)
        return float(c.min()) if c.size else math.inf

    def in_collision(self, points) -> bool:
        """True iff some constraint (20) is violated: S_j(P_l) < delta for some pair."""
        return self.min_clearance(points) < 0.0

    def in_zone(self, points) -> np.ndarray:
        """(L, J) bool: point l inside the safety zone of obstacle j (c <= eps_j)."""
        return self.clearance_values(points) <= self.eps

    def center_distance(self, points) -> np.ndarray:
        """(J,) min over points of |P_l - reference point of j| (the paper's Fig. 3 measure;
        reference point = centre; mid-height axis point for a revolution solid)."""
        diff = as_points(points)[:, None, :] - self._tab[:, col.REFERENCE]
        return np.sqrt(np.einsum("ljk,ljk->lj", diff, diff).min(axis=0))

    # --- penalty (22) and Lyapunov function (23) ------------------------------------------
    def penalty(self, c, rho=None) -> tuple[np.ndarray, np.ndarray]:
        """kappa(c) (22) and dkappa/dc for clearances c (..., J) (column j uses eps_j, rho_j)."""
        return self.penalty_fn(np.asarray(c, dtype=float), self.eps, self._rho_arg(rho))

    def penalty_sum(self, points, rho=None) -> float:
        """sum_i kappa_i over all point-obstacle pairs (the penalty part of V_l (23))."""
        kappa, _ = self.penalty(self.clearance_values(points), rho)
        return float(kappa.sum())

    def lyapunov(self, points, q_dot, rho=None) -> float:
        """Local Lyapunov function (23): V_l = 1/2 <q_dot, q_dot> + sum_i kappa_i."""
        qd = np.asarray(q_dot, dtype=float)
        return 0.5 * float(qd @ qd) + self.penalty_sum(points, rho)

    # --- perturbation (21) ----------------------------------------------------------------
    def perturbation(self, points, point_jacobians, q_dot, rho=None) -> PerturbationResult:
        """Acceleration perturbation (21): qdd_o = -sum_i dkappa_i/dq - (sum_i kappa_i) q_dot.

        points (L, 3) world points P_l(q); point_jacobians (L, 3, n) = dP_l/dq; q_dot (n,);
        rho: None (the set's), scalar or (J,) override of the penalty strength.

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
        rho_all = None if rho is None else self._rho_arg(rho)
        if self.n_obstacles == 0 or L == 0:
            return PerturbationResult(np.zeros(n_q), 0.0, qd, min_clearance=math.inf)
        idx = self._prefilter.candidates(P)
        if idx.size == 0:
            return PerturbationResult(np.zeros(n_q), 0.0, qd, owner=self, points=P)
        l_of, j_of, tab_of = self._pair_index(L)
        li, ji = l_of.take(idx), j_of.take(idx)
        T = tab_of.take(idx, axis=0)  # (K, N_COLUMNS) per-pair parameters
        c, G = self._pair_clearance(P, li, ji, T)
        rho_k = T[:, col.RHO] if rho_all is None else rho_all.take(ji)
        kappa, dkappa = self.penalty_fn(c, T[:, col.ZONE_EPS], rho_k)
        G *= dkappa[:, None]  # (K, 3): kappa'_k grad S_k
        dkappa_dq = G.reshape(-1) @ Jac.take(li, axis=0).reshape(-1, n_q)
        return PerturbationResult(dkappa_dq, float(np.add.reduce(kappa)), qd, c, dkappa, self, P)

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
        if self._rounded_only:
            return _rounded_clearance_of_table(offset, T)
        c = np.empty(ji.size)
        G = np.empty((ji.size, 3))
        rounded = self._is_rounded.take(ji)
        if rounded.any():
            c[rounded], G[rounded] = _rounded_clearance_of_table(offset[:, rounded], T[rounded])
        for j in np.unique(ji[~rounded]):
            sel = np.flatnonzero(ji == j)
            S, G[sel] = self.obstacles[j].signed_distance(P.take(li[sel], axis=0))
            c[sel] = S - self.delta_m
        return c, G

    def __repr__(self) -> str:
        return (
            f"ObstacleSet({len(self.obstacles)} obstacles, safety_zone_m={self.safety_zone_m.tolist()}, "
            f"delta_m={self.delta_m}, rho={self.rho.tolist()})"
        )
