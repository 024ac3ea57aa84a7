"""core/planning/tracking.py: the divergence monitor's verdicts, and the braking hold checked
against the simulated plant (an independent integration of the dynamics (8))."""

import numpy as np
import pytest

from mobmanip_planner.core.assemble import dynamics_of
from mobmanip_planner.core.planning.settings import TrackingGains
from mobmanip_planner.core.planning.tracking import BRAKE_RATE, TrackingMonitor, brake_controls
from mobmanip_planner.core.sim.plant import Plant

Q0 = np.array([0.0, 0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.5, 0.3])


def off_by(q, base_m=0.0):
    q = q.copy()
    q[0] += base_m
    return q


def test_within_the_tolerances_the_plan_is_followed(law):
    monitor = TrackingMonitor(law)
    ee = law.kinematics(Q0)[0]
    assert monitor.check(0.0, off_by(Q0, 0.04), Q0, law.kinematics(off_by(Q0, 0.04))[0]).action == "follow"
    assert monitor.check(0.0, Q0, Q0, ee).action == "follow" and monitor.divergences == 0


def test_a_divergence_is_a_replan_quoting_the_measured_errors(law):
    monitor = TrackingMonitor(law)
    verdict = monitor.check(0.0, off_by(Q0, 0.06), Q0, law.kinematics(Q0)[0])
    assert verdict.action == "replan" and "base 0.060 m" in verdict.text and monitor.divergences == 1


def test_more_than_max_replans_within_the_window_is_a_fault(law):
    monitor = TrackingMonitor(law, TrackingGains(max_replans=3, replan_window_s=2.0))
    ee = law.kinematics(Q0)[0]
    actions = [monitor.check(0.5 * i, off_by(Q0, 0.06), Q0, ee).action for i in range(4)]
    assert actions == ["replan", "replan", "replan", "fault"]


def test_replans_spread_beyond_the_window_and_a_cleared_monitor_go_on(law):
    monitor = TrackingMonitor(law, TrackingGains(max_replans=1, replan_window_s=1.0))
    ee = law.kinematics(Q0)[0]
    assert [monitor.check(1.5 * i, off_by(Q0, 0.06), Q0, ee).action for i in range(4)] == ["replan"] * 4
    monitor.check(10.0, off_by(Q0, 0.06), Q0, ee)
    monitor.clear()
    assert monitor.check(10.1, off_by(Q0, 0.06), Q0, ee).action == "replan"
    assert monitor.divergences == 6


@pytest.fixture(scope="module")
def dynamics(law):
    return dynamics_of(law)


def actuated_rows(model):
    return np.flatnonzero(np.any(model.input_matrix() != 0, axis=1))


def test_at_rest_the_brake_holds_the_robot_against_gravity(law, dynamics):
    model = law.model
    rows = actuated_rows(model)
    u = brake_controls(law, dynamics, rows, Q0, np.zeros(8))
    np.testing.assert_allclose(u, dynamics.controls(Q0, np.zeros(8), np.zeros(8)), atol=1e-9)
    plant = Plant(model, dynamics, step_s=0.002, end_stops=False)
    plant.reset(Q0)
    for _ in range(100):
        plant.step(brake_controls(law, dynamics, rows, plant.state.q, plant.state.q_dot), 0.01)
    assert np.abs(plant.state.q - Q0).max() < 1e-6, "the arm moved under the holding controls"


def test_the_brake_stops_a_moving_robot_within_the_limits(law, dynamics):
    """Driving at 0.5 rad/s on each wheel and moving the arm: under the brake, recomputed every
    10 ms from the plant's state, the actuated speeds decay about as exp(-rate t), and the
    controls stay within the limits without clipping."""
    model = law.model
    rows = actuated_rows(model)
    plant = Plant(model, dynamics, step_s=0.002, end_stops=False, saturate=False)
    eta = np.array([0.5, 0.5, 0.3, 0.1, -0.2])
    plant.reset(Q0, eta)
    speed0 = np.abs(plant.state.q_dot[rows]).max()
    controls = []
    for _ in range(60):  # 0.6 s = 3 time constants
        u = brake_controls(law, dynamics, rows, plant.state.q, plant.state.q_dot)
        controls.append(u)
        plant.step(u, 0.01)
    speed = np.abs(plant.state.q_dot[rows]).max()
    expected = speed0 * np.exp(-BRAKE_RATE * 0.6)
    assert speed < 2.0 * expected, (
        f"speed {speed:.4f} after 0.6 s (exp decay: {expected:.4f}) from {speed0:.3f}"
    )
    u = np.array(controls)
    assert np.all(u >= model.u_min - 1e-9) and np.all(u <= model.u_max + 1e-9)


def test_a_fast_robot_brakes_at_the_limits_never_beyond(law, dynamics):
    model = law.model
    rows = actuated_rows(model)
    plant = Plant(model, dynamics, step_s=0.002, end_stops=False)
    plant.reset(Q0, np.array([30.0, 30.0, 3.0, 1.0, 2.0]))
    q, q_dot = plant.state.q, plant.state.q_dot
    u = brake_controls(law, dynamics, rows, q, q_dot)
    assert np.all(u >= model.u_min - 1e-9) and np.all(u <= model.u_max + 1e-9)
    assert np.isclose(u, model.u_min).any() or np.isclose(u, model.u_max).any(), "not braking at a limit"
