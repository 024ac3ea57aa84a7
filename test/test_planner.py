"""The planner built directly: reject, fault and resume, reached, stuck, the route decision,
divergence, and its public state (the node never writes it). The supervision against the
simulated plant: test_supervision.py."""

import numpy as np
import pytest

from mobmanip_planner.core.assemble import dynamics_of, obstacle_set
from mobmanip_planner.core.io.scenario import ObstacleSpec, load_scenario
from mobmanip_planner.core.law.planning_law import Gains
from mobmanip_planner.core.planning.command import FINAL_STATES, State
from mobmanip_planner.core.planning.planner import Planner
from mobmanip_planner.core.planning.settings import PlannerSettings, RouteSettings, StopCriterion
from mobmanip_planner.core.planning.step_io import Measured, ObstacleUpdate, StepInput

Q0 = np.array([0.0, 0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.5, 0.3])


def planner_of(law, route_worker=None, **settings):
    gains = Gains.uniform(law.model, 3.6, 3.0, 1.0)
    strategies = {} if route_worker is None else {"route_worker": route_worker}
    return Planner(law, gains, dynamics_of(law), PlannerSettings(**settings), **strategies)


def step(planner, t, q, q_dot):
    """One step on a fresh measurement; its command."""
    return planner.step(StepInput.of(t, q, q_dot)).command


def obstacles(specs, zone=0.5):
    return ObstacleUpdate(tuple(specs), obstacle_set(specs, zone, 0.005, 3000.0), zone)


def follow(planner, q, steps, t0=0.0):
    """Perfect tracking: the measurement is the plan."""
    q_dot = np.zeros_like(q)
    command = None
    for i in range(steps):
        command = step(planner, t0 + i * planner.period_s, q, q_dot)
        q, q_dot = planner.reference
        if command.state in FINAL_STATES:
            break
    return command, q, q_dot


def test_state_is_an_enum_and_read_only(law):
    planner = planner_of(law)
    assert planner.state is State.IDLE and planner.state == "idle"
    with pytest.raises(AttributeError):
        planner.state = State.MOVING


def test_free_space_goal_is_reached_by_the_direct_motion(law):
    planner = planner_of(law)
    planner.reset(Q0)
    assert planner.set_goal((1.5, 1.0, 0.8), 0.0) is State.MOVING
    command, q, _ = follow(planner, Q0, 2000)
    assert command.state is State.REACHED
    assert np.linalg.norm(law.kinematics(q)[0] - (1.5, 1.0, 0.8)) <= 1e-3
    assert any("direct motion" in e for _, e in planner.events)


@pytest.mark.parametrize(
    "goal, words",
    [
        ((1.0, 1.0, 5.0), "height"),
        ((1.0, 1.0, 0.05), "height"),
        ((np.nan, 0.0, 1.0), "finite"),
        ((0.5, 1.3, 0.7), "inside"),
    ],
)
def test_impossible_goals_are_rejected_at_once_with_the_reason(law, goal, words):
    planner = planner_of(law)
    sphere = ObstacleSpec("sphere", (0.5, 1.3, 0.7), 0.25)
    planner.set_obstacles(obstacles([sphere]))
    planner.reset(Q0)
    assert planner.set_goal(goal, 0.0) is State.REJECTED
    assert words in planner.reason and planner.goal is None
    command = step(planner, 0.0, Q0, np.zeros(8))
    assert command.state is State.REJECTED and np.all(np.isfinite(command.u))


def stale(t, q, q_dot, age_s=1.0):
    return StepInput(t, Measured(np.asarray(q), np.asarray(q_dot), age_s=age_s))


def test_fault_holds_and_resume_goes_on_with_the_goal_from_the_measured_state(law):
    planner = planner_of(law)
    planner.reset(Q0)
    planner.set_goal((1.5, 1.0, 0.8), 0.0)
    _, q, q_dot = follow(planner, Q0, 50)
    out = planner.step(stale(0.5, q, q_dot))
    assert out.state is State.FAULT and "stale" in out.reason and np.allclose(out.command.q_dot_ref, 0)
    out = planner.step(StepInput.of(0.6, q, np.zeros(8)))  # good again: resumed from q at rest
    assert out.state is State.MOVING and any("resuming" in text for _, text in out.events)
    command, q, _ = follow(planner, q, 2000, t0=0.61)
    assert command.state is State.REACHED


