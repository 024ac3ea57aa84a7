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


def test_a_moving_target_keeps_dV_dt_minus_sigma_V_exactly(controllers, robot):
    """With the target's velocity fed forward, V_c(q, t) (e = f(q) - P(t)) still decays as
    V0 exp(-sigma t) along a target moving at 0.3 m/s (without the feed-forward it lags)."""
    h, velocity = 0.01, np.array([0.3, 0.1, 0.0])
    q, q_dot = Q0.copy(), np.zeros(8)
    values = [numpy_V(q)]
    for i in range(300):
        P = GOAL + velocity * i * h
        advance = controllers[1.0].advance(q, q_dot, (P, velocity, Z3), None, None, None, None, robot, h)
        q, q_dot = advance.q_next, advance.q_dot_next
        values.append(numpy_V(q, GOAL + velocity * (i + 1) * h))
    t = h * np.arange(len(values))
    np.testing.assert_allclose(values, values[0] * np.exp(-SIGMA * t), rtol=1e-6)


def test_on_a_route_the_end_effector_stays_on_its_moving_target(controllers, robot):
    """A target that starts at the end-effector and accelerates away along a line (the arm at
    w_max, so V_c = |e|^2 / 2): the feed-forward carries the end-effector with it; (32) with
    the target alone (its velocity not given) trails it by about 2 |P_dot| / sigma."""

    def run(feed_forward, h=0.01):
        q, q_dot = Q0.copy(), np.zeros(8)
        q[7] = Q3_STAR
        start, direction = paper_f(q), np.array([0.6, 0.8, 0.0])
        errors = []
        for i in range(400):
            t = i * h
            s, s_dot, s_ddot = (0.05 * t**2, 0.1 * t, 0.1) if t < 2.0 else (0.2 + 0.2 * (t - 2), 0.2, 0.0)
            target = (start + s * direction, s_dot * direction, s_ddot * direction)
            if not feed_forward:
                target = (target[0], Z3, Z3)
            advance = controllers[1.0].advance(q, q_dot, target, None, None, None, None, robot, h)
            q, q_dot = advance.q_next, advance.q_dot_next
            s_next = 0.05 * (t + h) ** 2 if t + h < 2.0 else 0.2 + 0.2 * (t + h - 2)
            errors.append(np.linalg.norm(paper_f(q) - (start + s_next * direction)))
            np.testing.assert_allclose(numpy_A(q) @ q_dot, 0, atol=1e-12)
        return np.array(errors)

    assert np.max(run(True)) < 1e-5
    assert run(False)[-1] > 0.3  # 0.2 m/s: it trails by ~0.4 m (still catching up at 4 s)


def test_galicki_reaches_the_paper_goal_along_the_route():
    """Issue 16, item 7: (32) follows the route's moving target as (26) does (before the
    feed-forward it trailed the target, and ended ``stuck`` 0.49 m short at 120 s)."""
    from mobmanip_planner.core.io.scenario import load_scenario
    from mobmanip_planner.core.runner import run_case

    scene = load_scenario()
    summary = run_case(scene, scene.case("galicki"))
    # (T: 53 s on the Dubins route and on the Reeds-Shepp route with the platform target passed;
    # 108 s on the Reeds-Shepp route without it)
    assert summary.state == "reached", summary.reason
    assert summary.final_error < 0.01
    assert not summary.collided_obstacles and summary.min_clearance > 0.05
    assert summary.manipulability_final > 0.99 * summary.manipulability_max_possible


def test_with_a_platform_target_the_platform_turns_in_place_with_the_route(controllers, robot):
    """A turn in place by pi/2: the end-effector target on the circle of radius reach about the
    axle, the route's heading with it. Given the platform target, the field turns the platform
    (heading within 0.01 rad of the route's, the axle within 1 cm of where it was), and V_c,
    with its heading term, still decays as V0 exp(-sigma t) (to 0.1 %: the damping of eta_P)."""
    h, duration = 0.01, 3.0
    q0 = Q0.copy()
    q0[2], q0[7] = 0.0, Q3_STAR
    start, axle = paper_f(q0), q0[:2].copy()
    radius = np.hypot(*(start[:2] - axle))

    def route(t):  # heading theta_r(t) = pi/4 (1 - cos(pi t / T)), at rest at both ends
        a = np.pi / duration
        th, th_d, th_dd = (
            np.pi / 4 * (1 - np.cos(a * t)),
            np.pi / 4 * a * np.sin(a * t),
            np.pi / 4 * a**2 * np.cos(a * t),
        )
        c, s = np.cos(th), np.sin(th)
        P = np.array([axle[0] + radius * c, axle[1] + radius * s, start[2]])
        P_d = radius * th_d * np.array([-s, c, 0.0])
        P_dd = radius * (th_dd * np.array([-s, c, 0.0]) - th_d**2 * np.array([c, s, 0.0]))
        return (P, P_d, P_dd), (np.array([*axle, th]), np.array([0, 0, th_d]), np.array([0, 0, th_dd]))

    def V(q, t):
        (P, _, _), (X, _, _) = route(t)
        return numpy_V(q, P) + 1.0 * (1 - np.cos(q[2] - X[2]))  # w_theta = 1 (the default)

    def run(q):
        q_dot, values = np.zeros(8), [V(q, 0.0)]
        for i in range(int(duration / h)):
            target, platform = route(i * h)
            advance = controllers[1.0].advance(
                q, q_dot, target, None, None, None, None, robot, h, platform_target=platform
            )
            q, q_dot = advance.q_next, advance.q_dot_next
            values.append(V(q, (i + 1) * h))
            np.testing.assert_allclose(numpy_A(q) @ q_dot, 0, atol=1e-12)
        return q, np.array(values)

    q, _ = run(q0)  # the arm at w_max, on the route: V_c = 0 all the way
    assert abs(q[2] - np.pi / 2) < 0.01 and np.linalg.norm(q[:2] - axle) < 0.01
    assert np.linalg.norm(paper_f(q) - route(duration)[0][0]) < 1e-3
    shortfall = q0.copy()
    shortfall[7] += 0.2  # V_c > 0: the field also restores w (the platform moves for it)
    _, values = run(shortfall)
    t = h * np.arange(len(values))
    np.testing.assert_allclose(values, values[0] * np.exp(-SIGMA * t), rtol=1e-3)  # ORTHOGONALITY_DAMPING
