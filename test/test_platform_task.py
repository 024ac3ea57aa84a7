"""core/law/platform_task.py: law (26) with the route's platform pose in the index imposes the
error dynamics (14) on its E^I (checked by finite differences along the motion it plans), and
is law (26) itself with zero weights."""

import numpy as np
import pytest

from mobmanip_planner.core.law.planning_law import Gains
from mobmanip_planner.core.law.platform_task import PlatformTaskLaw

Q0 = np.array([0.0, 0.0, 0.3, 0.0, 0.0, 0.1, 1.0, 1.0])


@pytest.fixture(scope="module")
def task(law):
    return PlatformTaskLaw(law.model, law.constraint_acceleration.function)


def random_inputs(rng):
    q = Q0 + np.concatenate([rng.normal(0, 0.3, 3), rng.normal(0, 1, 2), rng.normal(0, 0.2, 3)])
    q_dot = rng.normal(0, 0.3, 8)
    P, P_dot, P_ddot = rng.normal(0, 1, 3) + (0.6, 0.2, 0.9), rng.normal(0, 0.3, 3), rng.normal(0, 0.3, 3)
    X, X_dot, X_ddot = q[:3] + rng.normal(0, 0.1, 3), rng.normal(0, 0.3, 3), rng.normal(0, 0.3, 3)
    return q, q_dot, (P, P_dot, P_ddot), (X, X_dot, X_ddot)


def test_law_imposes_the_error_dynamics_14_with_a_moving_platform_reference(task, law, rng):
    """E^I(t) along q(t) = q + q_dot t + q_ddot t^2 / 2 (q_ddot of the law), P(t), X_r(t) alike:
    d2E/dt2 + Lambda_V dE/dt + Lambda_L E = 0 at t = 0 (central differences, test only)."""
    gains = Gains.uniform(law.model, 1.62, 0.6075, 1.0)
    weights = np.array([1.0, 2.0])
    for _ in range(5):
        q, q_dot, (P, Pd, Pdd), (X, Xd, Xdd) = random_inputs(rng)
        inputs = (
            P,
            Pd,
            Pdd,
            X,
            Xd,
            Xdd,
            weights,
            gains.lambda_v,
            gains.lambda_l,
            gains.lambda_ll,
            np.zeros(8),
        )
        q_ddot = task.acceleration(q, q_dot, *inputs)[0]

        def E(t):
            at = (lambda x, v, a: x + v * t + 0.5 * a * t**2), (lambda v, a: v + a * t)
            return task.errors(
                at[0](q, q_dot, q_ddot),
                at[1](q_dot, q_ddot),
                at[0](P, Pd, Pdd),
                at[1](Pd, Pdd),
                at[0](X, Xd, Xdd),
                at[1](Xd, Xdd),
                weights,
            )

        (E0, E_dot), tau = E(0.0), 1e-4
        E_ddot = (E(tau)[0] - 2 * E0 + E(-tau)[0]) / tau**2
        np.testing.assert_allclose((E(tau)[0] - E(-tau)[0]) / (2 * tau), E_dot, atol=1e-6)
        residual = E_ddot + gains.lambda_v * E_dot + gains.lambda_l * E0
        np.testing.assert_allclose(residual, 0, atol=1e-4 * (1 + np.abs(E_ddot).max()))


def test_zero_weights_give_law_26(task, law, rng):
    gains = Gains.uniform(law.model, 3.6, 3.0, 1.0)
    for _ in range(5):
        q, q_dot, target, platform = random_inputs(rng)
        push = rng.normal(0, 0.5, 8)
        plain = law.acceleration(q, q_dot, *target, gains.lambda_v, gains.lambda_l, gains.lambda_ll, push)
        with_zero = task.acceleration(
            q, q_dot, *target, *platform, np.zeros(2), gains.lambda_v, gains.lambda_l, gains.lambda_ll, push
        )
        np.testing.assert_allclose(with_zero[0], plain[0], rtol=1e-9, atol=1e-9)
