"""Dynamics (8)/(29) of the paper robot against references that do not use core/sim/dynamics.py.

References: numerical derivatives of the model's T and V (plain CasADi evaluation of
RobotModel.kinetic_energy / potential_energy), the hand-derived static holding forces of
the paper robot, and the Lagrange-multiplier (KKT) form of (8).
"""

import casadi as ca
import numpy as np
import pytest

from mobmanip_planner.core.sim.dynamics import Dynamics
from mobmanip_planner.core.model.paper_robot import PaperRobot

G = 9.81
M2 = M3 = 20.0  # paper: link masses
L3 = 0.2  # paper: last link length


@pytest.fixture(scope="module")
def robot():
    return PaperRobot()


@pytest.fixture(scope="module")
def dyn(robot):
    d = Dynamics(robot)
    d.compile_all()
    return d


@pytest.fixture(scope="module")
def model_fns(robot):
    """Plain CasADi functions of the model (not the Dynamics class): T, V, A, N."""
    q, v = ca.SX.sym("q", robot.n), ca.SX.sym("v", robot.n)
    T = ca.Function("T", [q, v], [robot.kinetic_energy(q, v)])
    V = ca.Function("V", [q], [robot.potential_energy(q)])
    A = ca.Function("A", [q], [robot.pfaffian(q)])
    N = ca.Function("N", [q], [robot.null_space(q)])
    return (
        lambda q, v: float(T(q, v)),
        lambda q: float(V(q)),
        lambda q: np.array(A(q)),
        lambda q: np.array(N(q)),
    )


def random_q(rng):
    return np.concatenate(
        [
            rng.uniform(-2, 2, 2),
            rng.uniform(-np.pi, np.pi, 3),
            [rng.uniform(-np.pi, np.pi), rng.uniform(0.5, 2.0), rng.uniform(-1.5, 4.7)],
        ]
    )


def random_eta(rng, scale=1.0):
    return scale * np.array(
        [
            rng.uniform(-0.5, 0.5),
            rng.uniform(-0.5, 0.5),
            rng.uniform(-1, 1),
            rng.uniform(-0.3, 0.3),
            rng.uniform(-1, 1),
        ]
    )


def test_mass_matrix_symmetric_positive_definite(dyn):
    rng = np.random.default_rng(1)
    for _ in range(20):
        M = dyn.mass_matrix(random_q(rng))
        assert M.shape == (8, 8)
        np.testing.assert_allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 1e-4


def test_mass_matrix_matches_finite_differences_of_T(dyn, model_fns):
    T, _, _, _ = model_fns
    rng = np.random.default_rng(2)
    h = 0.5  # T is quadratic in q_dot: the central second difference is exact up to rounding
    E = np.eye(8)
    for _ in range(3):
        q = random_q(rng)
        v = rng.normal(size=8)
        M_fd = np.empty((8, 8))
        for i in range(8):
            for j in range(8):
                M_fd[i, j] = (
                    T(q, v + h * E[i] + h * E[j])
                    - T(q, v + h * E[i] - h * E[j])
                    - T(q, v - h * E[i] + h * E[j])
                    + T(q, v - h * E[i] - h * E[j])
                ) / (4 * h * h)
        M = dyn.mass_matrix(q)
        np.testing.assert_allclose(M, M_fd, atol=1e-9 * np.abs(M_fd).max())
        assert T(q, v) == pytest.approx(0.5 * v @ M @ v, rel=1e-12)


def test_bias_matches_euler_lagrange_by_finite_differences(dyn, model_fns):
    """M q_ddot + F = d/dt(dT/dq_dot) - dT/dq + dV/dq along q(t) = q + v t + a t^2 / 2."""
    T, V, _, _ = model_fns
    E = np.eye(8)
    rng = np.random.default_rng(3)

    def dT_dv(q, v):  # exact: T quadratic in v
        return np.array([(T(q, v + E[i]) - T(q, v - E[i])) / 2 for i in range(8)])

    for _ in range(3):
        q, v, a = random_q(rng), rng.normal(size=8), rng.normal(size=8)
        ht = 1e-4
        p = [dT_dv(q + v * t + 0.5 * a * t * t, v + a * t) for t in (-ht, ht)]
        dp_dt = (p[1] - p[0]) / (2 * ht)
        hq = 1e-6
        dT_dq = np.array([(T(q + hq * E[i], v) - T(q - hq * E[i], v)) / (2 * hq) for i in range(8)])
        dV_dq = np.array([(V(q + hq * E[i]) - V(q - hq * E[i])) / (2 * hq) for i in range(8)])
        reference = dp_dt - dT_dq + dV_dq
        ours = dyn.mass_matrix(q) @ a + dyn.bias(q, v)
        np.testing.assert_allclose(ours, reference, atol=2e-5 * max(1.0, np.abs(reference).max()))


