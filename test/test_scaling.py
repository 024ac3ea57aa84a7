"""Control constraints (31): controls affine in the gains; online choice keeps them in limits."""

import numpy as np
from conftest import GOAL, Q0

from mobmanip_planner.core.law.planning_law import Gains
from mobmanip_planner.core.assemble import dynamics_of
from mobmanip_planner.core.planning.scaling import OnlineScaling, scaled_gains

Z3 = np.zeros(3)


def controls_of(law, dyn, q, q_dot, gains):
    q_ddot = law.acceleration(
        q, q_dot, GOAL, Z3, Z3, gains.lambda_v, gains.lambda_l, gains.lambda_ll, np.zeros(8)
    )[0]
    return dyn.controls(q, q_dot, q_ddot)


def test_controls_are_quadratic_in_the_time_scale_31(law, rng):
    dyn = dynamics_of(law)
    nominal = Gains.uniform(law.model, 3.6, 3.0)
    q, q_dot = Q0 + rng.normal(0, 0.05, 8), 0.1 * rng.normal(size=8)
    us = np.array([controls_of(law, dyn, q, q_dot, scaled_gains(nominal, c)) for c in (0.0, 0.5, 1.0, 0.3)])
    # fit u(c) = b - c a_V - c^2 a_L from c = 0, 0.5, 1 and predict c = 0.3
    b = us[0]
    a_l = -(us[2] - 2 * us[1] + us[0]) / 0.5
    a_v = -(us[2] - b + a_l)
    np.testing.assert_allclose(us[3], b - 0.3 * a_v - 0.09 * a_l, atol=1e-9)


def test_online_scaling_keeps_the_planned_controls_within_the_limits(law):
    dyn = dynamics_of(law)
    nominal = Gains.uniform(law.model, 3.6, 3.0)
    full = controls_of(law, dyn, Q0, np.zeros(8), nominal)
    assert np.any(full > law.model.u_max) or np.any(full < law.model.u_min)  # sim-1 gains violate
    scaling = OnlineScaling(nominal, margin=1.0)
    gains = scaling.choose(
        law, dyn, Q0 + np.array([0, 0, 0, 0, 0, 0, 0.1, 0.2]), np.zeros(8), (GOAL, Z3, Z3), np.zeros(8), 0.01
    )
    q = Q0 + np.array([0, 0, 0, 0, 0, 0, 0.1, 0.2])
    u = controls_of(law, dyn, q, np.zeros(8), gains)
    assert 0.15 <= scaling.c < 1.0
    assert np.all(u <= law.model.u_max + 1e-9) and np.all(u >= law.model.u_min - 1e-9)
    np.testing.assert_allclose(gains.lambda_l / nominal.lambda_l, scaling.c**2)


def test_online_scale_changes_at_a_bounded_rate(law):
    dyn = dynamics_of(law)
    scaling = OnlineScaling(Gains.uniform(law.model, 3.6, 3.0))
    q = Q0 + np.array([0, 0, 0, 0, 0, 0, 0.1, 0.2])
    scaling.choose(law, dyn, q, np.zeros(8), (GOAL, Z3, Z3), np.zeros(8), 0.01)
    first = scaling.c
    scaling.choose(law, dyn, q, np.zeros(8), (q[:3] * 0 + law.kinematics(q)[0], Z3, Z3), np.zeros(8), 0.01)
    assert scaling.c - first <= scaling.rise_per_s * 0.01 + 1e-12
