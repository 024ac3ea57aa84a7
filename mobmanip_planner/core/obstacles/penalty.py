r"""The obstacle penalty kappa(c) of (22), whose gradient is the push of the perturbation (21).

The paper's (22) is kappa = rho (c - eps)^2 for c <= eps, 0 otherwise
(:func:`quadratic_penalty`). Its push dkappa/dc = 2 rho (c - eps) is continuous but has a kink
at the safety-zone boundary c = eps (d^2 kappa / dc^2 jumps from 0 to 2 rho), so the obstacle
acceleration of (21) enters with a jump in its rate, and so do the controls.

This package uses the cubic penalty (:func:`cubic_penalty`, the default everywhere)

.. math::

    \kappa(c) = \frac{2 \rho}{3 \varepsilon} (\varepsilon - c)^3 \quad (c < \varepsilon),
    \qquad \frac{d\kappa}{dc} = -\frac{2 \rho}{\varepsilon} (\varepsilon - c)^2,

which is C^2: the push and its derivative vanish at c = eps, so it enters without jumps. It
keeps the requirements of Sec. 3.2 (kappa >= 0, zero for c >= eps, increasing as c decreases)
and hence the Lyapunov argument (23)-(25).

Choice of the scale 2 rho / (3 eps): the push at the obstacle's (enlarged) surface c = 0 is
then |dkappa/dc| = 2 rho eps, exactly that of the quadratic (22) with the same rho, for every
eps. So the case's rho = 3000 keeps its meaning: with the paper's scene (eps = 0.5 - 0.25 -
0.005 = 0.245 m) the push at the surface stays 2 * 3000 * 0.245 = 1470 m^-1 s^-2 (times
grad S^T J); half-way into the zone (c = eps/2) it is 367.5 instead of 735, and the
penalty at the surface is kappa(0) = (2/3) rho eps^2 = 120.05 s^-2 instead of 180.08 (the
damping -(sum kappa) q_dot of (21) is a third weaker there).

The compiled pair kernel (``pair_kernel.py``) evaluates the same formula: :data:`C_SOURCE`
below, with the coefficient 2 rho / (3 eps) computed by :func:`penalty_coefficient` into its
table (``kernel_table.py``), so both paths share one definition.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = [
    "PenaltyFn",
    "quadratic_penalty",
    "cubic_penalty",
    "penalty_coefficient",
    "COMPILED_PENALTY",
    "C_SOURCE",
]

PenaltyFn = Callable[[np.ndarray, np.ndarray, np.ndarray], "tuple[np.ndarray, np.ndarray]"]
"""penalty(c, eps, rho) -> (kappa, dkappa/dc), elementwise and broadcasting.

Requirements (Sec. 3.2): kappa >= 0, continuous, kappa = 0 for c >= eps, increasing as c
decreases; C^1 so that (21) is continuous.
"""

#: kappa = SURFACE_PUSH_MATCH * rho / eps * (eps - c)^3 pushes at c = 0 as (22) does: 3 * (2/3) = 2
SURFACE_PUSH_MATCH = 2.0 / 3.0


def quadratic_penalty(c, eps, rho):
    """The paper's (22): kappa = rho (c - eps)^2 for c <= eps, 0 otherwise; returns (kappa, dkappa/dc)."""
    t = np.minimum(np.subtract(c, eps), 0.0)
    rt = rho * t
    return rt * t, 2.0 * rt


def penalty_coefficient(eps, rho):
    """The factor 2 rho / (3 eps) of :func:`cubic_penalty` (kappa = factor * (eps - c)^3)."""
    return SURFACE_PUSH_MATCH * np.asarray(rho, dtype=float) / eps


def cubic_penalty(c, eps, rho):
    """kappa = 2 rho / (3 eps) (eps - c)^3 for c < eps, 0 otherwise (C^2 at c = eps; see the module
    docstring); returns (kappa, dkappa/dc)."""
    depth = np.maximum(np.subtract(eps, c), 0.0)
    k1 = penalty_coefficient(eps, rho) * depth * depth
    return k1 * depth, -3.0 * k1


#: the penalty the compiled pair kernel implements (its table holds :func:`penalty_coefficient`)
COMPILED_PENALTY = cubic_penalty

#: :func:`cubic_penalty` in C, for depth = eps - c > 0 (the kernel skips depth <= 0, kappa = 0 there)
C_SOURCE = r"""
static inline double mm_penalty(double depth, double coefficient, double *dkappa_dc)
{
    double k1 = coefficient * depth * depth;   /* coefficient = 2 rho / (3 eps) (penalty.py) */
    *dkappa_dc = -3.0 * k1;
    return k1 * depth;
}
"""
