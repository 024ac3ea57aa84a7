r"""The route's time law from the dynamics (8) and the torque limits (issue 20, item 1): TOPP-RA.

The speed along a route's end-effector path is bounded by what the actuators give, not by a
constant ceiling. The law (26) resolves the redundancy, so the configuration path q(s) along
the end-effector's arc length s is the law's own: it is traced once, kinematically and slowly
(``QUASI_STATIC_SPEED_M_S``), from the planned state with the route's ``PathTarget``. TOPP-RA
(``toppra``) then finds the largest s_dot(s) for which the controls (29),

.. math::  u = (N^T B)^{-1} N^T (M(q) (q'' \dot s^2 + q' \ddot s) + F(q, q' \dot s)),

stay within u_hold(q) + (1 - headroom) (u_max - u_hold(q)) and the same below (u_hold: (29) at
rest): ``headroom`` of each actuator's remaining range is left to the feedback.

Not wired into the planner yet. Measured on the paper scene's route (6.34 m, Dubins): tracing
0.5 s, TOPP-RA 0.03-0.1 s; T_TOPP 4.53 s at the full limits, 4.78 s with 10 % headroom (the
runs take 12.3 s, sim2, and 12.0 s, online_scaling). Fed to the route's jerk-limited filter as
its speed limit (a trial, reverted): online_scaling 9.8-18 s, but control ripple 5-10 % and
stalls; the filter's 0.1 s response and 0.15 m preview overshoot the profile where it drops
(by 0.87 m/s on a 2.3 m test path), the planner's speed cap (headroom 0.85) cuts in and out,
and the profile holds for the quasi-static q(s), not for the law's q(t) at speed (how far
they part was not measured). What is missing: a time law that follows the profile exactly
(e.g. s(t) integrated from TOPP-RA's own s_ddot, jerk-smoothed ahead of time), and the
planner's speed cap only as a guard.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np

#: the pace at which the configuration path q(s) is traced (m/s of the end-effector target)
QUASI_STATIC_SPEED_M_S = 0.15
#: TOPP-RA grid points along the path (its constraints hold at the grid points)
GRIDPOINTS = 1000
#: configuration waypoints of the spline TOPP-RA is given
WAYPOINTS = 300


@dataclass(frozen=True)
class SpeedProfile:
    """s_dot_max(s) on a grid of the path's arc length (m, m/s), and the status of its search."""

    s_m: np.ndarray
    speed_m_s: np.ndarray
    accel_m_s2: float  # the largest |s_ddot| = |v dv/ds| along it
    duration_s: float  # TOPP-RA's time along it, at rest at both ends
    compute_s: float
    status: str = "ok"


def configuration_path(controller, path_factory, q0, gains, avoidance=None, h: float = 0.01):
    """(s, q(s)): the law's configuration along a fresh ``path_factory()`` target traced at
    ``QUASI_STATIC_SPEED_M_S`` from q0 at rest, kinematically (no plant, no limits)."""
    path, model = path_factory(), controller.law.model
    q, q_dot = np.array(q0, dtype=float), np.zeros(model.n)
    s_values, q_values = [0.0], [q.copy()]
    steps = int(3 * path.length_m / QUASI_STATIC_SPEED_M_S / h) + 1000
    for _ in range(steps):
        target = path.advance(h, QUASI_STATIC_SPEED_M_S)
        push, damping = (avoidance(q, q_dot)[:2]) if avoidance is not None else (np.zeros(model.n), 0.0)
        motion = controller.advance(
            q, q_dot, target, gains, push, damping, None, model, h, platform_target=path.platform_target()
        )
        q, q_dot = motion.q_next, motion.q_dot_next
        if path.s > s_values[-1] + 1e-4:
            s_values.append(path.s)
            q_values.append(q.copy())
        if path.finished:
            break
    controller.reset()
    return np.array(s_values), np.array(q_values)


def speed_profile(law, dynamics, s_values, q_values, headroom: float = 0.1) -> SpeedProfile:
    """TOPP-RA along q(s) under the control limits less ``headroom`` (module docstring)."""
    import toppra
    import toppra.algorithm
    import toppra.constraint

    logging.getLogger("toppra").setLevel(logging.WARNING)
    started = time.perf_counter()
    model = law.model
    u_min, u_max = np.asarray(model.u_min, float), np.asarray(model.u_max, float)
    nu, zeros = len(u_min), np.zeros(model.n)
    pick = np.unique(np.linspace(0, len(s_values) - 1, WAYPOINTS).astype(int))
    spline = toppra.SplineInterpolator(s_values[pick], q_values[pick])
    F = np.vstack([np.eye(nu), -np.eye(nu)])

    def bounds(q):
        hold = np.asarray(dynamics.controls(q, zeros, zeros), dtype=float)
        high = hold + (1.0 - headroom) * (u_max - hold)
        low = hold - (1.0 - headroom) * (hold - u_min)
        return np.concatenate([high, -low])

    constraint = toppra.constraint.SecondOrderConstraint(
        lambda q, qd, qdd: np.asarray(dynamics.controls(q, qd, qdd), dtype=float),
        lambda q: F,
        bounds,
        dof=model.n,
    )
    grid = np.linspace(s_values[0], s_values[-1], GRIDPOINTS + 1)
    algorithm = toppra.algorithm.TOPPRA(
        [constraint], spline, gridpoints=grid, parametrizer="ParametrizeConstAccel"
    )
    trajectory = algorithm.compute_trajectory(0.0, 0.0)
    compute_s = time.perf_counter() - started
    if trajectory is None:
        return SpeedProfile(grid, np.zeros_like(grid), 0.0, math.inf, compute_s, "infeasible")
    speed = np.asarray(algorithm.problem_data.sd_vec, dtype=float)
    accel = np.abs(speed[:-1] * np.diff(speed) / np.diff(grid))
    return SpeedProfile(grid, speed, float(np.max(accel)), float(trajectory.duration), compute_s)
