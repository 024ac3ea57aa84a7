"""The paper robot against the formulas printed in Sec. 4 and against finite differences."""

import casadi as ca
import numpy as np
from conftest import Q0


def paper_f(q, l2=0.3, l3=0.2, xr=0.2, yr=0.0):
    """f(q) exactly as printed in Sec. 4."""
    x, y, th, _, _, q1, q2, q3 = q
    c, s = np.cos(th), np.sin(th)
    u = l3 * np.cos(q1) * np.cos(q3) + l2 * np.cos(q1) + xr
    v = l3 * np.sin(q1) * np.cos(q3) + l2 * np.sin(q1) + yr
    return np.array([c * u - s * v + x, s * u + c * v + y, q2 - l3 * np.sin(q3)])


def test_initial_end_effector_position_is_the_papers_p0(law):
    f = law.kinematics(Q0)[0]
    np.testing.assert_allclose(f, [0.0, 0.69, 0.44], atol=5e-3)
    np.testing.assert_allclose(f, paper_f(Q0), atol=1e-12)


def test_forward_kinematics_matches_the_paper_formula(law, rng):
    for _ in range(20):
        q = rng.uniform(-3, 3, 8)
        np.testing.assert_allclose(law.kinematics(q)[0], paper_f(q), atol=1e-12)


def test_jacobian_matches_finite_differences(law, rng):
    q = rng.uniform(-2, 2, 8)
    j = law.kinematics(q)[1]
    h = 1e-6
    fd = np.column_stack([(paper_f(q + h * e) - paper_f(q - h * e)) / (2 * h) for e in np.eye(8)])
    np.testing.assert_allclose(j, fd, atol=1e-8)


def test_null_space_annihilates_the_pfaffian_and_has_full_rank(law, rng):
    for _ in range(10):
        q = rng.uniform(-3, 3, 8)
        _, _, A, N, P = law.kinematics(q)
        np.testing.assert_allclose(A @ N, 0, atol=1e-14)
        assert np.linalg.matrix_rank(N) == 5 and np.linalg.matrix_rank(A) == 3
        np.testing.assert_allclose(A @ P, 0, atol=1e-12)  # projector 1 - A#A
        np.testing.assert_allclose(P @ P, P, atol=1e-12)


def test_pfaffian_encodes_rolling_without_slipping(law):
    # driving both wheels at 1 rad/s moves the platform forward at r m/s without turning
    q = np.array([0, 0, 0.7, 0, 0, 0, 0.5, 0.3])
    q_dot = np.array([0.075 * np.cos(0.7), 0.075 * np.sin(0.7), 0, 1, 1, 0, 0, 0])
    np.testing.assert_allclose(law.kinematics(q)[2] @ q_dot, 0, atol=1e-15)
    # right wheel faster turns left: theta_dot = r/(2a) (phi1_dot - phi2_dot) (contract)
    q_dot = np.array([0.075 / 2 * np.cos(0.7), 0.075 / 2 * np.sin(0.7), 0.075 / 0.4, 1, 0, 0, 0, 0])
    np.testing.assert_allclose(law.kinematics(q)[2] @ q_dot, 0, atol=1e-15)


def test_manipulability_maximum_is_the_papers(robot):
    q3 = np.linspace(0, np.pi, 200001)
    w = 0.2 * np.sin(q3) * (0.3 + 0.2 * np.cos(q3))
    assert abs(w.max() - 0.0697) < 5e-5
    assert abs(q3[w.argmax()] - 1.1314) < 5e-4
    assert abs(robot.manipulability_max() - w.max()) < 1e-9


def test_holonomic_manipulability_equals_det_of_arm_jacobian(robot, rng):
    q = ca.SX.sym("q", 8)
    w = ca.Function("w", [q], [robot.manipulability(q)])
    for _ in range(5):
        qv = rng.uniform(0.1, 2.5, 8)
        q1, q3 = qv[5], qv[7]
        s1, c1, s3, c3 = np.sin(q1), np.cos(q1), np.sin(q3), np.cos(q3)
        jr = np.array(
            [
                [-s1 * (0.3 + 0.2 * c3), 0, -0.2 * c1 * s3],
                [c1 * (0.3 + 0.2 * c3), 0, -0.2 * s1 * s3],
                [0, 1, -0.2 * c3],
            ]
        )
        assert abs(float(w(qv)) - abs(np.linalg.det(jr))) < 1e-12


def test_collision_points_cover_platform_and_links(law):
    points, jac = law.points_and_jacobians(Q0)
    bodies = set(law.collision_body)
    assert {"platform", "column", "link2", "link3"} <= bodies
    # the last link-3 point is the end-effector
    np.testing.assert_allclose(points[-1], law.kinematics(Q0)[0], atol=1e-12)
    # neighbouring points along each link are no further apart than the 0.1 m spacing
    for body in ("link2", "link3", "column"):
        idx = [i for i, b in enumerate(law.collision_body) if b == body]
        gaps = np.linalg.norm(np.diff(points[idx], axis=0), axis=1)
        assert np.all(gaps <= 0.1 + 1e-9)
    h = 1e-6
    fd = (
        law.points_and_jacobians(Q0 + h * np.eye(8)[2])[0]
        - law.points_and_jacobians(Q0 - h * np.eye(8)[2])[0]
    ) / (2 * h)
    np.testing.assert_allclose(jac[:, :, 2], fd, atol=1e-8)
