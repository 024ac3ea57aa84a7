"""Obstacle model for collision avoidance (paper Sec. 3.2, eqs. (19)-(25)).

Pure numpy; independent of scenario files and of ROS markers.

Conventions
-----------
* Obstacle function S_j(P) (19) is the *signed Euclidean distance* from a point P to the surface
  of obstacle j: positive outside, zero on the surface, negative inside. Its gradient dS/dP is a
  unit vector pointing away from the obstacle (outward), also inside.
* Clearance (20): c_lj = S_j(P_l) - delta; the constraint is c_lj >= 0 (obstacles enlarged by
  delta).
* Safety zone: the scenario gives a zone *radius* measured from the obstacle's centre/axis
  (paper Sec. 4: 0.5 for obstacles of radius 0.25). The zone thickness beyond the surface is
  ``safety_zone_m - characteristic_radius_m`` (0.25 in the paper) and the zone is the set
  {S_j(P) <= thickness} (a sphere of radius 0.5 around a sphere; a 0.25-rounded enlargement of a
  cylinder). In clearance terms this is c <= eps_j with

      eps_j = zone_threshold(safety_zone_m, delta_m) = safety_zone_m - r_char - delta_m,

  which is the eps of the penalty (22): kappa > 0 exactly inside the safety zone.
* Penalty (22): kappa(c) = rho (c - eps)^2 for c <= eps, else 0. The form is a small function
  (:func:`quadratic_penalty`) that can be swapped (``ObstacleSet(..., penalty=...)``).
* Perturbation (21): qdd_o = -sum_i dkappa_i/dq - (sum_i kappa_i) q_dot with
  dkappa_i/dq = kappa'(c_i) grad S(P_l)^T J_l, J_l = dP_l/dq (3, n). The sum runs over all
  point-obstacle pairs (i = (l, j)).

Speed (:meth:`ObstacleSet.perturbation`): one ellipsoid test per pair (two small matmuls)
selects the pairs that can be inside a safety zone; exact distances and gradients are computed
for those only; spheres and z-cylinders share one "rounded cylinder" kernel, fused with the
default penalty; the exact minimum clearance is computed lazily, on access.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence, Union

import numpy as np
from scipy.interpolate import PchipInterpolator

__all__ = [
    "Sphere",
    "Cylinder",
    "RevolutionSolid",
    "Obstacle",
    "ObstacleSet",
    "PerturbationResult",
    "PenaltyFn",
    "quadratic_penalty",
]


# --------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------
def _finite_float(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def _positive_float(name: str, value) -> float:
    v = _finite_float(name, value)
    if v <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return v


def _vec3(name: str, value) -> tuple[float, float, float]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 3-vector of numbers, got {value!r}") from None
    if arr.shape != (3,):
        raise ValueError(f"{name} must be a 3-vector (x, y, z), got shape {arr.shape}: {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _as_points(points) -> np.ndarray:
    P = np.asarray(points, dtype=float)
    if P.ndim == 1:
        P = P.reshape(1, -1)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ValueError(f"points must have shape (L, 3), got {np.shape(points)}")
    return P


class _ZoneMixin:
    """Safety-zone semantics shared by all obstacle types."""

    @property
    def characteristic_radius_m(self) -> float:  # pragma: no cover - overridden
        raise NotImplementedError

    def zone_thickness(self, safety_zone_m: float) -> float:
        """Thickness of the safety zone beyond the surface: safety_zone_m - characteristic radius."""
        sz = _positive_float("safety_zone_m", safety_zone_m)
        t = sz - self.characteristic_radius_m
        if t <= 0.0:
            raise ValueError(
                f"safety_zone_m={sz} must exceed the characteristic radius "
                f"{self.characteristic_radius_m} of {self!r}"
            )
        return t

    def zone_threshold(self, safety_zone_m: float, delta_m: float) -> float:
        """eps of (22): c = S - delta <= eps  <=>  S <= zone thickness (point inside the zone)."""
        d = _finite_float("delta_m", delta_m)
        if d < 0.0:
            raise ValueError(f"delta_m must be >= 0, got {delta_m!r}")
        eps = self.zone_thickness(safety_zone_m) - d
        if eps <= 0.0:
            raise ValueError(
                f"zone threshold eps = safety_zone_m - radius - delta_m = {eps} must be > 0 "
                f"(safety_zone_m={safety_zone_m}, delta_m={delta_m}) for {self!r}"
            )
        return eps


# --------------------------------------------------------------------------------------------
# obstacle types
# --------------------------------------------------------------------------------------------
# Spheres and finite z-cylinders are both "rounded cylinders": in (rho, z') coordinates about
# the centre (rho = radial distance from the vertical axis, z' = z - z_c) the 2-D box of
# half-sizes (a, b) is offset by a rounding radius r:
#     S = |max(d, 0)| + min(max(d_rho, d_z), 0) - r,   d = (rho - a, |z'| - b).
# Sphere: a = b = 0, r = R (S = |P - c| - R, exact). Cylinder: a = R, b = H/2, r = 0 (exact
# signed distance, inside too). One vectorised formula covers both types.


@dataclass(frozen=True)
class Sphere(_ZoneMixin):
    """Sphere of radius ``radius_m`` centred at ``center`` (x, y, z) [m]."""

    center: tuple[float, float, float]
    radius_m: float

    def __post_init__(self):
        object.__setattr__(self, "center", _vec3("Sphere.center", self.center))
        object.__setattr__(self, "radius_m", _positive_float("Sphere.radius_m", self.radius_m))

    @property
    def characteristic_radius_m(self) -> float:
        return self.radius_m

    @property
    def reference_point(self) -> tuple[float, float, float]:
        """Centre used by the paper's Fig. 3 'distance to an obstacle'."""
        return self.center

    def _rounded_params(self) -> tuple[float, float, float]:
        return 0.0, 0.0, self.radius_m

    def signed_distance(self, points) -> tuple[np.ndarray, np.ndarray]:
        """S(P) (L,) and dS/dP (L, 3) for points (L, 3)."""
        return _single_rounded(self.center, *self._rounded_params(), points)


