"""core/law/planning_law.py: transversality (11), error (12)-(13) and law (26) against
independent references: numpy re-derivations, finite differences, the analytic solution of
(14), the Lyapunov function (15)."""

import casadi as ca
import numpy as np
import pytest
from conftest import GOAL, Q0
from test_paper_robot import paper_f

from mobmanip_planner.core.law.planning_law import Gains, PlanningLaw
from mobmanip_planner.core.model.paper_robot import PaperRobot
from mobmanip_planner.core.runner import RunObserver, run_case
from mobmanip_planner.core.io.scenario import load_scenario

Z3 = np.zeros(3)


def numpy_index(q):
    """I(q) of (10) re-implemented with the default penalty (weight 5, margin 0.1)."""
    w = 0.2 * np.sin(q[7]) * (0.3 + 0.2 * np.cos(q[7]))
    lo, hi = np.array([-np.pi, 0.5, -np.pi / 2]), np.array([np.pi, 2.0, 1.5 * np.pi])
    dist = np.concatenate([q[5:] - lo, hi - q[5:]])
    penalty = np.sum(np.where(dist < 0.1, 5 * (0.1 - dist) ** 4, 0.0))
    return -w + 0.005 * q[5] ** 2 + penalty


def numpy_transversality(q, h=1e-6):
    """(11) with J^F = wheel columns, from finite differences of f and I."""
    j = np.column_stack([(paper_f(q + h * e) - paper_f(q - h * e)) / (2 * h) for e in np.eye(8)])
    c, s, ra = np.cos(q[2]), np.sin(q[2]), 0.075 / 0.4
    A = np.array(
        [
            [0, 0, 1, -ra, ra, 0, 0, 0],
            [1, 0, 0, -0.0375 * c, -0.0375 * c, 0, 0, 0],
            [0, 1, 0, -0.0375 * s, -0.0375 * s, 0, 0, 0],
        ]
    )
    J = np.vstack([j, A])
    grad = np.array([(numpy_index(q + h * e) - numpy_index(q - h * e)) / (2 * h) for e in np.eye(8)])
    rest, free = [0, 1, 2, 5, 6, 7], [3, 4]
    return np.linalg.solve(J[:, rest], J[:, free]).T @ grad[rest] - grad[free]


def test_initial_error_is_consistent_with_the_choice_of_J_F(law):
    E = law.errors(Q0, np.zeros(8), GOAL, Z3)[0]
    np.testing.assert_allclose(E[:3], paper_f(Q0) - GOAL, atol=1e-12)
    np.testing.assert_allclose(E[3:], numpy_transversality(Q0), rtol=1e-6, atol=1e-9)
    # at q0 (q1 = 0, the arm along the platform axis) both wheel columns give the same condition
    assert E[3] == pytest.approx(E[4], rel=1e-12) and E[3] > 0


def test_transversality_matches_finite_differences_at_random_states(law, rng):
    for _ in range(5):
        q = np.concatenate(
            [rng.uniform(-2, 2, 5), [rng.uniform(-2, 2), rng.uniform(0.7, 1.8), rng.uniform(0.3, 2.0)]]
        )
        np.testing.assert_allclose(
            law.errors(q, np.zeros(8), GOAL, Z3)[0][3:], numpy_transversality(q), rtol=1e-5, atol=1e-8
        )


def test_law_imposes_the_error_dynamics_14(law, rng):
    """Along q(t) = q + t q_dot + t^2/2 q_ddot, finite differences of E must satisfy (14)."""
    gains = Gains.uniform(law.model, 3.6, 3.0, 1.0)
    q = Q0 + rng.normal(0, 0.2, 8)
    q_dot = rng.normal(0, 0.3, 8)
    q_ddot = law.acceleration(
        q, q_dot, GOAL, Z3, Z3, gains.lambda_v, gains.lambda_l, gains.lambda_ll, np.zeros(8)
    )[0]

    def E_at(t):
        return law.errors(q + t * q_dot + 0.5 * t * t * q_ddot, q_dot + t * q_ddot, GOAL, Z3)

    h = 1e-4
    E0, E_dot0, Aqd0 = E_at(0)[0], E_at(0)[1], E_at(0)[2]
    E_ddot = (E_at(h)[0] - 2 * E0 + E_at(-h)[0]) / h**2
    np.testing.assert_allclose(E_ddot + 3.6 * E_dot0 + 3.0 * E0, 0, atol=2e-5)
    Aqd_dot = (E_at(h)[2] - E_at(-h)[2]) / (2 * h)
    np.testing.assert_allclose(Aqd_dot + 1.0 * Aqd0, 0, atol=1e-6)


def test_perturbation_is_projected_onto_the_constraint_null_space(law, rng):
    gains = Gains.uniform(law.model, 2.2, 1.1, 1.0)
    q, q_dot = Q0 + rng.normal(0, 0.1, 8), rng.normal(0, 0.2, 8)
    args = (q, q_dot, GOAL, Z3, Z3, gains.lambda_v, gains.lambda_l, gains.lambda_ll)
    base = law.acceleration(*args, np.zeros(8))[0]
    pushed = law.acceleration(*args, rng.normal(0, 5, 8))[0]
    A = law.kinematics(q)[2]
    np.testing.assert_allclose(A @ (pushed - base), 0, atol=1e-12)
    assert np.linalg.norm(pushed - base) > 1.0


