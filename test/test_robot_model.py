"""The robot-model interface (core/model/robot_model.py): what every model must satisfy, checked on
the models shipped (the paper robot here; TIAGo in test_tiago.py), and the interface's defaults."""

import casadi as ca
import numpy as np
import pytest

from mobmanip_planner.core.model.paper_robot import PaperRobot
from mobmanip_planner.core.model.robot_model import RobotModel


@pytest.fixture(scope="module")
def model():
    return PaperRobot()


def numeric(model, fn, q):
    x = ca.SX.sym("q", model.n)
    return np.array(ca.Function("f", [x], [fn(x)])(q), dtype=float)


def test_sizes_and_names_are_consistent(model):
    assert len(model.joint_names) == model.n and len(model.actuator_names) == model.n - model.k
    assert model.q_min.shape == model.q_max.shape == (model.n,)
    assert model.u_min.shape == model.u_max.shape == (model.n - model.k,)
    assert np.all(model.u_min <= model.u_max) and np.all(model.q_min < model.q_max)
    assert model.input_matrix().shape == (model.n, model.n - model.k)
    assert len(model.free_columns) == model.n - model.m - model.k


def test_null_space_spans_the_constraints(model, rng):
    for _ in range(10):
        q = rng.uniform(-1, 1, model.n)
        A, N = numeric(model, model.pfaffian, q), numeric(model, model.null_space, q)
        assert A.shape == (model.k, model.n) and N.shape == (model.n, model.n - model.k)
        np.testing.assert_allclose(A @ N, 0.0, atol=1e-12)
        assert np.linalg.matrix_rank(N) == model.n - model.k


def test_platform_geometry_is_consistent(model):
    (x0, x1), (y0, y1) = model.platform_box_m()
    assert x0 < 0 < x1 and y0 < 0 < y1
    corners = [np.hypot(x, y) for x in (x0, x1) for y in (y0, y1)]
    assert max(corners) == pytest.approx(model.footprint_radius())
    assert model.platform_top_m() > 0 and model.nominal_reach_m() > 0


def test_height_band_of_the_paper_robot_is_q2_minus_and_plus_l3(model):
    """f_z = q2 - l3 sin q3 with q2 in [0.5, 2.0], q3 in [-pi/2, 3 pi/2]: 0.3 .. 2.2 m."""
    lo, hi = model.end_effector_height_range()
    assert lo == pytest.approx(0.5 - 0.2, abs=1e-6) and hi == pytest.approx(2.0 + 0.2, abs=1e-6)


def test_interface_defaults():
    class Minimal(RobotModel):
        joint_names, actuator_names = ("a", "b"), ("b",)
        m, k, free_columns = 1, 0, (1,)
        q_min, q_max = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
        u_min, u_max = np.array([-1.0]), np.array([1.0])

        def end_effector(self, q):
            return q[:1]

        def pfaffian(self, q):
            return ca.SX.zeros(0, 2)

        def null_space(self, q):
            return ca.SX.eye(2)

        def input_matrix(self):
            return np.array([[0.0], [1.0]])

        def manipulability(self, q):
            return ca.SX(1)

        def collision_geometry(self, q):
            raise NotImplementedError

        def kinetic_energy(self, q, q_dot):
            return ca.dot(q_dot, q_dot) / 2

        def potential_energy(self, q):
            return ca.SX(0)

    model = Minimal()
    assert model.n == 2 and np.isnan(model.manipulability_max())
    assert model.platform_box_m() == ((-0.0, 0.0), (-0.0, 0.0))
    assert float(ca.evalf(model.posture_term(ca.SX.sym("q", 2)))) == 0.0
