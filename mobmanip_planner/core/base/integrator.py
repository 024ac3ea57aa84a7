"""Fixed-step classical Runge-Kutta (RK4) for second-order systems q_ddot = a(q, q_dot).

Fixed steps keep offline and live runs identical step for step; RK4's O(h^4) local error
at h = 10 ms keeps the end-effector error within ~1e-8 m of the analytic solution of (14)
(2.6e-9 m with the sim-2 gains, 2e-8 m with the sim-1 gains) and |A q_dot| below 1e-8 with the
sim-2 gains (4e-8 with sim 1) (measured in test_integrator.py / test_planning_law.py).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

Acceleration = Callable[[np.ndarray, np.ndarray], np.ndarray]


def rk4_step(acceleration: Acceleration, q: np.ndarray, q_dot: np.ndarray, h: float):
    """One RK4 step of length ``h``; returns (q, q_dot, q_ddot at the start of the step)."""
    a1 = acceleration(q, q_dot)
    v2 = q_dot + 0.5 * h * a1
    a2 = acceleration(q + 0.5 * h * q_dot, v2)
    v3 = q_dot + 0.5 * h * a2
    a3 = acceleration(q + 0.5 * h * v2, v3)
    v4 = q_dot + h * a3
    a4 = acceleration(q + h * v3, v4)
    q_next = q + h / 6.0 * (q_dot + 2 * v2 + 2 * v3 + v4)
    q_dot_next = q_dot + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
    return q_next, q_dot_next, a1


def rk4_first_order(rate: Callable[[np.ndarray], np.ndarray], x: np.ndarray, h: float) -> np.ndarray:
    """One RK4 step of x_dot = rate(x) (Galicki's velocity field (32))."""
    k1 = rate(x)
    k2 = rate(x + 0.5 * h * k1)
    k3 = rate(x + 0.5 * h * k2)
    k4 = rate(x + h * k3)
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
