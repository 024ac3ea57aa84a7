"""A world that changes while the robot moves (issue 17): only real obstacle changes re-plan,
``waiting`` while no way is free, and scenario ``events`` played by the offline runner."""

import numpy as np
from event_scene import GOAL, Q0, WALL, cyl, scenario

from mobmanip_planner.core.assemble import dynamics_of, obstacle_set
from mobmanip_planner.core.io.scenario import ObstacleSpec
from mobmanip_planner.core.law.planning_law import Gains
from mobmanip_planner.core.planning.command import FINAL_STATES, STATE_LEVEL, State
from mobmanip_planner.core.planning.planner import Planner
from mobmanip_planner.core.planning.settings import PlannerSettings
from mobmanip_planner.core.planning.step_io import ObstacleUpdate, StepInput
from mobmanip_planner.core.runner import RunObserver, run_case


def update(specs, zone=0.5, keys=None):
    specs = tuple(specs)
    the_set = obstacle_set(specs, zone, 0.005, 3000.0) if specs else None
    return ObstacleUpdate(specs, the_set, zone, keys=keys)


def moving_planner(law, specs):
    planner = Planner(law, Gains.uniform(law.model, 2.2, 1.1, 1.0), dynamics_of(law), PlannerSettings())
    planner.set_obstacles(update(specs))
    planner.reset(Q0)
    assert planner.set_goal(GOAL, 0.0) is State.MOVING
    q, q_dot = Q0, np.zeros(8)
    for i in range(50):  # perfect tracking for 0.5 s
        planner.step(StepInput.of(i * planner.period_s, q, q_dot))
        q, q_dot = planner.reference
    return planner, q, q_dot


def test_re_sorting_or_jitter_is_no_change_and_re_plans_nothing(law):
    specs = [cyl(1.0, -1.5), cyl(2.0, 2.0), cyl(-1.0, 1.0, id="far"), cyl(4.5, -2.0)]
    planner, q, q_dot = moving_planner(law, specs)
    requests, events = planner.route_requests, len(planner.events)
    t = 0.5
    for k in range(60):  # 60 republished sets: re-sorted, ids dropped, jitter under the tolerance
        order = np.random.default_rng(k).permutation(len(specs))
        jitter = 0.005 * np.sin(k)
        shuffled = [
            ObstacleSpec(
                s.type, (s.center[0] + jitter, s.center[1], s.center[2]), s.radius, s.height, id=s.id
            )
            for s in (specs[i] for i in order)
        ]
        out = planner.step(StepInput.of(t, q, q_dot, obstacles=update(shuffled)))
        q, q_dot, t = *planner.reference, t + planner.period_s
        assert out.state is State.MOVING
    assert planner.route_requests == requests
    assert len(planner.events) == events


def test_a_change_off_the_plan_keeps_it_and_one_on_the_way_re_plans(law):
    planner, q, q_dot = moving_planner(law, [cyl(-2.0, -2.0, id="a")])
    requests = planner.route_requests
    planner.step(StepInput.of(0.5, q, q_dot, obstacles=update([cyl(-2.0, -2.0, id="a"), cyl(0.0, -4.0)])))
    assert planner.route_requests == requests  # far behind: the plan is kept
    q, q_dot = planner.reference
    ahead = cyl(2.2, 0.3, id="person")
    planner.step(StepInput.of(0.51, q, q_dot, obstacles=update([cyl(-2.0, -2.0, id="a"), ahead])))
    assert planner.route_requests == requests + 1
    assert any("obstacles changed on the way (1 added" in e for _, e in planner.events)


# --- waiting (item 2) ----------------------------------------------------------------------
def test_waiting_is_a_warning_and_not_final():
    assert STATE_LEVEL[State.WAITING] == 1 and State.WAITING not in FINAL_STATES
    assert str(State.WAITING) == "waiting"


def run(sc, observer=None):
    return run_case(sc, sc.case("lim"), observer)


def test_a_blocked_goal_waits_and_is_reached_once_the_way_is_free():
    states = []
    observer = RunObserver(on_step=lambda c, q, q_dot: states.append((c.t_s, c.state, q.copy())))
    summary = run(scenario([WALL], [{"t": 3.0, "remove": "wall"}]), observer)
    assert summary.reached, summary.reason
    before = [(t, s, q) for t, s, q in states if t < 2.99]
    assert all(s is State.WAITING for _, s, _ in before)
    assert max(np.linalg.norm(q[:2] - Q0[:2]) for _, _, q in before) < 0.01  # held at rest
    assert any("a way is free again" in e for _, e in summary.events)


def test_a_goal_that_stays_blocked_ends_at_the_time_limit_as_waiting():
    sc = scenario([WALL])
    from dataclasses import replace

    summary = run_case(sc, replace(sc.case("lim"), time_limit_s=5.0))
    assert not summary.reached and summary.state == "waiting"
    assert "time limit of 5 s reached while waiting: no route" in summary.reason
    assert 4.9 <= summary.final_time <= 5.1


# --- the offline runs of issue 17 (heading +x, goal 5 m ahead; undisturbed T = 13.7 s) -------------
FAR = (5.0, 0.3, 1.0)


def run_events(events):
    sc = scenario((), events, goal=FAR)
    controls = []
    observer = RunObserver(on_step=lambda c, q, q_dot: controls.append((str(c.state), c.u.copy())))
    return sc, run(sc, observer), controls


def test_an_obstacle_added_ahead_at_3_s_is_avoided_and_the_goal_reached():
    person = {"type": "cylinder", "center": [4.3, -0.35, 0.9], "radius": 0.25, "height": 1.8, "id": "person"}
    sc, summary, _ = run_events([{"t": 3.0, "add": person}])
    assert summary.reached, summary.reason
    assert summary.min_clearance > 0.05  # the only obstacle: to it
    assert any(abs(t - 3.0) < 0.02 and "obstacles changed on the way" in e for t, e in summary.events)
    assert summary.final_time < 2 * 13.7


def test_a_way_blocked_for_5_s_waits_then_the_goal_is_reached_without_sending_it_again():
    wall = {"type": "box", "center": [4.6, 0.0, 1.0], "size": [0.2, 30.0, 2.0], "id": "wall"}
    sc, summary, controls = run_events([{"t": 3.0, "add": wall}, {"t": 8.0, "remove": "wall"}])
    assert summary.reached, summary.reason
    assert summary.min_clearance > 0.05
    states = [s for s, _ in controls]
    assert "waiting" in states and states.index("waiting") >= 299  # from t = 3 s
    assert summary.final_time < 2 * 13.7 + 5.0
    # braking into waiting along the plan, within the limits (item 1): no full-range jumps
    assert summary.max_control_jump < 0.15 and summary.max_planned_control_ratio <= 1.0 + 1e-9
