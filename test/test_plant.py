"""The RK4 plant: conservation laws, constraints, disturbance, saturation, noise, end stops, faults.

Energies, constraint matrices and the disturbance are recomputed here from the model
(plain CasADi) and from the paper's formula, not taken from the plant.
"""

import math

import casadi as ca
import numpy as np
import pytest

from mobmanip_planner.core.sim.dynamics import Dynamics
from mobmanip_planner.core.sim.plant import (
    Disturbance,
    MeasurementNoise,
    Plant,
    PlantDiverged,
    PlantFault,
    PlantInputFault,
    actuated_mask,
)
from mobmanip_planner.core.model.paper_robot import PaperRobot

G = 9.81
Q0 = np.array([0, 0, np.pi / 2, 0, 0, 0, 0.5, 0.3])  # paper's q_0


@pytest.fixture(scope="module")
def robot():
    return PaperRobot()


@pytest.fixture(scope="module")
def dyn(robot):
    return Dynamics(robot, include_friction=False)


# the conservation tests need the free dynamics (8): end stops off (an inelastic stop dissipates)
@pytest.fixture(scope="module")
def plant(robot, dyn):
    return Plant(robot, dyn, step_s=0.001, end_stops=False)


@pytest.fixture(scope="module")
def disturbed(robot, dyn):
    return Plant(robot, dyn, step_s=0.001, disturbance=Disturbance(), end_stops=False)


#: for finite differences of the energy: a smoother Coulomb term than the default
#: v_eps = 0.01 (the derivatives of tanh(v / v_eps) at velocity zero crossings dominate the
#: RK4 + difference error), same formula otherwise; and a finer step
SMOOTH = Disturbance(v_eps=0.1)
SMOOTH_STEP_S = 0.00025


@pytest.fixture(scope="module")
def smooth_disturbed(robot, dyn):
    return Plant(robot, dyn, step_s=SMOOTH_STEP_S, disturbance=SMOOTH, end_stops=False)


@pytest.fixture(scope="module")
def model_fns(robot):
    q, v = ca.SX.sym("q", robot.n), ca.SX.sym("v", robot.n)
    E = ca.Function("E", [q, v], [robot.kinetic_energy(q, v) + robot.potential_energy(q)])
    A = ca.Function("A", [q], [robot.pfaffian(q)])
    return (lambda q, v: float(E(q, v))), (lambda q: np.array(A(q)))


ETA0 = np.array([0.4, -0.3, 0.8, 0.2, -0.9])  # mixed platform, arm yaw, lift and q3 motion


def test_energy_conserved_without_input(plant, model_fns):
    energy, _ = model_fns
    rng = np.random.default_rng(11)
    for _ in range(2):
        eta = rng.uniform(-1, 1, 5) * np.array([0.5, 0.5, 1.0, 0.3, 1.0])
        s = plant.reset(Q0, eta)
        e0 = energy(s.q, s.q_dot)
        worst = 0.0
        for _ in range(10):
            s = plant.step(np.zeros(5), 1.0)
            worst = max(worst, abs(energy(s.q, s.q_dot) - e0))
        assert s.t_s == pytest.approx(10.0)
        assert worst / abs(e0) <= 1e-6
        assert np.abs(s.q - Q0).max() > 1.0  # it did move (the arm falls, u = 0)


def test_modified_energy_conserved_with_constant_input(plant, model_fns, robot):
    """B constant and u constant: E - (B u).q is a first integral."""
    energy, _ = model_fns
    B = robot.input_matrix()
    u = np.array([2.0, -1.5, 3.0, 400.0, 12.0])
    s = plant.reset(Q0, ETA0)
    w0 = energy(s.q, s.q_dot) - (B @ u) @ s.q
    for _ in range(5):
        s = plant.step(u, 1.0)
        w = energy(s.q, s.q_dot) - (B @ u) @ s.q
        assert abs(w - w0) <= 1e-6 * abs(w0)


