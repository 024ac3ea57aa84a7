"""One period of law (26): the compiled RK4 step, the exact damping of (21), the acceleration
scale that keeps the planned controls (29) within the limits."""

import numpy as np

from mobmanip_planner.core.assemble import dynamics_of
from mobmanip_planner.core.base.integrator import rk4_step
from mobmanip_planner.core.law.planning_law import Gains
from mobmanip_planner.core.planning.law_controller import LawController

Q0 = np.array([0.0, 0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.5, 0.3])
TARGET = (np.array([3.5, 2.0, 1.0]), np.zeros(3), np.zeros(3))


def test_one_period_is_rk4_of_the_law(law):
    controller = LawController(law, clip_controls=False)
    gains = Gains.uniform(law.model, 3.6, 3.0, 1.0)
    motion = controller.advance(Q0, np.zeros(8), TARGET, gains, np.zeros(8), 0.0, None, law.model, 0.01)
    args = (*TARGET, gains.lambda_v, gains.lambda_l, gains.lambda_ll, np.zeros(8))
    q, q_dot, a = rk4_step(lambda x, v: law.acceleration(x, v, *args)[0], Q0, np.zeros(8), 0.01)
    np.testing.assert_allclose(motion.q_next, q, atol=1e-12)
    np.testing.assert_allclose(motion.q_dot_next, q_dot, atol=1e-12)
    np.testing.assert_allclose(motion.q_ddot, a, atol=1e-12)


def test_damping_of_21_decays_the_velocity_exactly(law):
    controller = LawController(law, clip_controls=False)
    gains = Gains.uniform(law.model, 3.6, 3.0, 1.0)
    free = controller.advance(Q0, np.zeros(8), TARGET, gains, np.zeros(8), 0.0, None, law.model, 0.01)
    damped = controller.advance(Q0, np.zeros(8), TARGET, gains, np.zeros(8), 200.0, None, law.model, 0.01)
    np.testing.assert_allclose(damped.q_dot_next, free.q_dot_next * np.exp(-0.01 * 200.0), atol=1e-12)


def test_acceleration_scale_keeps_the_planned_controls_within_the_limits(law):
    dynamics = dynamics_of(law)
    controller = LawController(law)
    model = law.model
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(20):
        q = Q0 + np.concatenate([rng.normal(0, 0.3, 3), rng.normal(0, 1, 2), rng.normal(0, 0.3, 3)])
        q[6] = np.clip(q[6], 0.6, 1.9)
        q_dot = rng.normal(0, 0.3, 8)
        control_map = dynamics.control_map(q, q_dot)
        q_ddot = rng.normal(0, 30.0, 8)  # far beyond what the actuators give
        s = controller.acceleration_scale(q, q_dot, q_ddot, control_map, model.u_min, model.u_max)
        q_ddot_c = law.constraint_acceleration(q, q_dot)[0]
        NM, NF = control_map
        u_c = NM @ q_ddot_c + NF
        if np.all(u_c >= model.u_min) and np.all(u_c <= model.u_max):
            u = NM @ (q_ddot_c + s * (q_ddot - q_ddot_c)) + NF
            assert np.all(u <= model.u_max + 1e-9) and np.all(u >= model.u_min - 1e-9)
            assert 0.0 <= s < 1.0
            checked += 1
    assert checked >= 10