def test_a_goal_resumed_on_a_moving_robot_is_planned_from_rest_and_reached(law):
    """Live, a new plant was kicked by the fault hold before measurements resumed: the plan
    resumed from the measured velocity (the arm's last joint at 0.57 rad/s) spun the arm and
    diverged (the platform ran 1.9 m past a goal 0.3 m away). The plan starts at rest whatever the
    measured velocity; the feedback brakes the robot onto it, and the goal is reached."""
    from mobmanip_planner.core.assemble import build_plant, build_planner

    scene = load_scenario()
    case = scene.case("sim2")
    planner, plant = build_planner(scene, case, law), build_plant(case, law)
    planner.set_obstacles(obstacles(scene.obstacles))
    q0 = np.array(scene.start_q)
    q_dot0 = np.array([0.0, 0.002, 0.0, 0.033, 0.033, 0.0, 0.027, 0.567])  # measured live at the resume
    plant.reset(q0, plant.dynamics.eta_from_q_dot(q0, q_dot0))
    goal = law.kinematics(q0)[0] + [0.0, 0.3, 0.05]
    planner.reset(q0)
    planner.set_goal(goal, 0.0)
    assert planner.step(stale(0.0, q0, np.zeros(8))).state is State.FAULT
    q, q_dot = plant.measure()
    errors = []
    for i in range(3000):
        command = step(planner, i * planner.period_s, q, q_dot)
        plant.step(command.u, planner.period_s)
        q, q_dot = plant.measure()
        errors.append(float(np.linalg.norm(law.kinematics(q)[0] - goal)))
        if command.state is not State.MOVING:
            break
    assert command.state is State.REACHED, command.reason
    assert max(errors) < 0.35 and errors[-1] < 0.005, (
        f"worst error {max(errors):.3f} m, final {errors[-1]:.4f} m"
    )


def test_resume_without_an_active_goal_is_idle(law):
    planner = planner_of(law)
    out = planner.step(StepInput(0.0, None))
    assert out.state is State.FAULT and "no valid /joint_states" in out.reason
    assert np.all(out.u == 0)  # nothing to hold yet: no torque
    assert planner.step(StepInput.of(0.01, Q0, np.zeros(8))).state is State.IDLE


def test_a_blocked_straight_way_is_planned_around_before_moving(law):
    scene = load_scenario()
    planner = planner_of(law)
    planner.set_obstacles(obstacles(scene.obstacles))
    planner.reset(Q0)
    planner.set_goal(scene.goal, 0.0)
    command = step(planner, 0.0, Q0, np.zeros(8))
    assert command.following_route
    assert planner.events and "route of" in planner.events[0][1]


def test_no_route_waits_with_the_reason_and_searches_again_periodically(law):
    ring = [
        ObstacleSpec("cylinder", (3.0 + 0.9 * np.cos(a), 0.9 * np.sin(a), 0.1), 0.3, 0.2)
        for a in np.linspace(0, 2 * np.pi, 14, endpoint=False)
    ]
    planner = planner_of(law, route=RouteSettings(planning_checks=1500))
    planner.set_obstacles(obstacles(ring))
    planner.reset(Q0)
    planner.set_goal((3.0, 0.0, 1.0), 0.0)
    command = step(planner, 0.0, Q0, np.zeros(8))
    assert command.state is State.WAITING and "no route" in command.reason  # not final (issue 17)
    requests = planner.route_requests
    for i in range(1, 210):  # 2.1 s at rest: one more search (WAIT_RETRY_S = 2 s)
        command = step(planner, 0.01 * i, Q0, np.zeros(8))
    assert command.state is State.WAITING and planner.route_requests == requests + 1
    assert np.allclose(command.q_ref, Q0) and not np.any(command.q_dot_ref)


def test_divergence_restarts_the_plan_from_the_measured_state(law):
    planner = planner_of(law)
    planner.reset(Q0)
    planner.set_goal((1.5, 1.0, 0.8), 0.0)
    follow(planner, Q0, 20)
    pushed = planner.reference[0].copy()
    pushed[6] += 0.2  # the arm is 20 cm off the plan
    step(planner, 0.2, pushed, np.zeros(8))
    assert planner.divergences == 1
    assert "measured state left the plan" in planner.events[-1][1]
    # the plan now starts where the robot is (one period on)
    assert abs(planner.reference[0][6] - pushed[6]) < 0.01


def test_a_robot_that_keeps_leaving_its_plan_is_held_in_fault_not_chased(law):
    """A robot that runs away (here: the measured platform drifts off at 1 m/s whatever the plan
    does): each divergence re-plans from the measured state, and the 11th within 2 s is a `fault`
    whose reason quotes the measured errors; the hold that follows brakes where the robot is."""
    planner = planner_of(law)
    planner.reset(Q0)
    planner.set_goal((1.5, 1.0, 0.8), 0.0)
    follow(planner, Q0, 5)
    q_dot = np.zeros(8)
    q_dot[0] = 1.0
    command = None
    for i in range(200):
        t = 0.05 + i * planner.period_s
        q = planner.reference[0].copy()
        q[0] += 0.06  # always 6 cm off the (re-started) plan
        command = step(planner, t, q, q_dot)
        if command.state is not State.MOVING:
            break
    assert command.state is State.FAULT, command.state
    assert planner.divergences == 11 and "left it 11 times in 2 s" in command.reason
    assert "base 0.060 m" in command.reason
    held = step(planner, t + 0.01, q, q_dot)
    assert held.state is State.FAULT and np.allclose(held.q_dot_ref, 0) and np.all(np.isfinite(held.u))
    np.testing.assert_allclose(held.q_ref, q)  # it stops where the robot is
    assert np.all(held.u >= law.model.u_min) and np.all(held.u <= law.model.u_max)


