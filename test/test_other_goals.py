"""Other goals in the paper's scene and random scenes (sim-2 gains and limits) (issue: collision avoidance and local
minima): the share reached collision-free is reported, and a run that does not reach its goal
ends as `stuck` (or `fault`) with a reason — no run claims success wrongly."""
from dataclasses import replace

import numpy as np
import pytest

from mobmanip_planner.core.runner import run_case
from mobmanip_planner.core.io.scenario import ObstacleSpec, Scenario, load_scenario

GOALS = [(3.0, 1.0, 0.8), (3.5, -0.5, 1.2), (1.5, 2.5, 0.9)]


def random_scene(base: Scenario, rng) -> Scenario:
    goal = np.array([rng.uniform(2.5, 3.5), rng.uniform(-0.5, 2.5), rng.uniform(0.7, 1.1)])
    obstacles = []
    while len(obstacles) < 5:
        c = np.array([rng.uniform(0.4, 3.2), rng.uniform(-0.6, 2.6)])
        if np.hypot(*c) < 1.0 or np.hypot(*(c - goal[:2])) < 0.9:
            continue                                   # keep the start and the goal free
        if any(np.hypot(*(c - o.center[:2])) < 0.6 for o in obstacles):
            continue
        if len(obstacles) < 4:
            obstacles.append(ObstacleSpec("cylinder", (c[0], c[1], 0.1), 0.25, 0.2))
        else:
            obstacles.append(ObstacleSpec("sphere", (c[0], c[1], rng.uniform(0.6, 0.9)), 0.25))
    return replace(base, goal=tuple(goal), obstacles=tuple(obstacles), source="random scene")


def outcome(scene, case):
    summary = run_case(scene, case, kinematic=True)
    collision_free = summary.min_clearance > 0
    if summary.reached:
        assert summary.final_error <= 5e-3, "a run claims success with a large error"
    else:
        assert summary.state in ("stuck", "fault") and summary.reason, "a failed run without a reason"
    return summary.reached and collision_free, summary


def test_other_goals_and_random_scenes_are_reached_or_reported_stuck(capsys):
    base = load_scenario()
    case = replace(base.case("sim2"), time_limit_s=90.0)
    rng = np.random.default_rng(7)
    scenes = [base.with_goal(g) for g in GOALS] + [random_scene(base, rng) for _ in range(3)]
    results = [outcome(scene, case) for scene in scenes]
    share = np.mean([ok for ok, _ in results])
    with capsys.disabled():
        for scene, (ok, s) in zip(scenes, results):
            print(f"\n  goal {np.round(scene.goal, 2)}: {s.state}, T {s.final_time:.1f} s, "
                  f"min clearance {s.min_clearance:+.3f} m {s.reason}")
        print(f"  reached collision-free: {share:.0%} of {len(scenes)}")
    assert share >= 0.5       # measured: 4 of 6 (see the README)