@pytest.mark.parametrize("with_disturbance", [False, True])
def test_power_balance(plant, smooth_disturbed, model_fns, robot, with_disturbance):
    """d(T + V)/dt = (B u - D).q_dot, by central differences of the energy."""
    energy, _ = model_fns
    p = smooth_disturbed if with_disturbance else plant
    B = robot.input_matrix()
    u = np.array([5.0, -3.0, 4.0, 380.0, 15.0])
    h = SMOOTH_STEP_S if with_disturbance else 0.001
    states = [p.reset(Q0, ETA0)]
    for _ in range(int(round(0.4 / h))):
        states.append(p.step(u, h))
    e = np.array([energy(s.q, s.q_dot) for s in states])
    # 5-point stencil (error h^4 E^(5) / 30)
    power_fd = (e[:-4] - 8 * e[1:-3] + 8 * e[3:-1] - e[4:]) / (12 * h)
    mask = actuated_mask(robot)
    power = np.array(
        [(B @ u - (SMOOTH(s.q_dot, s.t_s, mask) if with_disturbance else 0)) @ s.q_dot for s in states[2:-2]]
    )
    scale = np.abs(power).max()
    assert scale > 10.0
    # measured errors: ~4e-11 * scale without D, ~3e-7 * scale with D
    np.testing.assert_allclose(power_fd, power, atol=(2e-6 if with_disturbance else 1e-8) * scale)


@pytest.mark.parametrize("q3", [-1.0, 0.3, 1.1314, 1.5])
def test_static_holding_keeps_the_robot_at_rest(plant, q3):
    """u = (0, 0, 0, (m2 + m3) g, m3 g (l3 / 2) cos q3) (paper sign of u5) holds the arm."""
    q = Q0.copy()
    q[7] = q3
    plant.reset(q)
    s = plant.step([0, 0, 0, 40.0 * G, 20.0 * G * 0.1 * math.cos(q3)], 1.0)
    assert not plant.last_clipped.any()
    np.testing.assert_allclose(s.q, q, atol=1e-9)
    np.testing.assert_allclose(s.q_dot, 0, atol=1e-9)
    # the opposite joint-3 sign would need u5 < 0 (clipped to 0 here): the link then drops
    plant.reset(q)
    s = plant.step([0, 0, 0, 40.0 * G, 0.0], 0.2)
    assert s.q_dot[7] > 0.1  # q3 is the angle below horizontal: unheld, it grows


def test_constraints_hold_along_runs(disturbed, model_fns, robot):
    _, A_fn = model_fns
    r, a = robot.params.r, robot.params.a
    u = np.array([20.0, -10.0, 5.0, 420.0, 10.0])
    s = disturbed.reset(Q0, ETA0)
    c0 = s.q[2] - r / (2 * a) * (s.q[3] - s.q[4])
    for _ in range(50):
        s = disturbed.step(u, 0.02)
        residual = A_fn(s.q) @ s.q_dot
        assert np.abs(residual).max() <= 1e-12 * max(1.0, np.abs(s.q_dot).max())
        # the holonomic one integrates: theta - r/(2a)(phi_1 - phi_2) stays constant
        assert s.q[2] - r / (2 * a) * (s.q[3] - s.q[4]) == pytest.approx(c0, abs=1e-10)
    assert np.abs(s.q[:2] - Q0[:2]).max() > 0.05


def test_disturbance_formula():
    d = Disturbance()
    mask = np.array([0, 0, 0, 1, 1, 1, 1, 1.0])
    v = np.array([0.3, -0.2, 0.1, 2.0, -0.005, 0.0, 0.4, -1.0])
    for t in (0.3, 1.7):
        fric = 0.5 * v + 0.5 * np.tanh(v / 0.01)
        fric[:3] = 0
        osc = math.cos(25 * t) * np.array(
            [
                0,
                0,
                0,
                0.2 * math.sin(t),
                0.2 * math.sin(t + math.pi / 6),
                10 * math.sin(t + math.pi / 3),
                50 * math.sin(t + math.pi / 4),
                10 * math.sin(t + math.pi / 2),
            ]
        )
        np.testing.assert_allclose(d(v, t, mask), fric + osc, atol=1e-12)
        sym_v, sym_t = ca.SX.sym("v", 8), ca.SX.sym("t")
        f = ca.Function("D", [sym_v, sym_t], [d.sx(sym_v, sym_t, mask)])
        np.testing.assert_allclose(np.array(f(v, t)).ravel(), fric + osc, atol=1e-12)
    assert d(v, 0.0, mask)[3] == pytest.approx(0.5 * 2.0 + 0.5, abs=1e-9)  # tanh(200) ~ sign
    np.testing.assert_array_equal(actuated_mask(PaperRobot()), mask)


