"""core/planning/time_law.py: the route's speed limit from the dynamics (8) by TOPP-RA along
the law's own configuration path."""

import numpy as np
import pytest

from mobmanip_planner.core.assemble import dynamics_of
from mobmanip_planner.core.law.planning_law import Gains
from mobmanip_planner.core.planning.law_controller import LawController
from mobmanip_planner.core.planning.target_path import PathTarget
from mobmanip_planner.core.planning.time_law import configuration_path, speed_profile

Q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.022, 1.131])


@pytest.fixture(scope="module")
def traced(law):
    start = law.kinematics(Q0)[0]
    waypoints = np.array([start, start + (1.0, 0.3, 0.0), start + (2.0, 1.0, 0.2)])
    make = lambda: PathTarget(waypoints, 1.0, 1.0)  # noqa: E731
    s, q = configuration_path(
        LawController(law, clip_controls=False), make, Q0, Gains.uniform(law.model, 3.6, 3.0, 1.0)
    )
    return make, s, q


def test_the_configuration_path_is_the_laws_along_the_end_effector_path(law, traced):
    make, s, q = traced
    path = make()
    assert s[-1] == pytest.approx(path.length_m) and np.all(np.diff(s) > 0)
    for si, qi in zip(s[::20], q[::20]):  # quasi-static: the end-effector on the path
        assert np.linalg.norm(law.kinematics(qi)[0] - path.at(si)[0]) < 0.01


def test_topp_profile_keeps_the_controls_within_the_limits_less_the_headroom(law, traced):
    """Along s_dot = v(s), s_ddot = v dv/ds, the controls (29) of q(s) stay within u_hold +
    0.9 (u_max - u_hold) and the same below, at the grid points (to the grid's discretisation)."""
    _, s, q = traced
    dynamics, model = dynamics_of(law), law.model
    profile = speed_profile(law, dynamics, s, q, headroom=0.1)
    assert profile.status == "ok" and 0 < profile.duration_s < np.inf
    assert profile.speed_m_s[0] == 0.0 and profile.speed_m_s[-1] == pytest.approx(0.0, abs=1e-6)
    grid, v = profile.s_m, profile.speed_m_s
    accel = np.gradient(0.5 * v**2, grid)
    qs = np.array([np.interp(grid, s, q[:, j]) for j in range(model.n)]).T
    dq, ddq = np.gradient(qs, grid, axis=0), np.gradient(np.gradient(qs, grid, axis=0), grid, axis=0)
    zeros, worst = np.zeros(model.n), 0.0
    for i in range(5, len(grid) - 5, 10):
        u = dynamics.controls(qs[i], dq[i] * v[i], ddq[i] * v[i] ** 2 + dq[i] * accel[i])
        hold = dynamics.controls(qs[i], zeros, zeros)
        room = np.where(u >= hold, model.u_max - hold, hold - model.u_min)
        worst = max(worst, float(np.max(np.abs(u - hold) / np.maximum(room, 1e-9))))
    assert 0.5 < worst < 0.95  # the limits bind somewhere, and 10 % of the room stays free
