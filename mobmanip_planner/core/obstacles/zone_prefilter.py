"""Which point-obstacle pairs can lie in a safety zone: the prefilter of the perturbation (21).

A point outside obstacle j's zone {S_j <= eps_j + delta} has kappa = 0 for it (22), so (21)
needs exact distances only for the pairs that pass this test. Each zone is enclosed in an
ellipsoid about the obstacle's reference point (semi-axes from ``Solid.zone_semi_axes_m``);
E_lj = sum_k ((p_k - c_k) / s_k)^2 = (p*p) . w_j - 2 p . (w_j c_j) + w_j . c_j^2, so all pairs
cost two (L, 3) @ (3, J) products. The relative slack 1e-6 on the semi-axes covers the
round-off of the expanded form for coordinates up to ~1 km.
"""

from __future__ import annotations

import numpy as np

SEMI_AXIS_SLACK = 1e-6


class ZonePrefilter:
    """``candidates(P)``: flat indices l * J + j of the pairs whose point may be in zone j."""

    def __init__(self, obstacles, zone_thickness_m: np.ndarray):
        n_obstacles = len(obstacles)
        self._quadratic = np.zeros((3, n_obstacles))
        self._linear = np.zeros((3, n_obstacles))
        constant = np.zeros(n_obstacles)
        for j, obstacle in enumerate(obstacles):
            horizontal, vertical = obstacle.zone_semi_axes_m(float(zone_thickness_m[j]))
            semi_axes = np.array([horizontal, horizontal, vertical]) * (1.0 + SEMI_AXIS_SLACK)
            weight = 1.0 / semi_axes**2
            centre = np.asarray(obstacle.reference_point, dtype=float)
            self._quadratic[:, j] = weight
            self._linear[:, j] = -2.0 * weight * centre
            constant[j] = float(weight @ (centre * centre))
        self._threshold = 1.0 - constant

    def candidates(self, points: np.ndarray) -> np.ndarray:
        E = np.dot(points * points, self._quadratic)
        E += np.dot(points, self._linear)
        return np.flatnonzero(E < self._threshold)