def test_rk4_matches_reference_integration(disturbed, dyn, robot):
    """The generated RK4 kernels equal a numpy RK4 of the reduced model with numeric D."""
    dist, mask = Disturbance(), actuated_mask(robot)
    u = np.array([3.0, 1.0, -2.0, 395.0, 8.0])

    def f(q, eta, t):
        q_dot, _ = dyn.reduced_rhs(q, eta, u)
        return dyn.reduced_rhs(q, eta, u, dist(q_dot, t, mask))

    q, eta, t = Q0.copy(), ETA0.copy(), 0.0
    disturbed.reset(q, eta)
    h = 0.0015 / 2  # step(u, 0.0015) with step_s 0.001 -> 2 sub-steps of 0.75 ms
    for _ in range(6):  # 3 calls
        k1 = f(q, eta, t)
        k2 = f(q + h / 2 * k1[0], eta + h / 2 * k1[1], t + h / 2)
        k3 = f(q + h / 2 * k2[0], eta + h / 2 * k2[1], t + h / 2)
        k4 = f(q + h * k3[0], eta + h * k3[1], t + h)
        q = q + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        eta = eta + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        t += h
    for _ in range(3):
        s = disturbed.step(u, 0.0015)
    np.testing.assert_allclose(s.q, q, atol=1e-12)
    np.testing.assert_allclose(s.eta, eta, atol=1e-12)
    assert s.t_s == pytest.approx(0.0045, abs=1e-15)


def test_chunked_steps_equal_single_steps(plant):
    u = np.array([1.0, 2.0, 0.5, 400.0, 10.0])
    plant.reset(Q0, ETA0)
    for _ in range(123):
        a = plant.step(u)
    plant.reset(Q0, ETA0)
    b = plant.step(u, 0.123)
    np.testing.assert_allclose(a.q, b.q, atol=1e-12)
    np.testing.assert_allclose(a.eta, b.eta, atol=1e-12)
    assert a.t_s == pytest.approx(b.t_s)


def test_saturation_clips(robot, dyn, plant):
    u = np.array([40.0, -30.0, 10.0, 500.0, -5.0])
    clipped = np.array([25.0, -25.0, 10.0, 450.0, 0.0])
    plant.reset(Q0, ETA0)
    a = plant.step(u, 0.05)
    np.testing.assert_array_equal(plant.last_clipped, [True, True, False, True, True])
    np.testing.assert_array_equal(plant.last_u_applied, clipped)
    plant.reset(Q0, ETA0)
    b = plant.step(clipped, 0.05)
    assert not plant.last_clipped.any()
    np.testing.assert_array_equal(a.q, b.q)
    free = Plant(robot, dyn, saturate=False)
    free.reset(Q0, ETA0)
    c = free.step(u, 0.05)
    assert not free.last_clipped.any()
    assert np.abs(c.q - a.q).max() > 1e-4
    with pytest.raises(ValueError):
        plant.step([np.nan, 0, 0, 0, 0], 0.01)


def test_measurement_noise_seeded(robot, dyn):
    noise = MeasurementNoise(position_std=0.01, velocity_std=0.05, seed=42)
    p1, p2 = Plant(robot, dyn, noise=noise), Plant(robot, dyn, noise=noise)
    p3 = Plant(robot, dyn, noise=MeasurementNoise(0.01, 0.05, seed=43))
    for p in (p1, p2, p3):
        p.reset(Q0, ETA0)
    m1 = [p1.measure() for _ in range(500)]
    m2 = [p2.measure() for _ in range(500)]
    m3 = [p3.measure() for _ in range(500)]
    for (a, b), (c, d) in zip(m1, m2):
        np.testing.assert_array_equal(a, c)
        np.testing.assert_array_equal(b, d)
    assert np.abs(m1[0][0] - m3[0][0]).max() > 0
    s = p1.state
    dq = np.array([m[0] - s.q for m in m1])
    dv = np.array([m[1] - s.q_dot for m in m1])
    assert dq.std() == pytest.approx(0.01, rel=0.1)
    assert dv.std() == pytest.approx(0.05, rel=0.1)
    p1.reset(Q0, ETA0)  # reset re-seeds: the sequence repeats
    np.testing.assert_array_equal(p1.measure()[0], m1[0][0])
    q, q_dot = Plant(robot, dyn).measure()
    np.testing.assert_array_equal(q, np.zeros(8))


