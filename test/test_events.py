"""A world that changes while the robot moves (issue 17): only real obstacle changes re-plan,
``waiting`` while no way is free, and scenario ``events`` played by the offline runner."""

import numpy as np
import pytest

from mobmanip_planner.core.assemble import dynamics_of, obstacle_set
from mobmanip_planner.core.io.scenario import ObstacleSpec, parse_scenario
from mobmanip_planner.core.io.scenario_error import ScenarioError
from mobmanip_planner.core.law.planning_law import Gains
from mobmanip_planner.core.planning.command import FINAL_STATES, STATE_LEVEL, State
from mobmanip_planner.core.planning.planner import Planner
from mobmanip_planner.core.planning.settings import PlannerSettings
from mobmanip_planner.core.planning.step_io import ObstacleUpdate, StepInput
from mobmanip_planner.core.planning.world_change import WorldChange, keys_of, swept_path
from mobmanip_planner.core.runner import RunObserver, run_case
from mobmanip_planner.core.world_events import WorldPlayer

Q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.3])  # heading +x
GOAL = (3.5, 0.5, 1.0)
CASES = {"lim": {"lambda_v": 2.2, "lambda_l": 1.1, "lambda_ll": 1.0, "control_limits": True}}
WALL = {"type": "box", "center": [1.5, 0.0, 1.0], "size": [0.2, 30.0, 2.0], "id": "wall"}


def scenario(obstacles=(), events=(), goal=GOAL):
    return parse_scenario(
        {
            "start_q": Q0.tolist(),
            "goal": list(goal),
            "obstacles": list(obstacles),
            "events": list(events),
            "safety_zone": 0.5,
            "cases": CASES,
        }
    )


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


def cyl(x, y, r=0.2, h=1.8, id=""):
    return ObstacleSpec("cylinder", (x, y, h / 2), radius=r, height=h, id=id)


# --- only real changes count (item 4) -------------------------------------------------------
def test_keys_are_ids_then_caller_keys_then_geometry():
    a, b = cyl(5.0, 3.0, id="a"), cyl(6.0, 3.0)
    assert keys_of([a, b])[0] == "a" and keys_of([b, a])[1] == "a"
    assert keys_of([b])[0] == keys_of([b])[0] and keys_of([b]) != keys_of([cyl(6.5, 3.0)])
    assert keys_of([a, b], keys=[("ns", 1), ("ns", 2)]) == [("ns", 1), ("ns", 2)]


def test_re_sorting_or_jitter_is_no_change_and_re_plans_nothing(law):
    specs = [cyl(1.0, -1.5), cyl(2.0, 2.0), cyl(-1.0, 1.0, id="far"), cyl(4.5, -2.0)]
    planner, q, q_dot = moving_planner(law, specs)
    requests, events = planner.route_requests, len(planner.events)
    t = 0.5
    for k in range(60):  # 60 republished sets: re-sorted, ids dropped, jitter under the tolerance
        order = np.random.default_rng(k).permutation(len(specs))
        jitter = 0.005 * np.sin(k)
        shuffled = [
            ObstacleSpec(s.type, (s.center[0] + jitter, s.center[1], s.center[2]), s.radius, s.height, id=s.id)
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


def test_swept_path_of_the_direct_motion_runs_to_the_goal():
    swept = swept_path(Q0, (0.2, 0.0, 0.8), GOAL)
    assert np.allclose(swept.end_effector[-1], GOAL) and np.allclose(swept.platform_xy[0], (0, 0))
    change = WorldChange()
    change.update([], 0.0)
    from mobmanip_planner.core.planning.route_search import Footprint

    footprint = Footprint((-0.18, 0.38), (-0.2, 0.2), 0.3, 0.5)
    on = change.update([cyl(1.7, 0.2)], 0.1)
    assert change.touches(on, swept, 0.5, footprint)
    change.update([], 0.2)
    off = change.update([cyl(1.7, 4.0)], 0.3)
    assert not change.touches(off, swept, 0.5, footprint)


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


# --- scenario events (item 3) --------------------------------------------------------------
def test_events_are_read_in_time_order():
    sc = scenario(
        [{"type": "sphere", "center": [5.0, 3.0, 1.0], "radius": 0.2, "id": "a"}],
        [
            {"t": 4.0, "remove": "p"},
            {"t": 1.0, "move": "a", "velocity": [0.5, 0.0, 0.0]},
            {"t": 2.0, "add": {"type": "cylinder", "center": [2, 1, 0.9], "radius": 0.25, "height": 1.8, "id": "p"}},
        ],
    )  # fmt: skip
    assert [(e.t_s, e.kind, e.id) for e in sc.events] == [(1.0, "move", "a"), (2.0, "add", "p"), (4.0, "remove", "p")]
    assert sc.events[0].velocity == (0.5, 0.0, 0.0) and sc.events[1].obstacle.radius == 0.25


@pytest.mark.parametrize(
    "events, words",
    [
        ([{"t": 1.0, "remove": "ghost"}], "events[0] (remove at t = 1 s): unknown obstacle id 'ghost'"),
        ([{"t": 1.0, "add": {"type": "sphere", "center": [1, 1, 1], "radius": 0.2}}], "needs an 'id'"),
        ([{"t": 1.0, "add": {"type": "sphere", "center": [1, 1, 1], "radius": 0.2, "id": "wall"}}], "already"),
        ([{"t": 1.0, "move": "wall"}], "events[0]: missing key(s) velocity for a move event"),
        ([{"t": 1.0, "remove": "wall", "velocity": [0, 0, 0]}], "unknown key(s) velocity"),
        ([{"t": -1.0, "remove": "wall"}], "events[0].t must be a time"),
        ([{"t": 1.0}], "exactly one of add, remove, move"),
        ([{"t": 2.0, "remove": "wall"}, {"t": 3.0, "move": "wall", "velocity": [1, 0, 0]}], "events[1] (move"),
        ([{"t": 1.0, "move": "wall", "velocity": [100, 0, 0]}], "exceeds"),
        ({"t": 1.0}, "events must be a list"),
    ],
)
def test_bad_events_are_clear_errors_naming_the_event(events, words):
    with pytest.raises(ScenarioError) as info:
        scenario([WALL], events) if isinstance(events, list) else parse_scenario(
            {"goal": list(GOAL), "obstacles": [WALL], "events": events}
        )
    assert words in str(info.value)


def test_the_player_moves_obstacles_and_tells_the_planner_at_10_hz(law):
    sphere = {"type": "sphere", "center": [5.0, 3.0, 1.0], "radius": 0.2, "id": "s"}
    sc = scenario([sphere], [{"t": 0.5, "move": "s", "velocity": [0.5, 0.0, 0.0]}, {"t": 1.5, "remove": "s"}])
    world = WorldPlayer(sc, 3000.0)
    sent = []
    for i in range(200):
        t = 0.01 * i
        world.advance(t)
        if (u := world.update_for_planner(t)) is not None:
            sent.append((t, [s.center for s in u.specs], u.keys))
    assert sent[0][0] == pytest.approx(0.5) and sent[0][1] == [(5.0, 3.0, 1.0)]
    moving = [s for s in sent if 0.5 < s[0] < 1.5]
    assert 9 <= len(moving) <= 10 and all(k == ("s",) for _, _, k in moving)
    assert moving[-1][1][0][0] == pytest.approx(5.0 + 0.5 * (moving[-1][0] - 0.5), abs=1e-9)
    assert sent[-1][0] == pytest.approx(1.5) and sent[-1][1] == []
    clearance = world.clearance_per_obstacle(law, Q0)
    assert clearance.tolist() == [np.inf]  # removed: not measured
