"""core/planning/galicki.py: Galicki's controller (32) against V_c written out in numpy, the decay
dV_c/dt = -sigma V_c^alpha (its closed-form solutions) and the constraints A(q) q_dot = 0."""

import numpy as np
import pytest
from conftest import GOAL, Q0
from test_paper_robot import paper_f

from mobmanip_planner.core.planning.galicki import GalickiController

SIGMA, MU = 0.23, 10.0  # the paper's coefficients (Sec. 4)
Q3_STAR = np.arccos((-0.3 + np.sqrt(0.09 + 8 * 0.04)) / 0.8)  # dw/dq3 = 0: 2 l3 c^2 + l2 c - l3 = 0
W_MAX = 0.2 * np.sin(Q3_STAR) * (0.3 + 0.2 * np.cos(Q3_STAR))
Z3, Z8 = np.zeros(3), np.zeros(8)


def numpy_V(q, goal=GOAL, mu=MU):
    """V_c = 1/2 |f(q) - P_f|^2 + mu (w - w_max)^2 [w <= w_max], no obstacles."""
    e = paper_f(q) - goal
    w = 0.2 * np.sin(q[7]) * (0.3 + 0.2 * np.cos(q[7]))
    return 0.5 * e @ e + mu * min(w - W_MAX, 0.0) ** 2


def numpy_gradient(q, h=1e-6):
    return np.array([(numpy_V(q + h * e) - numpy_V(q - h * e)) / (2 * h) for e in np.eye(8)])


def numpy_A(q):
    """Pfaffian of the (2,0) platform, Sec. 4 (r = 0.075, a = 0.2)."""
    c, s, ra = np.cos(q[2]), np.sin(q[2]), 0.075 / 0.4
    return np.array(
        [
            [0, 0, 1, -ra, ra, 0, 0, 0],
            [1, 0, 0, -0.0375 * c, -0.0375 * c, 0, 0, 0],
            [0, 1, 0, -0.0375 * s, -0.0375 * s, 0, 0, 0],
        ]
    )


@pytest.fixture(scope="module")
def controllers(law):
    return {alpha: GalickiController(law, SIGMA, MU, alpha) for alpha in (1.0, 0.5)}


def random_state(rng):
    return np.concatenate(
        [rng.uniform(-1, 1, 5), [rng.uniform(-2, 2), rng.uniform(0.6, 1.9), rng.uniform(0.1, 2.5)]]
    )


def test_V_c_is_the_task_error_plus_the_manipulability_shortfall(controllers, rng):
    controller = controllers[1.0]
    for q in [Q0] + [random_state(rng) for _ in range(5)]:
        assert controller.velocity(q, GOAL, Z8, 0.0)[1] == pytest.approx(numpy_V(q), rel=1e-12)
    # the obstacle penalty adds to V_c
    assert controller.velocity(Q0, GOAL, Z8, 0.7)[1] == pytest.approx(numpy_V(Q0) + 0.7, rel=1e-12)
    # above w_max there is no shortfall term (q3 at the optimum: w = w_max)
    q = Q0.copy()
    q[7] = Q3_STAR
    assert controller.velocity(q, GOAL, Z8, 0.0)[1] == pytest.approx(
        0.5 * np.sum((paper_f(q) - GOAL) ** 2), rel=1e-12
    )


@pytest.mark.parametrize("alpha", [1.0, 0.5])
def test_velocity_field_32_gives_dV_dt_minus_sigma_V_to_the_alpha(controllers, rng, alpha):
    """grad V_c . q_dot = (N^T grad V_c) . eta = -sigma V_c^alpha (finite-difference gradient)."""
    for q in [Q0] + [random_state(rng) for _ in range(4)]:
        q_dot, V = controllers[alpha].velocity(q, GOAL, Z8, 0.0)
        assert numpy_gradient(q) @ q_dot == pytest.approx(-SIGMA * V**alpha, rel=1e-6)


def test_obstacle_gradient_enters_the_descent_direction(controllers, rng):
    q = random_state(rng)
    grad, penalty = rng.normal(0, 0.5, 8), 0.3
    q_dot, V = controllers[1.0].velocity(q, GOAL, grad, penalty)
    assert V == pytest.approx(numpy_V(q) + penalty, rel=1e-12)
    assert (numpy_gradient(q) + grad) @ q_dot == pytest.approx(-SIGMA * V, rel=1e-6)


def test_q_dot_N_eta_satisfies_the_constraints(controllers, rng):
    for q in [Q0] + [random_state(rng) for _ in range(10)]:
        q_dot, _ = controllers[1.0].velocity(q, GOAL, rng.normal(0, 1, 8), 0.1)
        assert np.linalg.norm(q_dot) > 1e-3
        np.testing.assert_allclose(numpy_A(q) @ q_dot, 0, atol=1e-12)


def roll_out(controller, model, h=0.01, steps=300):
    q, q_dot = Q0.copy(), np.zeros(8)
    values, advances = [numpy_V(q)], []
    for _ in range(steps):
        advance = controller.advance(q, q_dot, (GOAL, Z3, Z3), None, None, None, None, model, h)
        advances.append(advance)
        q, q_dot = advance.q_next, advance.q_dot_next
        values.append(numpy_V(q))
    return np.array(values), advances


@pytest.mark.parametrize(
    "alpha, solution",
    [
        (1.0, lambda V0, t: V0 * np.exp(-SIGMA * t)),  # exponential decay
        (0.5, lambda V0, t: (np.sqrt(V0) - SIGMA * t / 2) ** 2),  # finite-time decay
    ],
)
def test_advance_roll_out_decays_V_c_along_32(controllers, robot, alpha, solution):
    h = 0.01
    V, _ = roll_out(controllers[alpha], robot, h)
    t = h * np.arange(len(V))
    np.testing.assert_allclose(V, solution(V[0], t), rtol=1e-7)
    # the same by finite differences of V along the roll-out
    dV_dt = (V[2:] - V[:-2]) / (2 * h)
    np.testing.assert_allclose(dV_dt, -SIGMA * V[1:-1] ** alpha, rtol=1e-5)


def test_advance_keeps_the_constraints_and_starts_with_a_velocity_jump(controllers, robot):
    h = 0.01
    _, advances = roll_out(controllers[1.0], robot, h, steps=20)
    first = advances[0]
    # from rest, the planned acceleration of the first period is the whole velocity / h
    np.testing.assert_allclose(first.q_ddot, first.q_dot_next / h, rtol=1e-12)
    assert np.linalg.norm(first.q_ddot) > 10 * np.linalg.norm(advances[5].q_ddot)
    for advance in advances:
        np.testing.assert_allclose(numpy_A(advance.q_next) @ advance.q_dot_next, 0, atol=1e-12)
