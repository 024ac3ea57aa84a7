"""The paper robot through the URDF path (config/robots/paper.yaml: the generated URDF read by
adam) against the hand-written model of Sec. 4: f, A, N, M and F of (8) to 1e-9."""

import casadi as ca
import numpy as np
import pytest

from mobmanip_planner.core.model.paper_robot import PaperRobot
from mobmanip_planner.core.model.robots import robot_file_path
from mobmanip_planner.core.model.urdf_robot import UrdfRobot
from mobmanip_planner.core.sim.dynamics import Dynamics

TOL = 1e-9


@pytest.fixture
def rng():
    return np.random.default_rng(20161)


@pytest.fixture(scope="module")
def pair():
    return PaperRobot(), UrdfRobot(robot_file_path("config/robots/paper.yaml"))


@pytest.fixture(scope="module")
def functions(pair):
    """(hand-written, URDF) CasADi functions q, q_dot -> (f, A, N, M, F, w)."""
    out = []
    for model in pair:
        dyn = Dynamics(model, include_friction=False, compile_c=False)
        q, qd = dyn.q, dyn.q_dot
        out.append(
            ca.Function(
                "all",
                [q, qd],
                [
                    model.end_effector(q),
                    model.pfaffian(q),
                    model.null_space(q),
                    dyn.M_sx,
                    dyn.F_sx,
                    model.manipulability(q),
                ],
            )
        )
    return out


def random_state(rng, model):
    lo = np.where(np.isfinite(model.q_min), model.q_min, -5.0)
    hi = np.where(np.isfinite(model.q_max), model.q_max, 5.0)
    return rng.uniform(lo, hi), rng.uniform(-2.0, 2.0, model.n)


def test_urdf_robot_has_the_paper_robots_names_limits_and_inputs(pair):
    hand, urdf = pair
    assert urdf.joint_names == hand.joint_names
    assert urdf.actuator_names == hand.actuator_names
    assert urdf.free_columns == hand.free_columns
    np.testing.assert_array_equal(urdf.q_min, hand.q_min)
    np.testing.assert_array_equal(urdf.q_max, hand.q_max)
    np.testing.assert_array_equal(urdf.u_min, hand.u_min)
    np.testing.assert_array_equal(urdf.u_max, hand.u_max)
    np.testing.assert_array_equal(urdf.input_matrix(), hand.input_matrix())
    p = hand.params
    assert (urdf.wheel_radius_m, urdf.half_track_m) == pytest.approx((p.r, p.a), abs=1e-15)


@pytest.mark.parametrize("index, name", list(enumerate(["f(q)", "A(q)", "N(q)", "M(q)", "F(q, q_dot)"])))
def test_urdf_path_equals_the_hand_written_model_at_random_states(functions, pair, rng, index, name):
    """200 random states: each of f, A, N, M, F (8) equal to 1e-9 (absolute, SI units)."""
    hand_fn, urdf_fn = functions
    worst = 0.0
    for _ in range(200):
        q, qd = random_state(rng, pair[0])
        a, b = np.array(hand_fn(q, qd)[index]), np.array(urdf_fn(q, qd)[index])
        worst = max(worst, float(np.max(np.abs(a - b))))
    assert worst <= TOL, f"{name}: max |hand-written - URDF| = {worst:.3e}"


def test_urdf_manipulability_is_w_r_where_the_arm_is_below_horizontal(functions, pair, rng):
    """sqrt(det(J J^T)) of the relative position Jacobian = l3 sin q3 (l2 + l3 cos q3) for q3 in (0, pi)."""
    hand_fn, urdf_fn = functions
    for _ in range(100):
        q, qd = random_state(rng, pair[0])
        q[7] = rng.uniform(0.05, np.pi - 0.05)
        assert float(urdf_fn(q, qd)[5]) == pytest.approx(float(hand_fn(q, qd)[5]), abs=TOL)