@dataclass(frozen=True)
class Cylinder(_ZoneMixin):
    """Finite solid cylinder, axis along world z; ``center`` is the centre of the volume.

    It spans z in [center_z - height_m/2, center_z + height_m/2].
    """

    center: tuple[float, float, float]
    radius_m: float
    height_m: float

    def __post_init__(self):
        object.__setattr__(self, "center", _vec3("Cylinder.center", self.center))
        object.__setattr__(self, "radius_m", _positive_float("Cylinder.radius_m", self.radius_m))
        object.__setattr__(self, "height_m", _positive_float("Cylinder.height_m", self.height_m))

    @property
    def characteristic_radius_m(self) -> float:
        return self.radius_m

    @property
    def reference_point(self) -> tuple[float, float, float]:
        return self.center

    def _rounded_params(self) -> tuple[float, float, float]:
        return self.radius_m, 0.5 * self.height_m, 0.0

    def signed_distance(self, points) -> tuple[np.ndarray, np.ndarray]:
        """S(P) (L,) and dS/dP (L, 3) for points (L, 3)."""
        return _single_rounded(self.center, *self._rounded_params(), points)


@dataclass(frozen=True)
class RevolutionSolid(_ZoneMixin):
    """Solid of revolution about the vertical axis through ``base`` = (x, y, z0).

    ``profile`` is a sequence of samples (h_i, r_i): height above z0 and radius, with
    h_0 = 0 < h_1 < ... < h_{N-1} = height, r_i >= 0, max r > 0. The profile r(h) is the
    shape-preserving cubic (PCHIP) interpolant of the samples (C^1, no overshoot, so r >= 0).
    The solid is {0 <= h <= height, rho <= r(h)}: it may be non-convex (waists, bulges); flat
    caps close it at h = 0 and h = height where r > 0.

    ``n_samples`` sets the density of the polyline on which distances are computed (the
    chord error is ~ curvature * (height / n_samples)^2 / 8).
    """

    base: tuple[float, float, float]
    profile: tuple[tuple[float, float], ...]
    n_samples: int = 256
    _poly: dict = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self):
        object.__setattr__(self, "base", _vec3("RevolutionSolid.base", self.base))
        try:
            prof = np.asarray(self.profile, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(
                f"RevolutionSolid.profile must be a sequence of (h, r) pairs, got {self.profile!r}"
            ) from None
        if prof.ndim != 2 or prof.shape[1] != 2 or prof.shape[0] < 2:
            raise ValueError(
                "RevolutionSolid.profile must have shape (N >= 2, 2) of (h, r) samples, "
                f"got shape {prof.shape}"
            )
        if not np.all(np.isfinite(prof)):
            raise ValueError(f"RevolutionSolid.profile must be finite, got {prof.tolist()}")
        h, r = prof[:, 0], prof[:, 1]
        if h[0] != 0.0:
            raise ValueError(f"RevolutionSolid.profile must start at h = 0, got h_0 = {h[0]}")
        dh = np.diff(h)
        if np.any(dh <= 0.0):
            bad = int(np.argmax(dh <= 0.0))
            raise ValueError(
                "RevolutionSolid.profile heights must be strictly increasing, got "
                f"h[{bad}]={h[bad]} >= h[{bad + 1}]={h[bad + 1]}"
            )
        if np.any(r < 0.0):
            bad = int(np.argmax(r < 0.0))
            raise ValueError(f"RevolutionSolid.profile radii must be >= 0, got r[{bad}]={r[bad]}")
        if np.max(r) <= 0.0:
            raise ValueError("RevolutionSolid.profile must have some radius > 0")
        n_s = int(self.n_samples)
        if n_s != self.n_samples or n_s < 2:
            raise ValueError(f"RevolutionSolid.n_samples must be an integer >= 2, got {self.n_samples!r}")
        object.__setattr__(self, "n_samples", n_s)
        object.__setattr__(self, "profile", tuple((float(a), float(b)) for a, b in prof))

        # dense samples of r(h) (PCHIP keeps r >= 0 and never overshoots the samples)
        interp = PchipInterpolator(h, r)
        hs = np.linspace(0.0, h[-1], n_s)
        hs = np.union1d(hs, h)  # the polyline passes through the given samples exactly
        rs = np.maximum(interp(hs), 0.0)
        # closed boundary in the (rho, h) half-plane, counter-clockwise, without the axis:
        # (0, 0) -> (r(0), 0) -> profile -> (r(H), H) -> (0, H)
        verts = np.vstack([[0.0, 0.0], np.column_stack([rs, hs]), [0.0, hs[-1]]])
        seg_a = verts[:-1]
        seg_d = np.diff(verts, axis=0)
        len2 = np.einsum("ij,ij->i", seg_d, seg_d)
        keep = len2 > 1e-24
        seg_a, seg_d, len2 = seg_a[keep], seg_d[keep], len2[keep]
        seg_len = np.sqrt(len2)
        normal = np.column_stack([seg_d[:, 1], -seg_d[:, 0]]) / seg_len[:, None]  # outward
        object.__setattr__(
            self,
            "_poly",
            {
                "h": hs,
                "r": rs,
                "ax": seg_a[:, 0].copy(),
                "ay": seg_a[:, 1].copy(),
                "dx": seg_d[:, 0].copy(),
                "dy": seg_d[:, 1].copy(),
                "inv_len2": 1.0 / len2,
                "normal": normal,
                "interp": interp,
            },
        )

    @property
    def height_m(self) -> float:
        return self.profile[-1][0]

    @property
    def characteristic_radius_m(self) -> float:
        """Largest radius of the profile (dense samples of the interpolant)."""
        return float(np.max(self._poly["r"]))

    @property
    def reference_point(self) -> tuple[float, float, float]:
        return (self.base[0], self.base[1], self.base[2] + 0.5 * self.height_m)

    def radius_at(self, h) -> np.ndarray:
        """Smooth profile r(h) (the PCHIP interpolant), NaN outside [0, height]."""
        h = np.asarray(h, dtype=float)
        out = np.asarray(self._poly["interp"](h), dtype=float)
        return np.where((h >= 0.0) & (h <= self.height_m), np.maximum(out, 0.0), np.nan)

    def signed_distance(self, points) -> tuple[np.ndarray, np.ndarray]:
        """S(P) (L,) and dS/dP (L, 3) for points (L, 3).

        Distance in the (rho, h) half-plane from (rho(P), h(P)) to the boundary polyline
        (bottom cap, densely sampled profile, top cap; the axis is not a surface), vectorised
        over points x segments; sign negative iff 0 < h < height and rho < r(h) (r linearly
        interpolated on the same samples as the polyline, so sign and distance agree).
        """
        P = _as_points(points)
        pl = self._poly
        D = P - np.asarray(self.base)
        rho = np.hypot(D[:, 0], D[:, 1])
        hh = D[:, 2]
        px = rho[:, None] - pl["ax"]
        py = hh[:, None] - pl["ay"]
        t = (px * pl["dx"] + py * pl["dy"]) * pl["inv_len2"]
        np.clip(t, 0.0, 1.0, out=t)
        qx = px - t * pl["dx"]
        qy = py - t * pl["dy"]
        d2 = qx * qx + qy * qy
        k = np.argmin(d2, axis=1)
        ar = np.arange(P.shape[0])
        dist = np.sqrt(d2[ar, k])
        vx, vy = qx[ar, k], qy[ar, k]
        inside = (hh > 0.0) & (hh < self.height_m) & (rho < np.interp(hh, pl["h"], pl["r"]))
        sgn = np.where(inside, -1.0, 1.0)
        S = sgn * dist
        # gradient in the half-plane: sign * (p - closest)/|p - closest|, segment normal on it
        on = dist <= 1e-12
        dsafe = np.where(on, 1.0, dist)
        g_r = np.where(on, pl["normal"][k, 0], sgn * vx / dsafe)
        g_h = np.where(on, pl["normal"][k, 1], sgn * vy / dsafe)
        pos = rho > 0.0
        rsafe = np.where(pos, rho, 1.0)
        ex = np.where(pos, D[:, 0] / rsafe, 1.0)
        ey = np.where(pos, D[:, 1] / rsafe, 0.0)
        grad = np.column_stack([g_r * ex, g_r * ey, g_h])
        return S, grad


Obstacle = Union[Sphere, Cylinder, RevolutionSolid]


# --------------------------------------------------------------------------------------------
# rounded-cylinder kernel (spheres and cylinders)
# --------------------------------------------------------------------------------------------
def _rounded_grad(D0, D1, D2, rho, a, b, ap, bp, n):
    """dS/dP for the rounded-cylinder formula; arrays of any common shape. Returns (gx, gy, gz)."""
    outside = n > 0.0
    if outside.all():
        gr = ap / n
        gz = bp / n
    else:  # inside the box (cylinder) or exactly at a sphere centre: nearest face
        nsafe = np.where(outside, n, 1.0)
        gr = np.where(outside, ap / nsafe, a >= b)
        gz = np.where(outside, bp / nsafe, a < b)
    gz = gz * np.copysign(1.0, D2)
    pos = rho > 0.0
    if pos.all():
        f = gr / rho
        return f * D0, f * D1, gz
    rsafe = np.where(pos, rho, 1.0)
    return (
        np.where(pos, gr * D0 / rsafe, gr),
        np.where(pos, gr * D1 / rsafe, 0.0),
        gz,
    )


def _single_rounded(center, a0, b0, r0, points):
    P = _as_points(points)
    D = P - np.asarray(center)
    rho = np.hypot(D[:, 0], D[:, 1])
    a = rho - a0
    b = np.abs(D[:, 2]) - b0
    ap = np.maximum(a, 0.0)
    bp = np.maximum(b, 0.0)
    n = np.hypot(ap, bp)
    S = n + np.minimum(np.maximum(a, b), 0.0) - r0
    gx, gy, gz = _rounded_grad(D[:, 0], D[:, 1], D[:, 2], rho, a, b, ap, bp, n)
    return S, np.column_stack([gx, gy, np.broadcast_to(gz, gx.shape)])


# --------------------------------------------------------------------------------------------
# penalty (22)
# --------------------------------------------------------------------------------------------
PenaltyFn = Callable[[np.ndarray, np.ndarray, np.ndarray], "tuple[np.ndarray, np.ndarray]"]
"""penalty(c, eps, rho) -> (kappa, dkappa/dc), elementwise and broadcasting.

Requirements (Sec. 3.2): kappa >= 0, continuous, kappa = 0 for c >= eps, increasing as c
decreases; C^1 so that (21) is continuous.
"""


def quadratic_penalty(c, eps, rho):
    """Paper's (22): kappa = rho (c - eps)^2 for c <= eps, 0 otherwise; returns (kappa, dkappa/dc)."""
    t = np.minimum(np.subtract(c, eps), 0.0)
    rt = rho * t
    return rt * t, 2.0 * rt


class PerturbationResult:
    """Result of :meth:`ObstacleSet.perturbation`.

    Attributes: ``qdd_o`` (n,) the perturbation (21); ``kappa_sum`` = sum_i kappa_i (the penalty
    part of V_l (23)); ``dkappa_dq`` (n,) = sum_i dkappa_i/dq. Properties (computed on first
    access, so the planner's hot path does not pay for them): ``min_clearance`` = min over all
    point-obstacle pairs of c = S - delta (exact; inf with no obstacles or points) and
    ``n_active`` = number of pairs with kappa' != 0 (inside a safety zone).
    """

    __slots__ = ("qdd_o", "kappa_sum", "dkappa_dq", "_c", "_dk", "_cmin", "_owner", "_points")

    def __init__(self, qdd_o, kappa_sum, dkappa_dq, c_cand=None, dk_cand=None, owner=None,
                 points=None, cmin=None):
        self.qdd_o = qdd_o
        self.kappa_sum = kappa_sum
        self.dkappa_dq = dkappa_dq
        self._c = c_cand  # (x, y): clearances x - y of the prefilter's candidate pairs
        self._dk = dk_cand  # an array zero exactly where kappa' is zero
        self._cmin = cmin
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
            cm = math.inf
            if self._c is not None:
                cm = float(np.min(self._c[0] - self._c[1]))
            if cm < self._owner._eps_min:
                self._cmin = cm
            else:
                self._cmin = self._owner.min_clearance(self._points)
            self._owner = self._points = None
        return self._cmin

    def __repr__(self) -> str:
        return (
            f"PerturbationResult(qdd_o={self.qdd_o!r}, kappa_sum={self.kappa_sum!r}, "
            f"n_active={self.n_active}, min_clearance={self.min_clearance!r})"
        )


# --------------------------------------------------------------------------------------------
# obstacle set
# --------------------------------------------------------------------------------------------
def _per_obstacle(name: str, value, J: int, positive: bool) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or a sequence of numbers, got {value!r}") from None
    if arr.ndim == 0:
        arr = np.full(J, float(arr))
    if arr.shape != (J,):
        raise ValueError(
            f"{name} must be a scalar or have one value per obstacle ({J}), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    if positive and np.any(arr <= 0.0):
        bad = int(np.argmax(arr <= 0.0))
        raise ValueError(f"{name} must be > 0, got {arr[bad]} for obstacle {bad}")
    return arr


class ObstacleSet:
    """A fixed set of obstacles with safety zones, vectorised over point-obstacle pairs.

    Parameters
    ----------
    obstacles : sequence of Sphere / Cylinder / RevolutionSolid
    safety_zone_m : zone radius from the obstacle's centre/axis, scalar or one per obstacle
        (paper: 0.5).
    delta_m : enlargement delta of (20) (paper: 0.005), >= 0.
    rho : penalty strength of (22), scalar or one per obstacle (the paper does not state it).
    penalty : the penalty function (see :data:`PenaltyFn`), default :func:`quadratic_penalty`.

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
        penalty: PenaltyFn = quadratic_penalty,
    ):
        obstacles = tuple(obstacles)
        for j, ob in enumerate(obstacles):
            if not isinstance(ob, (Sphere, Cylinder, RevolutionSolid)):
                raise ValueError(
                    f"obstacles[{j}] must be a Sphere, Cylinder or RevolutionSolid, got {ob!r}"
                )
        J = len(obstacles)
        d = _finite_float("delta_m", delta_m)
        if d < 0.0:
            raise ValueError(f"delta_m must be >= 0, got {delta_m!r}")
        if not callable(penalty):
            raise ValueError(f"penalty must be callable, got {penalty!r}")
        self.obstacles = obstacles
        self.delta_m = d
        self.safety_zone_m = _per_obstacle("safety_zone_m", safety_zone_m, J, positive=True)
        self.rho = _per_obstacle("rho", rho, J, positive=True)
        self.penalty_fn = penalty
        self.eps = np.array(
            [ob.zone_threshold(sz, d) for ob, sz in zip(obstacles, self.safety_zone_m)],
            dtype=float,
        ).reshape(J)
        self._eps_min = float(self.eps.min()) if J else math.inf
        self._ref = np.array([ob.reference_point for ob in obstacles], dtype=float).reshape(J, 3)

        # Prefilter of (21): an ellipsoid around every safety zone (the zone is {S <= eps + delta});
        # a point outside it has kappa = 0 for that obstacle. For a sphere it is the zone itself;
        # for a cylinder-like zone (radius a, half-height b about its mid-point) the smallest
        # enclosing ellipsoid of its bounding cylinder, semi-axes sqrt(3/2) a and sqrt(3) b.
        # E_lj = sum_k ((p_k - c_k) / s_k)^2 = (p*p) . w_j - 2 p . (w_j c_j) + w_j . c_j^2, so all
        # pairs cost two (L, 3) @ (3, J) products. The relative slack 1e-6 on the semi-axes
        # covers the round-off of the expanded form for coordinates up to ~1 km.
        ell = np.zeros((7, J))
        for j, ob in enumerate(obstacles):
            thk = self.eps[j] + d
            if isinstance(ob, Sphere):
                sr = sz_ = ob.radius_m + thk
            else:
                if isinstance(ob, RevolutionSolid):
                    rxy, hz = ob.characteristic_radius_m, 0.5 * ob.height_m
                else:
                    rxy, hz = ob.radius_m, 0.5 * ob.height_m
                sr, sz_ = math.sqrt(1.5) * (rxy + thk), math.sqrt(3.0) * (hz + thk)
            sr *= 1.0 + 1e-6  # slack against round-off in the expanded quadratic form
            sz_ *= 1.0 + 1e-6
            w = np.array([1.0 / sr**2, 1.0 / sr**2, 1.0 / sz_**2])
            cj = np.asarray(ob.reference_point)
            ell[0:3, j] = w
            ell[3:6, j] = -2.0 * w * cj
            ell[6, j] = float(w @ (cj * cj))
        self._ell_q = ell[0:3].copy()
        self._ell_l = ell[3:6].copy()
        self._ell_thr = 1.0 - ell[6]
        self._pair_cache: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

        # spheres and cylinders share the rounded-cylinder kernel; per-obstacle table (J, 11):
        # 0 a, 1 b, 2 rounding + delta, 3 -b, 4 rounding + delta + eps, 5 2 rho, 6 eps, 7 rho,
        # 8:11 reference point (kernel columns 0-4 unused for revolution solids)
        self._is_rev = np.array([isinstance(ob, RevolutionSolid) for ob in obstacles], dtype=bool)
        self._prim_only = not self._is_rev.any()
        tab = np.zeros((J, 11))
        for j, ob in enumerate(obstacles):
            if not self._is_rev[j]:
                a0, b0, r0 = ob._rounded_params()
                tab[j, :5] = (a0, b0, r0 + d, -b0, r0 + d + self.eps[j])
        tab[:, 5] = 2.0 * self.rho
        tab[:, 6] = self.eps
        tab[:, 7] = self.rho
        tab[:, 8:11] = self._ref
        self._tab = tab
        for arr in (self.eps, self.rho, self.safety_zone_m):
            arr.setflags(write=False)  # baked into the tables above
        self._prim_idx = np.flatnonzero(~self._is_rev)
        self._rev_idx = np.flatnonzero(self._is_rev)
        cp = np.array([obstacles[j].center for j in self._prim_idx], dtype=float).reshape(-1, 3)
        self._pC = [cp[:, k].reshape(-1, 1).copy() for k in range(3)]  # (Jp, 1) each
        self._pA = tab[self._prim_idx, 0].reshape(-1, 1).copy()
        self._pB = tab[self._prim_idx, 1].reshape(-1, 1).copy()
        self._pRd = tab[self._prim_idx, 2].reshape(-1, 1).copy()

    # ----------------------------------------------------------------------------------
    @property
    def kernel_table(self) -> np.ndarray | None:
        """(J, 11) parameter table for ``pair_kernel`` when it applies (spheres and cylinders
        only, the penalty (22)); None otherwise."""
        if self._prim_only and self.penalty_fn is quadratic_penalty and self.n_obstacles:
            return self._tab
        return None

    @property
    def n_obstacles(self) -> int:
        return len(self.obstacles)

    def __len__(self) -> int:
        return len(self.obstacles)

    def _rho_arg(self, rho) -> np.ndarray:
        if rho is None:
            return self.rho
        return _per_obstacle("rho", rho, self.n_obstacles, positive=True)

    # --- distances (all pairs, exact) -------------------------------------------------
    def _prim_all(self, P, with_grad: bool):
        """Clearance of all points to all spheres/cylinders, (Jp, L) layout; optional grad."""
        PT = P.T
        D0 = PT[0] - self._pC[0]
        D1 = PT[1] - self._pC[1]
        D2 = PT[2] - self._pC[2]
        rho = D0 * D0
        rho += D1 * D1
        np.sqrt(rho, out=rho)
        a = rho - self._pA
        b = np.abs(D2)
        b -= self._pB
        ap = np.maximum(a, 0.0)
        bp = np.maximum(b, 0.0)
        n = np.hypot(ap, bp)
        c = np.maximum(a, b)
        np.minimum(c, 0.0, out=c)
        c += n
        c -= self._pRd
        if not with_grad:
            return c, None
        return c, _rounded_grad(D0, D1, D2, rho, a, b, ap, bp, n)

    def clearance(self, points) -> tuple[np.ndarray, np.ndarray]:
        """c_lj = S_j(P_l) - delta (20): (L, J), and its gradient dc/dP = dS/dP: (L, J, 3)."""
        P = _as_points(points)
        L, J = P.shape[0], self.n_obstacles
        c = np.empty((J, L))
        grad = np.empty((L, J, 3))
        if self._prim_idx.size:
            cp, (gx, gy, gz) = self._prim_all(P, True)
            c[self._prim_idx] = cp
            grad[:, self._prim_idx, 0] = gx.T
            grad[:, self._prim_idx, 1] = gy.T
            grad[:, self._prim_idx, 2] = gz.T
        for j in self._rev_idx:
            S, g = self.obstacles[j].signed_distance(P)
            c[j] = S - self.delta_m
            grad[:, j, :] = g
        return c.T, grad

    def signed_distance(self, points) -> tuple[np.ndarray, np.ndarray]:
        """S_j(P_l) (19) as signed distance: (L, J), and dS/dP: (L, J, 3)."""
        c, g = self.clearance(points)
        return c + self.delta_m, g

    def clearance_values(self, points) -> np.ndarray:
        """c (L, J) without gradients (cheaper)."""
        P = _as_points(points)
        L, J = P.shape[0], self.n_obstacles
        if self._prim_only and J:
            return self._prim_all(P, False)[0].T
        c = np.empty((J, L))
        if self._prim_idx.size:
            c[self._prim_idx] = self._prim_all(P, False)[0]
        for j in self._rev_idx:
            c[j] = self.obstacles[j].signed_distance(P)[0] - self.delta_m
        return c.T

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
        P = _as_points(points)
        diff = P[:, None, :] - self._ref
        return np.sqrt(np.einsum("ljk,ljk->lj", diff, diff).min(axis=0))

    # --- penalty ------------------------------------------------------------------------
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

    # --- perturbation (21) -------------------------------------------------------------
    def perturbation(self, points, point_jacobians, q_dot, rho=None) -> PerturbationResult:
        """Acceleration perturbation (21): qdd_o = -sum_i dkappa_i/dq - (sum_i kappa_i) q_dot.

        points (L, 3) world points P_l(q); point_jacobians (L, 3, n) = dP_l/dq; q_dot (n,);
        rho: None (the set's), scalar or (J,) override of the penalty strength.

        An ellipsoid test of all pairs against the safety zones (one (L, 7) @ (7, J) matmul)
        selects the candidate pairs; exact distances, penalties and gradients are computed for
        those only, then dkappa/dq = sum_k kappa'_k grad S_k^T J_{l_k} in one matmul.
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
        J = self.n_obstacles
        if J == 0 or L == 0:
            return PerturbationResult(np.zeros(n_q), 0.0, np.zeros(n_q), cmin=math.inf)

        idx = self._candidates(P)
        if idx.size == 0:
            z = np.zeros(n_q)
            return PerturbationResult(z, 0.0, z.copy(), owner=self, points=P)
        l_of, j_of, tab_lj = self._pair_index(L)
        li = l_of.take(idx)
        T = tab_lj.take(idx, axis=0)  # (K, 11) per-pair parameters, see __init__
        d = P.take(li, axis=0)
        d -= T[:, 8:11]  # (K, 3) = P - reference point of the obstacle
        rho_k = None if rho_all is None else rho_all.take(j_of.take(idx))

        if self._prim_only and self.penalty_fn is quadratic_penalty:
            # fused kernel + (22): the common case, fewest numpy calls
            d0, d1, d2 = d[:, 0], d[:, 1], d[:, 2]
            rho = np.hypot(d0, d1)
            ap = rho - T[:, 0]
            np.maximum(ap, 0.0, out=ap)
            vz = np.maximum(d2, T[:, 3])
            np.minimum(vz, T[:, 1], out=vz)
            np.subtract(d2, vz, out=vz)
            n = np.hypot(ap, vz)
            if np.minimum.reduce(n * rho) > 0.0:  # outside every core, off every axis
                t = n - T[:, 4]  # c - eps
                np.minimum(t, 0.0, out=t)
                k2 = t * (T[:, 5] if rho_k is None else 2.0 * rho_k)  # kappa' = 2 rho (c - eps)
                ksum = 0.5 * float(t @ k2)  # sum kappa = sum rho (c - eps)^2
                w = k2 / n
                s_ = w * ap
                s_ /= rho
                G = d * s_[:, None]  # kappa' grad S: horizontal part
                G[:, 2] = w * vz
                dk_dq = G.reshape(-1) @ Jac.take(li, axis=0).reshape(-1, n_q)
                return PerturbationResult(
                    -dk_dq - ksum * qd, ksum, dk_dq, (n, T[:, 2]), t, self, P
                )
        if self._prim_only:
            c, G = self._pairs_prim(d, T)
        else:
            ji = j_of.take(idx)
            rev = self._is_rev.take(ji)
            c = np.empty(ji.size)
            G = np.empty((ji.size, 3))
            pm = ~rev
            if pm.any():
                c[pm], G[pm] = self._pairs_prim(d[pm], T[pm])
            for j in np.unique(ji[rev]):
                sel = np.flatnonzero(ji == j)
                S, g = self.obstacles[j].signed_distance(P.take(li[sel], axis=0))
                c[sel] = S - self.delta_m
                G[sel] = g
        kap, dkap = self.penalty_fn(c, T[:, 6], T[:, 7] if rho_k is None else rho_k)
        G *= dkap[:, None]  # (K, 3): kappa'_k grad S_k
        dk_dq = G.reshape(-1) @ Jac.take(li, axis=0).reshape(-1, n_q)
        ksum = float(np.add.reduce(kap))
        return PerturbationResult(-dk_dq - ksum * qd, ksum, dk_dq, (c, 0.0), dkap, self, P)

    def _candidates(self, P) -> np.ndarray:
        """Flat indices l * J + j of the pairs whose point lies in obstacle j's prefilter."""
        E = np.dot(P * P, self._ell_q)
        E += np.dot(P, self._ell_l)
        return np.flatnonzero(E < self._ell_thr)

    def _pair_index(self, L: int):
        """(l of pair, j of pair, parameter table row of pair) for flat pair index l * J + j."""
        pi = self._pair_cache.get(L)
        if pi is None:
            J = self.n_obstacles
            pi = (np.repeat(np.arange(L), J), np.tile(np.arange(J), L), np.tile(self._tab, (L, 1)))
            if len(self._pair_cache) > 8:
                self._pair_cache.clear()
            self._pair_cache[L] = pi
        return pi

    def _pairs_prim(self, d, T):
        """Exact clearance (K,) and dS/dP (K, 3) of candidate pairs (spheres/cylinders).

        d (K, 3) = P - centre, T (K, 8) the per-pair table rows. With v = P - (closest point
        of the core, a disc or segment or point): horizontal part ap e_rho, vertical part
        vz = d_z - clip(d_z, -b, b); outside the core S = |v| - rounding and grad S = v/|v|.
        """
        d0, d1, d2 = d[:, 0], d[:, 1], d[:, 2]
        rho = np.hypot(d0, d1)
        a = rho - T[:, 0]
        ap = np.maximum(a, 0.0)
        vz = np.maximum(d2, T[:, 3])
        np.minimum(vz, T[:, 1], out=vz)
        np.subtract(d2, vz, out=vz)
        n = np.hypot(ap, vz)
        q = n * rho
        if np.minimum.reduce(q) > 0.0:  # usual case: outside the core, off the axis
            c = n - T[:, 2]
            w = 1.0 / n
            s = ap * w
            s /= rho
            G = d * s[:, None]
            G[:, 2] = vz * w
            return c, G
        b = np.abs(d2) - T[:, 1]
        bp = np.abs(vz)
        c = np.minimum(np.maximum(a, b), 0.0)
        c += n
        c -= T[:, 2]
        gx, gy, gz = _rounded_grad(d0, d1, d2, rho, a, b, ap, bp, n)
        G = np.empty(d.shape)
        G[:, 0] = gx
        G[:, 1] = gy
        G[:, 2] = gz
        return c, G

    def __repr__(self) -> str:
        return (
            f"ObstacleSet({len(self.obstacles)} obstacles, safety_zone_m={self.safety_zone_m.tolist()}, "
            f"delta_m={self.delta_m}, rho={self.rho.tolist()})"
        )
