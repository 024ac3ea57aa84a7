"""TOPP-RA (``toppra``, imported only here) for the bench: the planned path of a run (its q_ref)
retimed time-optimally under the same control limits u_min <= u <= u_max with u from (29)
(``Dynamics.controls``); ``*_T_over_topp`` in ``bench.py`` is the run's task time over that optimum."""

from __future__ import annotations

import time

import numpy as np

from .core import assemble


#: a jump larger than this in any coordinate between two control steps (100 m/s or rad/s at
#: 100 Hz) is a blown-up plan (e.g. the step before a fault), not motion
MAX_STEP_JUMP = 1.0


def clean_path(path: np.ndarray) -> np.ndarray:
    """The recorded path up to its first non-finite point or impossible jump."""
    path = np.asarray(path, dtype=float)
    bad = ~np.all(np.isfinite(path), axis=1)
    if len(path) > 1:
        bad[1:] |= (
            np.max(np.abs(np.diff(np.where(np.isfinite(path), path, 0.0), axis=0)), axis=1) > MAX_STEP_JUMP
        )
    first_bad = np.flatnonzero(bad)
    return path[: first_bad[0]] if first_bad.size else path


def _path_waypoints(path: np.ndarray, count: int = 150) -> tuple[np.ndarray, np.ndarray]:
    """~``count`` waypoints of a recorded path (K, n), equally spaced in the arc length of the
    reduced coordinates s = q[3:] (each scaled by its range along the path); returns
    (path parameter in [0, 1], waypoints (count, n))."""
    path = clean_path(path)
    if len(path) < 4:
        raise ValueError("recorded path has fewer than 4 finite points")
    s = path[:, 3:]
    scale = np.ptp(s, axis=0)
    scale = np.where(scale > 1e-9, scale, 1.0)
    steps = np.linalg.norm(np.diff(s / scale, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    if arc[-1] <= 0:
        raise ValueError("recorded path does not move")
    keep = np.concatenate([[True], np.diff(arc) > 1e-12])  # strictly increasing arc length
    arc, path = arc[keep], path[keep]
    targets = np.linspace(0.0, arc[-1], count)
    waypoints = np.column_stack([np.interp(targets, arc, path[:, j]) for j in range(path.shape[1])])
    return targets / arc[-1], waypoints


#: TOPP-RA grid: constraints hold at the gridpoints only; on the wiggly paths of the paper scene
#: 300 points let the controls between them reach 1.6x the limits, 2000 keep them within a few %
TOPP_GRIDPOINTS = 2000
TOPP_WAYPOINTS = 150


def time_optimal(
    path: np.ndarray, gridpoints: int = TOPP_GRIDPOINTS, waypoints: int = TOPP_WAYPOINTS
) -> dict:
    """TOPP-RA retiming of a recorded path under the control limits; returns figures."""
    import logging

    import toppra
    import toppra.algorithm
    import toppra.constraint

    logging.getLogger("toppra").setLevel(logging.WARNING)
    from .core.io.summary import control_ratio

    law = assemble.law_of()
    model = law.model
    dynamics = assemble.dynamics_of(law)
    u_min, u_max = np.asarray(model.u_min, float), np.asarray(model.u_max, float)
    nu = u_min.size

    t0 = time.perf_counter()
    recorded = len(path)
    path = clean_path(path)
    ss, wps = _path_waypoints(path, waypoints)
    spline = toppra.SplineInterpolator(ss, wps)
    F = np.vstack([np.eye(nu), -np.eye(nu)])
    g = np.concatenate([u_max, -u_min])

    def inv_dyn(q, qd, qdd):  # (29): Coriolis quadratic in qd, gravity in inv_dyn(q, 0, 0)
        return np.asarray(dynamics.controls(q, qd, qdd), dtype=float)

    constraint = toppra.constraint.SecondOrderConstraint(inv_dyn, lambda q: F, lambda q: g, dof=model.n)
    grid = np.linspace(0.0, 1.0, gridpoints + 1)
    algorithm = toppra.algorithm.TOPPRA(
        [constraint], spline, gridpoints=grid, parametrizer="ParametrizeConstAccel"
    )
    trajectory = algorithm.compute_trajectory(0.0, 0.0)
    compute_s = time.perf_counter() - t0
    if trajectory is None:
        raise RuntimeError("TOPP-RA found the path infeasible under the control limits")
    duration = float(trajectory.duration)

    # checks: controls along the retimed trajectory, nonholonomic residual of the spline
    times = np.linspace(0.0, duration, 2001)
    q, qd, qdd = trajectory(times), trajectory(times, 1), trajectory(times, 2)
    ratio = max(
        float(np.max(control_ratio(inv_dyn(qi, qdi, qddi), u_min, u_max)))
        for qi, qdi, qddi in zip(q, qd, qdd)
    )
    grid_q, grid_qs = spline(grid), spline(grid, 1)
    residual = max(
        float(np.linalg.norm(law.kinematics(qi)[2] @ qs) / max(np.linalg.norm(qs), 1e-12))
        for qi, qs in zip(grid_q, grid_qs)
    )
    return {
        "duration": duration,
        "compute_s": compute_s,
        "max_control_ratio": ratio,
        "constraint_residual": residual,
        "points_dropped": recorded - len(path),
    }
