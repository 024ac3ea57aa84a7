"""core/model/index.py: performance index (9)-(10) of the paper robot against its analytic terms."""

import casadi as ca
import numpy as np
import pytest
from conftest import Q0

from mobmanip_planner.core.model.index import JointLimitPenalty, performance_index

L2, L3 = 0.3, 0.2  # config/paper_robot.yaml (paper, Sec. 4)
Q_ARM_MIN = np.array([-np.pi, 0.5, -np.pi / 2])
Q_ARM_MAX = np.array([np.pi, 2.0, 1.5 * np.pi])


def w_analytic(q3):
    """w^r = l3 sin q3 (l2 + l3 cos q3), Sec. 4."""
    return L3 * np.sin(q3) * (L2 + L3 * np.cos(q3))


@pytest.fixture(scope="module")
def index_fn(robot):
    q = ca.SX.sym("q", robot.n)
    return ca.Function("I", [q], [performance_index(robot, q), robot.manipulability(q)])


@pytest.fixture(scope="module")
def penalty_derivatives():
    """kappa^I(c) and its first four derivatives (CasADi, exact)."""
    c = ca.SX.sym("c")
    out = [JointLimitPenalty()(c)]
    for _ in range(4):
        out.append(ca.jacobian(out[-1], c))
    return ca.Function("kappa", [c], out)


def test_manipulability_term_is_the_analytic_w_of_the_paper_robot(robot, index_fn, rng):
    for _ in range(20):
        q = rng.uniform(-3, 3, 8)
        assert float(index_fn(q)[1]) == pytest.approx(w_analytic(q[7]), abs=1e-15)


def test_manipulability_maximum_is_0_0697_at_q3_1_1314(robot):
    q3 = np.linspace(0.0, np.pi, 200001)
    w = w_analytic(q3)
    assert q3[np.argmax(w)] == pytest.approx(1.1314, abs=1e-4)
    assert w.max() == pytest.approx(0.0697, abs=5e-5)
    assert robot.manipulability_max() == pytest.approx(w.max(), rel=1e-9)


def test_index_away_from_the_limits_is_minus_w_plus_the_posture_term(index_fn, rng):
    for _ in range(20):
        # arm well inside its limits; the platform and wheels have none and do not enter
        q = np.concatenate(
            [
                rng.uniform(-50, 50, 5),
                [rng.uniform(-3.0, 3.0), rng.uniform(0.61, 1.89), rng.uniform(-1.4, 4.6)],
            ]
        )
        expected = -w_analytic(q[7]) + 0.5 * 0.01 * q[5] ** 2  # posture: arm_yaw_weight / 2 q1^2
        assert float(index_fn(q)[0]) == pytest.approx(expected, abs=1e-15)


@pytest.mark.parametrize(
    "joint, side", [(5, "min"), (5, "max"), (6, "min"), (6, "max"), (7, "min"), (7, "max")]
)
def test_index_near_a_limit_adds_rho_eps_minus_c_to_the_fourth(index_fn, joint, side):
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.2, 1.0])
    distance = 0.04
    limit = (Q_ARM_MIN if side == "min" else Q_ARM_MAX)[joint - 5]
    q[joint] = limit + distance if side == "min" else limit - distance
    expected = -w_analytic(q[7]) + 0.005 * q[5] ** 2 + 5.0 * (0.1 - distance) ** 4
    assert float(index_fn(q)[0]) == pytest.approx(expected, abs=1e-15)


def test_penalty_is_zero_away_from_the_limits_and_rho_eps_minus_c_to_the_fourth_inside():
    kappa = JointLimitPenalty(weight=5.0, margin=0.1)
    for c in (0.1, 0.1000001, 0.5, 10.0):
        assert float(ca.evalf(kappa(ca.SX(c)))) == 0.0
    for c in (-0.05, 0.0, 0.03, 0.0999):
        assert float(ca.evalf(kappa(ca.SX(c)))) == pytest.approx(5.0 * (0.1 - c) ** 4, rel=1e-14)


def test_penalty_is_three_times_continuously_differentiable_at_the_margin(penalty_derivatives):
    """Law (26) differentiates I three times: kappa, kappa', kappa'', kappa''' are continuous at
    c = 0.1; the fourth derivative jumps by 4! rho = 120 there."""
    eps = 1e-7
    inside = [float(v) for v in penalty_derivatives(0.1 - eps)]
    outside = [float(v) for v in penalty_derivatives(0.1 + eps)]
    for order in range(4):
        assert abs(inside[order] - outside[order]) < 1e-4, (order, inside[order], outside[order])
    assert inside[4] - outside[4] == pytest.approx(120.0, rel=1e-5)
    # the exact derivatives are those of 5 (0.1 - c)^4 inside
    c = 0.03
    d = [float(v) for v in penalty_derivatives(c)]
    np.testing.assert_allclose(d, [5 * 0.07**4, -20 * 0.07**3, 60 * 0.07**2, -120 * 0.07, 120], rtol=1e-12)


def test_penalty_third_derivative_by_finite_differences_is_continuous_at_the_margin():
    """Independent of CasADi: central differences of the numeric penalty across c = 0.1."""
    kappa = JointLimitPenalty()

    def value(c):
        return float(ca.evalf(kappa(ca.SX(c))))

    h = 1e-3

    def third(c):
        return (value(c + 2 * h) - 2 * value(c + h) + 2 * value(c - h) - value(c - 2 * h)) / (2 * h**3)

    samples = np.array([third(c) for c in (0.1 - 5 * h, 0.1 - 2 * h, 0.1, 0.1 + 2 * h, 0.1 + 5 * h)])
    np.testing.assert_allclose(samples, [-120 * 5 * h, -120 * 2 * h, samples[2], 0.0, 0.0], atol=2e-3)
    assert abs(samples[2]) < 0.2  # O(h) at the margin, no jump


def test_documented_gradients_at_q0_penalty_below_manipulability(robot):
    """Docstring of JointLimitPenalty: at q0 (q2 = 0.5, on its lower limit) the penalty's gradient
    0.02 stays below the manipulability's 0.09."""
    q = ca.SX.sym("q", 8)
    gradient = ca.Function("g", [q], [ca.gradient(performance_index(robot, q), q)])
    g = np.array(gradient(Q0)).ravel()
    assert g[6] == pytest.approx(-4 * 5.0 * 0.1**3, rel=1e-12)  # d/dq2 of 5 (0.1 - (q2 - 0.5))^4 = -0.02
    dw = L3 * np.cos(0.3) * (L2 + L3 * np.cos(0.3)) - L3**2 * np.sin(0.3) ** 2
    assert g[7] == pytest.approx(-dw, rel=1e-12) and dw == pytest.approx(0.09, abs=0.001)
    assert abs(g[6]) < abs(g[7])