# --- the plant never runs away: end stops, torque ceiling, faults -------------------------
@pytest.fixture(scope="module")
def sim3_plant(robot):
    """Simulation 3's plant (friction, disturbance), with its end stops."""
    return Plant(robot, Dynamics(robot), step_s=0.002, disturbance=Disturbance())


def test_end_stops_are_the_arm_joints(sim3_plant, robot):
    assert [(i, lo, hi) for i, _, lo, hi, _ in sim3_plant.stops] == [
        (i, robot.q_min[i], robot.q_max[i]) for i in (5, 6, 7)
    ]


@pytest.mark.parametrize(
    "u, joint, side",
    [
        ([0, 0, 0, 0, 0], 6, "min"),  # u4 = 0: the arm falls onto the lower stop of q2
        ([0, 0, 0, 450, 0], 6, "max"),  # full prismatic force upwards: q2 against its upper stop
        ([0, 0, 30, 450, 0], 5, "max"),  # full joint-1 torque: the arm yaw against +pi
        ([0, 0, 0, 450, 20], 7, "min"),  # full joint-3 torque (B column -1): q3 against -pi/2
    ],
)
def test_pushing_into_a_limit_never_passes_it(sim3_plant, robot, model_fns, u, joint, side):
    """Like simulation 3 (disturbance, friction) but with a constant control that drives one
    joint into its stop for 4 s: the joint stays within 1e-6 of the limit, comes to rest
    there, and the nonholonomic constraints still hold."""
    _, A = model_fns
    limit = robot.q_min[joint] if side == "min" else robot.q_max[joint]
    q = Q0.copy()
    q[5] = 0.5 if joint == 5 else 0.0
    q[7] = -1.0 if joint == 7 else q[7]  # link 3 raised: the torque beats gravity from there
    sim3_plant.reset(q, np.array([0.3, 0.2, 0.0, 0.0, 0.0]))
    before = sim3_plant.stop_count
    worst = -np.inf
    for _ in range(400):
        s = sim3_plant.step(u, 0.01)
        beyond = (limit - s.q[joint]) if side == "min" else (s.q[joint] - limit)
        worst = max(worst, beyond)
        assert np.all(s.q[5:] >= robot.q_min[5:] - 1e-6) and np.all(s.q[5:] <= robot.q_max[5:] + 1e-6)
        assert np.abs(A(s.q) @ s.q_dot).max() < 1e-9
    assert worst <= 1e-6
    assert s.q[joint] == pytest.approx(limit, abs=1e-6)  # it did reach the stop ...
    assert abs(s.q_dot[joint]) < 0.05  # ... and rests there (disturbance aside)
    assert sim3_plant.stop_count > before


def test_without_end_stops_the_same_push_passes_the_limit(robot, dyn):
    """The check above can fail: the free dynamics pass the stop."""
    free = Plant(robot, dyn, step_s=0.002, end_stops=False)
    free.reset(Q0)
    for _ in range(100):
        s = free.step(np.zeros(5), 0.01)
    assert s.q[6] < robot.q_min[6] - 0.1


def test_torques_saturate_at_the_physical_ceiling_even_unsaturated(robot, dyn):
    free = Plant(robot, dyn, saturate=False)
    free.reset(Q0)
    free.step([1e300, -1e300, 1e300, 1e300, -1e300], 0.01)
    np.testing.assert_array_equal(free.last_u_applied, [250.0, -250.0, 300.0, 4500.0, -180.0])


def test_non_finite_input_and_divergence_are_plant_faults(robot, dyn, plant):
    plant.reset(Q0)
    with pytest.raises(PlantInputFault, match="finite"):
        plant.step([np.nan, 0, 0, 0, 0], 0.01)
    with pytest.raises(PlantInputFault):
        plant.step([0, 0, 0], 0.01)
    fast = Plant(robot, dyn, step_s=0.001, max_speed=5.0, end_stops=False)
    fast.reset(Q0, np.array([0.0, 0.0, 6.0, 0.0, 0.0]))  # arm yaw at 6 rad/s
    with pytest.raises(PlantDiverged, match="arm_joint1") as info:
        fast.step(np.zeros(5), 0.01)
    assert isinstance(info.value, PlantFault) and isinstance(info.value, FloatingPointError)
