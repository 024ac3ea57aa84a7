"""Other goals in the paper's scene, with the sim-1 and the sim-2 gains and the plant (issue "A
planner that finishes"): every one is reached collision-free, judged from the true state."""

import pytest

from mobmanip_planner.core.io.scenario import load_scenario
from mobmanip_planner.core.runner import run_case

GOALS = [(3.0, 1.0, 0.8), (3.5, -0.5, 1.2), (1.5, 2.5, 0.9)]


@pytest.mark.parametrize("goal", GOALS)
@pytest.mark.parametrize("case", ["sim1", "sim2"])
def test_other_goals_of_the_paper_scene_are_reached(goal, case):
    scene = load_scenario().with_goal(goal)
    summary = run_case(scene, scene.case(case))
    assert summary.reached, summary.reason
    assert summary.final_error <= 5e-3
    assert summary.min_clearance > 0 and summary.max_joint_limit_violation <= 1e-6