def test_fitted_collision_spheres_cover_the_urdf_collision_geometry(pair, rng):
    """Every point of the paper URDF's collision boxes and cylinders (500 random points each,
    link frame) lies in one of its link's spheres (config/robots/paper.yaml, fitted)."""
    import xml.etree.ElementTree as ET

    from mobmanip_planner.core.model.robot_file import floats, rpy_matrix

    urdf = pair[1]
    spheres = urdf.robot_file.spheres
    for link in ET.fromstring(urdf.urdf_text).findall("link"):
        mine = [s for s in spheres if s.link == link.get("name")]
        for collision in link.findall("collision"):
            if not mine:  # the wheels: not planned, not covered
                assert link.get("name").startswith("wheel")
                continue
            shape = collision.find("geometry")[0]
            if shape.tag == "box":
                half = floats(shape.get("size"), (0, 0, 0)) / 2
                local = rng.uniform(-half, half, (500, 3))
            else:
                r, h = float(shape.get("radius")), float(shape.get("length"))
                angle, rho = rng.uniform(0, 2 * np.pi, 500), r * np.sqrt(rng.uniform(0, 1, 500))
                local = np.column_stack(
                    [rho * np.cos(angle), rho * np.sin(angle), rng.uniform(-h / 2, h / 2, 500)]
                )
            origin = collision.find("origin")
            points = local @ rpy_matrix(floats(origin.get("rpy"), (0, 0, 0))).T + floats(
                origin.get("xyz"), (0, 0, 0)
            )
            centres = np.array([s.center for s in mine])
            radii = np.array([s.radius for s in mine])
            distance = np.linalg.norm(points[:, None, :] - centres[None], axis=2) - radii[None]
            assert np.all(distance.min(axis=1) <= 1e-9), f"{link.get('name')}: a point outside every sphere"


@pytest.fixture(scope="module")
def urdf_law(pair):
    from mobmanip_planner.core.law.planning_law import PlanningLaw

    return PlanningLaw(pair[1])


def test_a_urdf_robots_sphere_radius_counts_in_the_clearance(urdf_law, pair):
    """Clearance (20) from the surface of each collision sphere: c = |P_l - centre| - R - r_l -
    delta, in the compiled kernel, in numpy and in the referee (clearance_per_obstacle)."""
    from mobmanip_planner.core.obstacles.avoidance import Avoidance
    from mobmanip_planner.core.obstacles.obstacle_set import ObstacleSet
    from mobmanip_planner.core.obstacles.shapes import Sphere

    law = urdf_law
    radii = np.asarray(pair[1].collision_radii())
    np.testing.assert_array_equal(law.collision_radii, radii)
    assert radii.max() > 0.15  # the platform's spheres
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.6, 0.3])
    points = np.asarray(law.collision_points_only(q)[0]).reshape(-1, 3)
    centre = points[0] + [0.0, -0.55, 0.0]
    sphere = ObstacleSet([Sphere(tuple(centre), 0.1)], 0.6, 0.005, rho=10.0)
    expected = float((np.linalg.norm(points - centre, axis=1) - 0.1 - radii - 0.005).min())
    kernel = Avoidance(law, sphere)
    assert kernel._kernel is not None
    assert kernel.clearance_per_obstacle(q)[0] == pytest.approx(expected, abs=1e-12)
    numpy_only = Avoidance(law, sphere)
    numpy_only._kernel = None
    assert numpy_only.clearance_per_obstacle(q)[0] == pytest.approx(expected, abs=1e-12)
    # the radius enters the push too: the kernel and numpy agree on (21) with radii
    push_k, kappa_k, lowest_k = kernel(q, np.zeros(8))
    push_n, kappa_n, lowest_n = numpy_only(q, np.zeros(8))
    assert kappa_k > 0.0 and kappa_k == pytest.approx(kappa_n, rel=1e-10)
    np.testing.assert_allclose(push_k, push_n, rtol=1e-9, atol=1e-9)
    assert lowest_k == pytest.approx(expected, abs=1e-12)
    without = float((np.linalg.norm(points - centre, axis=1) - 0.1 - 0.005).min())
    assert sphere.min_clearance(points) == pytest.approx(without)  # points alone: no radius