def test_gain_split_reproduces_the_law(law, rng):
    """terms(): q_ddot = q_ddot_free - G (lambda_v E_dot + lambda_l E), linear in the gains (31)."""
    q, q_dot = Q0 + rng.normal(0, 0.1, 8), rng.normal(0, 0.2, 8)
    lv, ll = rng.uniform(1, 4, 5), rng.uniform(1, 4, 5)
    q_ddot_o = rng.normal(0, 1, 8)
    direct = law.acceleration(q, q_dot, GOAL, Z3, Z3, lv, ll, np.ones(3), q_ddot_o)[0]
    free, G, E_dot, E = law.terms(q, q_dot, GOAL, Z3, Z3, np.ones(3), q_ddot_o)
    np.testing.assert_allclose(free - G @ (lv * E_dot + ll * E), direct, atol=1e-10)


class Trace(RunObserver):
    def __init__(self):
        super().__init__(on_step=self.step)
        self.t, self.q, self.q_dot = [], [], []

    def step(self, command, q, q_dot):
        self.t.append(command.t_s)
        self.q.append(q.copy())
        self.q_dot.append(q_dot.copy())


@pytest.fixture(scope="module")
def free_space_runs(config_dir):
    scenario = load_scenario(config_dir / "free_space_scenario.yaml")
    runs = {}
    for name in ("sim1", "sim2"):
        trace = Trace()
        summary = run_case(scenario, scenario.case(name), observer=trace, kinematic=True)
        runs[name] = (scenario.case(name), summary, trace)
    return runs


@pytest.mark.parametrize("name", ["sim1", "sim2"])
def test_free_space_end_effector_follows_the_analytic_solution_of_14(law, free_space_runs, name):
    case, summary, trace = free_space_runs[name]
    assert summary.reached and summary.final_error <= 1e-3
    t = np.array(trace.t)
    s1, s2 = np.roots([1.0, case.lambda_v, case.lambda_l])
    phi = (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s2 - s1)  # phi(0) = 1, phi'(0) = 0
    e0 = paper_f(Q0) - GOAL
    e = np.array([paper_f(q) for q in trace.q]) - GOAL
    deviation = np.linalg.norm(e - np.outer(phi, e0), axis=1)
    assert deviation.max() < 0.01, deviation.max()
    # straight line: the end-effector stays on the segment P0 -> P_f
    direction = e0 / np.linalg.norm(e0)
    off_line = np.linalg.norm(e - np.outer(e @ direction, direction), axis=1)
    assert off_line.max() < 1e-3


@pytest.mark.parametrize("name", ["sim1", "sim2"])
def test_free_space_manipulability_rises_monotonically_and_constraints_hold(law, free_space_runs, name):
    case, summary, trace = free_space_runs[name]
    w = np.array([0.2 * np.sin(q[7]) * (0.3 + 0.2 * np.cos(q[7])) for q in trace.q])
    assert np.all(np.diff(w) >= -1e-9)
    assert w[-1] >= 0.98 * 0.0697
    assert summary.max_constraint_residual <= 1e-6


@pytest.mark.parametrize("name", ["sim1", "sim2"])
def test_free_space_lyapunov_function_15_decreases(law, free_space_runs, name):
    case, summary, trace = free_space_runs[name]
    V = []
    for q, q_dot in zip(trace.q, trace.q_dot):
        E, E_dot = law.errors(q, q_dot, GOAL, Z3)[:2]
        V.append(0.5 * E_dot @ E_dot + 0.5 * case.lambda_l * E @ E)
    V = np.array(V)
    assert np.all(np.diff(V) <= 1e-9 * V[:-1] + 1e-15)
    assert V[-1] < 1e-6 * V[0]


class IndexOfQ3Only(PaperRobot):
    """The literal index of the paper: manipulability of q3 alone, no posture term."""

    def posture_term(self, q):
        return ca.SX(0)


def test_posture_term_makes_the_final_configuration_well_posed(law, free_space_runs):
    """Known trap: without a secondary term [E^I_q; A] is singular at the goal."""
    q_final = free_space_runs["sim1"][2].q[-1].copy()
    q_final[7] = np.arccos((-0.3 + np.sqrt(0.09 + 8 * 0.04)) / 0.8)  # exactly the manipulability optimum
    literal = PlanningLaw(IndexOfQ3Only())
    cond_literal = np.linalg.cond(literal.errors(q_final, np.zeros(8), GOAL, Z3)[5])
    cond_ours = np.linalg.cond(law.errors(q_final, np.zeros(8), GOAL, Z3)[5])
    assert cond_literal > 1e12
    assert cond_ours < 1e4


def test_compiled_rk4_step_equals_the_python_integrator(law, rng):
    from mobmanip_planner.core.base.integrator import rk4_step

    gains = Gains.uniform(law.model, 2.2, 1.1, 1.0)
    q, q_dot, q_ddot_o = Q0 + rng.normal(0, 0.1, 8), rng.normal(0, 0.2, 8), rng.normal(0, 1, 8)
    target = (GOAL, rng.normal(0, 0.1, 3), rng.normal(0, 0.1, 3))
    inputs = (*target, gains.lambda_v, gains.lambda_l, gains.lambda_ll, q_ddot_o)
    expected = rk4_step(lambda a, b: law.acceleration(a, b, *inputs)[0], q, q_dot, 0.01)
    for got, want in zip(law.rk4(q, q_dot, *inputs, 0.01, 1.0), expected):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    # scale 0: only the constraint-keeping part q_ddot_c = N_dot eta is integrated
    a_c = law.constraint_acceleration(q, q_dot)[0]
    np.testing.assert_allclose(law.rk4(q, q_dot, *inputs, 0.01, 0.0)[2], a_c, atol=1e-12)
