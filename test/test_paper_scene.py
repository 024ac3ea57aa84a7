"""End to end on the paper's scene (Sec. 4): the few slow tests that prove what unit tests
cannot — the whole loop (law, avoidance, global layer, scaling, plant) completes the task."""
import numpy as np
import pytest

from mobmanip_planner.core.runner import RunObserver, run_case
from mobmanip_planner.core.io.scenario import load_scenario


class Controls(RunObserver):
    def __init__(self):
        super().__init__(on_step=self.step)
        self.u = []

    def step(self, command, q, q_dot):
        self.u.append(command.u.copy())


@pytest.fixture(scope="module")
def scene():
    return load_scenario()


@pytest.fixture(scope="module")
def runs(scene):
    out = {}
    for name in ("sim2", "online_scaling"):
        trace = Controls()
        out[name] = (run_case(scene, scene.case(name), observer=trace), np.array(trace.u))
    return out


@pytest.mark.parametrize("name", ["sim2", "online_scaling"])
def test_paper_task_is_completed_collision_free_within_all_limits(scene, runs, law, name):
    summary, u = runs[name]
    assert summary.reached, summary.reason
    assert summary.final_error <= 5e-3
    assert summary.min_clearance > 0 and not summary.collided_obstacles
    assert summary.max_joint_limit_violation <= 1e-6
    assert summary.manipulability_final >= 0.95 * law.model.manipulability_max()
    assert summary.max_constraint_residual <= 1e-6
    assert np.all(u <= law.model.u_max + 1e-9) and np.all(u >= law.model.u_min - 1e-9)


def test_online_scaling_reaches_the_goal_sooner_than_constant_gains(runs):
    assert runs["online_scaling"][0].final_time <= 0.85 * runs["sim2"][0].final_time


def test_without_avoidance_the_robot_collides(scene):
    summary = run_case(scene, scene.case("sim1_no_avoidance"), kinematic=True)
    assert len(summary.collided_obstacles) >= 2
    assert summary.min_clearance < 0
