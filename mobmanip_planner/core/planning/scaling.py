r"""Control constraints (Sec. 3.3): trajectory scaling through the gains, (29)-(31).

With the law split as q_ddot = q_ddot_free - G (lambda_v E_dot + lambda_l E) (see
``PlanningLaw.terms``) and u = N^#(M q_ddot + F) of (29), the controls are affine in the
gains, which is (31): u = b - a_V lambda_v - a_L lambda_l.

The paper's constant gains of simulation 2 are those of simulation 1 scaled as a change of
time scale c: (3.6, 3.0) -> (2.2, 1.1) is lambda_v' = c lambda_v, lambda_l' = c^2 lambda_l with
c = 0.61 (2.2 / 3.6 = 0.611, 1.1 / 3.0 = 0.367 = 0.61^2). This module keeps that one-parameter
family, which preserves the shape (damping ratio) of the error dynamics (14):

* ``core/gain_search.largest_constant_scale`` — the paper's procedure: the largest c for which (7) holds
  along the whole planned motion (bisection over offline runs), to be rounded down.
* :class:`OnlineScaling` — beyond the paper: c chosen at every control step from (31) as the
  largest value in [c_min, 1] for which the planned controls of that step stay within a margin
  of the limits, rate-limited so that the gains (and the controls) stay continuous.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..law.planning_law import Gains


def scaled_gains(nominal: Gains, c: float) -> Gains:
    """Gains of the time scale c: (c lambda_v, c^2 lambda_l, lambda_ll)."""
    return Gains(c * nominal.lambda_v, c * c * nominal.lambda_l, nominal.lambda_ll)


@dataclass
class OnlineScaling:
    """Choose the time scale c of the gains at each control step from (31)."""

    nominal: Gains
    c_min: float = 0.15
    margin: float = 0.97  # planned controls within this fraction of the limits
    rise_per_s: float = 1.0  # how fast c may grow
    fall_per_s: float = 3.0  # how fast c may shrink
    grid: int = 60

    def __post_init__(self):
        self.c = None
        self._grid = np.linspace(self.c_min, 1.0, self.grid)

    def choose(self, law, dynamics, q, q_dot, target, q_ddot_o, period_s: float) -> Gains:
        P, P_dot, P_ddot = target
        free, G, E_dot, E = law.terms(q, q_dot, P, P_dot, P_ddot, self.nominal.lambda_ll, q_ddot_o)
        NM, NF = dynamics.control_map(q, q_dot)  # u = N#M q_ddot + N#F, (29)
        NMG = NM @ G
        b = NM @ free + NF
        a_v = NMG @ (self.nominal.lambda_v * E_dot)
        a_l = NMG @ (self.nominal.lambda_l * E)
        c = self._grid[:, None]
        u = b - c * a_v - c * c * a_l  # (grid, n-k): (31)
        lo, hi = self.margin * law.model.u_min, self.margin * law.model.u_max
        excess = np.max(np.maximum(u - hi, 0) + np.maximum(lo - u, 0), axis=1)
        feasible = np.flatnonzero(excess <= 0)
        wanted = self._grid[feasible[-1]] if feasible.size else self._grid[np.argmin(excess)]
        if self.c is None:
            self.c = wanted
        else:
            self.c = float(
                np.clip(wanted, self.c - self.fall_per_s * period_s, self.c + self.rise_per_s * period_s)
            )
        return scaled_gains(self.nominal, self.c)
