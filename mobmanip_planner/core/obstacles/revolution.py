"""Solid of revolution about a vertical axis, and its signed distance S(P) (19). Pure numpy."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import PchipInterpolator

from .checks import as_points, vec3
from .solid import MarkerGeometry, Solid


@dataclass(frozen=True)
class RevolutionSolid(Solid):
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

    type_name = "revolution"
    written_keys = ("center", "profile")  # a scenario's ``center`` is the base of the axis

    def __post_init__(self):
        object.__setattr__(self, "base", vec3("RevolutionSolid.base", self.base))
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

    @classmethod
    def from_spec(cls, spec) -> "RevolutionSolid":
        return cls(base=spec.center, profile=spec.profile)

    @property
    def height_m(self) -> float:
        return self.profile[-1][0]

    @property
    def characteristic_radius_m(self) -> float:
        """Largest radius of the profile: that of its samples (PCHIP never overshoots them)."""
        return max(r for _, r in self.profile)

    @property
    def reference_point(self) -> tuple[float, float, float]:
        return (self.base[0], self.base[1], self.base[2] + 0.5 * self.height_m)

    @property
    def axis_z_range_m(self) -> tuple[float, float]:
        return (self.base[2], self.base[2] + self.height_m)

    @property
    def bottom_z_m(self) -> float:
        return self.base[2]

    def marker_geometry(self) -> MarkerGeometry:
        """A TRIANGLE_LIST mesh at the base, heights measured up from it; the profile goes in its text."""
        return MarkerGeometry("triangle_list", self.base, (1.0, 1.0, 1.0), self.profile)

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
        P = as_points(points)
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