@pytest.mark.parametrize("q3", [-1.2, 0.0, 0.3, 1.1314, 2.5, 4.0])
def test_static_holding_controls(dyn, q3):
    """At rest only gravity acts: u = (0, 0, 0, (m2 + m3) g, m3 g (l3 / 2) cos q3)."""
    rng = np.random.default_rng(int(100 * (q3 + 2)))
    q = random_q(rng)
    q[7] = q3
    u = dyn.controls(q, np.zeros(8), np.zeros(8))
    expected = np.array([0, 0, 0, (M2 + M3) * G, M3 * G * L3 / 2 * np.cos(q3)])
    np.testing.assert_allclose(u, expected, atol=1e-9)
    assert u[3] == pytest.approx(392.4)


def test_controls_inverse_of_reduced_model_and_kkt(dyn, model_fns, robot):
    """u -> reduced RHS -> q_ddot -> (29) gives u back; and q_ddot solves the KKT form of (8)."""
    _, _, A_fn, N_fn = model_fns
    B = robot.input_matrix()
    rng = np.random.default_rng(4)
    for _ in range(5):
        q, eta = random_q(rng), random_eta(rng)
        u = rng.uniform(robot.u_min, robot.u_max)
        q_dot, eta_dot = dyn.reduced_rhs(q, eta, u)
        N = N_fn(q)
        np.testing.assert_allclose(q_dot, N @ eta, atol=1e-14)
        h = 1e-6
        N_dot = (N_fn(q + h * q_dot) - N_fn(q - h * q_dot)) / (2 * h)
        q_ddot = N @ eta_dot + N_dot @ eta
        np.testing.assert_allclose(dyn.controls(q, q_dot, q_ddot), u, atol=1e-6 * np.abs(u).max())
        # KKT: [M A^T; A 0] [q_ddot; lambda] = [B u - F; -A_dot q_dot]
        A = A_fn(q)
        A_dot = (A_fn(q + h * q_dot) - A_fn(q - h * q_dot)) / (2 * h)
        M, F = dyn.mass_matrix(q), dyn.bias(q, q_dot)
        K = np.block([[M, A.T], [A, np.zeros((3, 3))]])
        sol = np.linalg.solve(K, np.concatenate([B @ u - F, -A_dot @ q_dot]))
        np.testing.assert_allclose(q_ddot, sol[:8], atol=1e-6 * max(1.0, np.abs(sol[:8]).max()))


def test_disturbance_input_enters_like_F(dyn):
    """D on the LHS of (8): a generalised force d is equivalent to adding N^# d to u."""
    rng = np.random.default_rng(5)
    q, eta = random_q(rng), random_eta(rng)
    d = rng.normal(size=8)
    d[:3] = 0.0
    u = rng.normal(size=5)
    _, with_d = dyn.reduced_rhs(q, eta, u, d)
    N_pinv = np.array(ca.Function("Np", [dyn.q], [dyn.N_pinv_sx])(q))
    _, shifted = dyn.reduced_rhs(q, eta, u - N_pinv @ d)
    np.testing.assert_allclose(with_d, shifted, atol=1e-10)


def test_energy_and_symbolic_pieces(dyn, model_fns, robot):
    T, V, _, _ = model_fns
    rng = np.random.default_rng(6)
    q, v = random_q(rng), rng.normal(size=8)
    assert dyn.energy(q, v) == pytest.approx(T(q, v) + V(q), rel=1e-12)
    e, t, p = dyn.energies(q, v)
    assert (t, p) == (pytest.approx(T(q, v), rel=1e-12), pytest.approx(V(q), rel=1e-12))
    assert dyn.M_sx.shape == (8, 8) and dyn.F_sx.shape == (8, 1)
    assert dyn.N_pinv_sx.shape == (5, 8)
    N_pinv = np.array(ca.Function("Np", [dyn.q], [dyn.N_pinv_sx])(q))
    np.testing.assert_allclose(N_pinv @ robot.input_matrix(), np.eye(5), atol=1e-12)
    # (30) split: u = N#M q_ddot + N#F
    a = rng.normal(size=8)
    f = ca.Function("split", [dyn.q, dyn.q_dot], [dyn.NpinvM_sx, dyn.NpinvF_sx])
    NM, NF = (np.array(x) for x in f(q, v))
    np.testing.assert_allclose(dyn.controls(q, v, a), NM @ a + NF.ravel(), atol=1e-9)


def test_eta_from_q_dot_roundtrip(dyn, model_fns):
    _, _, _, N_fn = model_fns
    rng = np.random.default_rng(7)
    q, eta = random_q(rng), random_eta(rng)
    np.testing.assert_allclose(dyn.eta_from_q_dot(q, N_fn(q) @ eta), eta, atol=1e-12)