def test_replans_spread_out_in_time_go_on_moving(law):
    """One divergence now and then (a push, a restarted plant) is re-planned each time."""
    planner = planner_of(law)
    planner.reset(Q0)
    planner.set_goal((1.5, 1.0, 0.8), 0.0)
    for k in range(5):
        t = 3.0 * k
        q = planner.reference[0].copy()
        q[0] += 0.06
        command = step(planner, t, q, np.zeros(8))
        assert command.state is State.MOVING, command.reason
    assert planner.divergences == 5


def test_a_robot_settled_off_the_goal_is_planned_from_where_it_is_and_reached(law):
    """The plan reaches the goal but the measured platform sits 1.5 cm aside (a drift the wheel
    feedback cannot remove): after a stall window the plan restarts from the measured state and the
    goal is reached as measured (before: `moving` until the time limit)."""
    planner = planner_of(law, time_limit_s=60.0)
    planner.reset(Q0)
    planner.set_goal((1.5, 1.0, 0.8), 0.0)
    command, q, q_dot = follow(planner, Q0, 6000)
    assert command.state is State.REACHED  # perfect tracking first
    planner.reset(Q0)
    planner.set_goal((1.5, 1.0, 0.8), 0.0)
    offset, drifted = np.zeros(8), False
    for i in range(6000):
        t = i * planner.period_s
        q, q_dot = planner.reference
        events = len(planner.events)
        command = step(planner, t, q + offset, q_dot)  # the robot: the plan, and the drift
        if len(planner.events) > events and "measured end-effector" in planner.events[-1][1]:
            offset[:] = 0.0  # the plan now starts where the robot is
        if command.planned_error_norm < 1e-3 and not drifted:
            offset[0], drifted = 0.015, True  # the platform drifted aside once at the goal
        if command.state is not State.MOVING:
            break
    assert command.state is State.REACHED, (command.state, command.reason, command.error_norm)
    assert any(
        "measured end-effector" in e and "planning from the measured state" in e for _, e in planner.events
    )


def test_time_limit_ends_stuck_quoting_the_measured_error(law):
    planner = planner_of(law, time_limit_s=0.2, stop=StopCriterion())
    planner.reset(Q0)
    planner.set_goal((1.5, 1.0, 0.8), 0.0)
    command, _, _ = follow(planner, Q0, 100)
    assert command.state is State.STUCK and "measured end-effector error" in command.reason


def test_non_finite_measurement_is_a_fault_with_finite_commands(law):
    planner = planner_of(law)
    planner.reset(Q0)
    planner.set_goal((1.5, 1.0, 0.8), 0.0)
    bad = Q0.copy()
    bad[0] = np.nan
    command = step(planner, 0.0, bad, np.zeros(8))
    assert command.state is State.FAULT and np.all(np.isfinite(command.u))


def test_a_route_from_the_worker_process_is_handed_over_without_a_jump(law):
    """While the search runs the law holds the robot at rest; the route starts where the
    end-effector is, at rest: the planned controls change smoothly at the hand-over (the
    accelerations ramp at the route's jerk bound; in wheel angles that is ~0.8 rad/s^2 per period)."""
    from mobmanip_planner.core.planning.route_worker import ProcessRouteWorker

    scene = load_scenario()
    planner = planner_of(law, route_worker=ProcessRouteWorker)
    try:
        planner.set_obstacles(obstacles(scene.obstacles))
        planner.reset(Q0)
        planner.set_goal(scene.goal, 0.0)
        q, q_dot = Q0, np.zeros(8)
        accelerations, following = [], []
        import time

        deadline = time.perf_counter() + 60.0
        while time.perf_counter() < deadline:
            command = step(planner, len(accelerations) * 0.01, q, q_dot)
            q, q_dot = planner.reference
            accelerations.append(command.u_planned / (law.model.u_max - law.model.u_min))
            following.append(command.following_route)
            if len(following) > 50 and following[-50]:
                break
            time.sleep(0.002)
        assert any(following), "no route arrived"
        first = following.index(True)
        assert first > 0  # the step did not wait for the search
        jumps = np.abs(np.diff(np.array(accelerations), axis=0)).max(axis=1)
        assert jumps[first - 1 : first + 5].max() < 0.05  # share of each control's range per period
    finally:
        planner.close()
