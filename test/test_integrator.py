"""core/base/integrator.py: RK4 against analytic solutions, its 4th order, and the accuracy of law
(26) at the control period of 10 ms that the module's docstring states."""

import math

import numpy as np
import pytest
from conftest import GOAL, Q0

from mobmanip_planner.core.base.integrator import rk4_first_order, rk4_step
from mobmanip_planner.core.law.planning_law import Gains

Z3 = np.zeros(3)


def integrate(acceleration, q, q_dot, h, t_end):
    for _ in range(int(round(t_end / h))):
        q, q_dot, _ = rk4_step(acceleration, q, q_dot, h)
    return q, q_dot


def oscillator(q, q_dot):
    return -q


def damped(q, q_dot, zeta=0.2):
    return -q - 2 * zeta * q_dot


def damped_solution(t, zeta=0.2):
    """q(t), q_dot(t) of q_ddot = -q - 2 zeta q_dot, q(0) = 1, q_dot(0) = 0."""
    wd = math.sqrt(1 - zeta**2)
    q = math.exp(-zeta * t) * (math.cos(wd * t) + zeta / wd * math.sin(wd * t))
    q_dot = -math.exp(-zeta * t) * math.sin(wd * t) / wd
    return q, q_dot


def test_one_step_on_a_linear_system_is_the_taylor_polynomial_of_degree_4():
    """For x_dot = M x, classical RK4 gives exactly (1 + hM + (hM)^2/2 + (hM)^3/6 + (hM)^4/24) x."""
    h = 0.3
    M = np.array([[0.0, 1.0], [-1.0, -0.4]])  # x = (q, q_dot) of the damped oscillator
    hM = h * M
    taylor = np.eye(2) + hM + hM @ hM / 2 + hM @ hM @ hM / 6 + hM @ hM @ hM @ hM / 24
    q, q_dot, a0 = rk4_step(damped, np.array([1.0]), np.array([0.5]), h)
    np.testing.assert_allclose([q[0], q_dot[0]], taylor @ [1.0, 0.5], rtol=1e-14)
    assert a0[0] == pytest.approx(damped(1.0, 0.5))  # the acceleration at the start of the step
    x = rk4_first_order(lambda x: -x, np.array([2.0]), h)
    assert x[0] == pytest.approx(2.0 * (1 - h + h**2 / 2 - h**3 / 6 + h**4 / 24), rel=1e-15)


def test_harmonic_oscillator_follows_cos_and_sin():
    t = 628 * 0.01  # about one period
    q, q_dot = integrate(oscillator, np.array([1.0, 0.0]), np.array([0.0, 2.0]), 0.01, t)
    np.testing.assert_allclose(q, [math.cos(t), 2 * math.sin(t)], atol=1e-9)
    np.testing.assert_allclose(q_dot, [-math.sin(t), 2 * math.cos(t)], atol=1e-9)


@pytest.mark.parametrize(
    "acceleration, solution",
    [
        (oscillator, lambda t: (math.cos(t), -math.sin(t))),
        (damped, damped_solution),  # the velocity stages matter here
    ],
)
def test_rk4_step_converges_at_fourth_order(acceleration, solution):
    errors = []
    for h in (0.2, 0.1, 0.05):
        q, q_dot = integrate(acceleration, np.array([1.0]), np.array([0.0]), h, 4.0)
        errors.append(max(abs(q[0] - solution(4.0)[0]), abs(q_dot[0] - solution(4.0)[1])))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 14) & (ratios < 18)), (errors, ratios)  # 2^4 = 16


def test_rk4_first_order_follows_exp_and_converges_at_fourth_order():
    errors = []
    for h in (0.2, 0.1, 0.05):
        x = np.array([1.0, -3.0])
        for _ in range(int(round(2.0 / h))):
            x = rk4_first_order(lambda x: -x, x, h)
        errors.append(np.max(np.abs(x - np.array([1.0, -3.0]) * math.exp(-2.0))))
    assert errors[-1] < 1e-6
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 14) & (ratios < 18)), (errors, ratios)


def law_run(law, lambda_v, lambda_l, h, t_end=10.0):
    """Law (26) in free space from q0 at rest, integrated with rk4_step: the largest deviation
    of the end-effector error from the analytic solution e(0) phi(t) of (14), and max |A q_dot|."""
    gains = Gains.uniform(law.model, lambda_v, lambda_l, 1.0)

    def acceleration(q, q_dot):
        return law.acceleration(
            q, q_dot, GOAL, Z3, Z3, gains.lambda_v, gains.lambda_l, gains.lambda_ll, np.zeros(8)
        )[0]

    s1, s2 = np.roots([1.0, lambda_v, lambda_l])
    q, q_dot = Q0.copy(), np.zeros(8)
    e0 = law.kinematics(q)[0] - GOAL
    deviation = residual = 0.0
    for i in range(1, int(round(t_end / h)) + 1):
        q, q_dot, _ = rk4_step(acceleration, q, q_dot, h)
        t = i * h
        phi = (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s2 - s1)  # phi(0) = 1, phi'(0) = 0
        f, A_q_dot, _ = law.monitor(q, q_dot)
        deviation = max(deviation, float(np.linalg.norm(f - GOAL - phi * e0)))
        residual = max(residual, float(np.linalg.norm(A_q_dot)))
    return deviation, residual


def test_law_26_at_10_ms_keeps_the_end_effector_within_1e8_m_of_the_solution_of_14(law):
    """The docstring's claim, for the gains of simulation 2 (2.2, 1.1)."""
    deviation, residual = law_run(law, 2.2, 1.1, 0.01)
    assert deviation < 1e-8 and residual < 1e-8, (deviation, residual)


def test_law_26_end_effector_error_converges_at_fourth_order(law):
    """Sim-1 gains (3.6, 3.0): halving the step cuts the deviation from (14) about 16 times."""
    coarse, _ = law_run(law, 3.6, 3.0, 0.02)
    fine, residual = law_run(law, 3.6, 3.0, 0.01)
    assert 12 < coarse / fine < 20, (coarse, fine)
    assert fine < 5e-8 and residual < 1e-7
