"""Perturbation (21) through the joint-limit guard; Galicki's V_c (32) decreases."""

import numpy as np
from conftest import GOAL, Q0

from mobmanip_planner.core.io.scenario import ObstacleSpec, obstacle_set
from mobmanip_planner.core.obstacles.avoidance import Avoidance
from mobmanip_planner.core.planning.galicki import GalickiController


def test_guard_never_pushes_a_joint_beyond_its_limit(law):
    # a sphere just above link 2: the push of (21) drives the prismatic joint down
    q = Q0.copy()
    p_link2 = law.points_and_jacobians(q)[0][[i for i, b in enumerate(law.collision_body) if b == "link2"][1]]
    sphere = ObstacleSpec("sphere", (p_link2[0], p_link2[1], p_link2[2] + 0.32), 0.25)
    raw = obstacle_set([sphere], 0.5, 0.005, rho=300.0)
    points, jac = law.points_and_jacobians(q)
    literal = raw.perturbation(points, jac, np.zeros(8)).qdd_o
    assert literal[6] < -1.0  # the literal push goes below q2_min
    guarded = Avoidance(law, raw)(q, np.array([0, 0, 0, 0, 0, 0, -0.2, 0]))[0]
    assert guarded[6] >= 0.0  # at the limit: no push down, braking
    q_mid = q.copy()
    q_mid[6] = 0.55  # halfway into the margin: scaled by 1/4
    points, jac = law.points_and_jacobians(q_mid)
    literal_mid = raw.perturbation(points, jac, np.zeros(8)).qdd_o
    guarded_mid = Avoidance(law, raw)(q_mid, np.zeros(8))[0]
    np.testing.assert_allclose(guarded_mid[6], 0.25 * literal_mid[6], rtol=1e-9)


def test_galicki_field_makes_its_function_decrease_as_designed(law, rng):
    sigma = 0.23
    controller = GalickiController(law, sigma=sigma, mu=10.0, alpha=1.0)
    zeros = np.zeros(8)
    for _ in range(3):
        q = Q0 + rng.normal(0, 0.05, 8)
        q_dot, V = controller.velocity(q, GOAL, zeros, 0.0)
        np.testing.assert_allclose(law.kinematics(q)[2] @ q_dot, 0, atol=1e-12)  # q_dot = N eta
        h = 1e-6
        V_next = controller.velocity(q + h * q_dot, GOAL, zeros, 0.0)[1]
        np.testing.assert_allclose((V_next - V) / h, -sigma * V, rtol=1e-4)  # dV/dt = -sigma V^alpha
