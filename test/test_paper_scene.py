"""End to end on the paper's scene (Sec. 4): the few slow tests that prove what unit tests
cannot — the whole loop (route, law, avoidance, scaling, plant) completes the task within the
paper's time, collision-free against the platform's box, with smooth controls planned within
their limits. Judged from the true plant state and the recorded controls, not the planner's word."""

import numpy as np
import pytest

from mobmanip_planner.core.io.scenario import load_scenario
from mobmanip_planner.core.io.summary import control_smoothness
from mobmanip_planner.core.planning.route_search import Disc, Footprint, box_clearance
from mobmanip_planner.core.runner import RunObserver, run_case

PAPER_T_S = {"sim2": 34.82, "online_scaling": 25.0}  # paper's sim 2; the target for online scaling


class Trace(RunObserver):
    def __init__(self):
        super().__init__(on_step=self.step)
        self.u, self.u_requested, self.q = [], [], []

    def step(self, command, q, q_dot):
        self.u.append(command.u.copy())
        self.u_requested.append(command.u_requested.copy())
        self.q.append(np.array(q))


@pytest.fixture(scope="module")
def scene():
    return load_scenario()


@pytest.fixture(scope="module")
def runs(scene):
    out = {}
    for name in PAPER_T_S:
        trace = Trace()
        out[name] = (run_case(scene, scene.case(name), observer=trace), trace)
    return out


@pytest.mark.parametrize("name", list(PAPER_T_S))
def test_paper_task_is_completed_in_the_papers_time_collision_free_within_all_limits(scene, runs, law, name):
    summary, trace = runs[name]
    model = law.model
    assert summary.reached, summary.reason
    assert summary.final_time <= PAPER_T_S[name]
    assert summary.final_error <= 5e-3
    assert summary.min_clearance > 0 and not summary.collided_obstacles
    assert summary.max_joint_limit_violation <= 1e-6
    assert summary.manipulability_final >= 0.95 * model.manipulability_max()
    assert summary.max_constraint_residual <= 1e-6
    # the plan keeps the limits: the clip never engaged (commands equal requests) and the
    # planned controls stay inside
    u, requested = np.array(trace.u), np.array(trace.u_requested)
    np.testing.assert_array_equal(u, requested)
    assert np.all(requested <= model.u_max) and np.all(requested >= model.u_min)
    assert summary.max_planned_control_ratio <= 1.0


@pytest.mark.parametrize("name", list(PAPER_T_S))
def test_controls_are_smooth(runs, law, name):
    """No control jumps by more than 5 % of its range in one period; after a 0.5 s moving
    average is removed, the RMS left is at most 1 % of the range."""
    _, trace = runs[name]
    jump, ripple = control_smoothness(np.array(trace.u), law.model.u_min, law.model.u_max, 0.01)
    assert jump <= 0.05 and ripple <= 0.01


@pytest.mark.parametrize("name", list(PAPER_T_S))
def test_the_platforms_box_never_touches_a_floor_obstacle(scene, runs, law, name):
    """Independent of the collision points: the exact box of the measured platform pose
    against the floor footprint of every obstacle low enough to touch it."""
    _, trace = runs[name]
    footprint = Footprint.of(law.model)
    discs = tuple(
        Disc(*o.floor_footprint(footprint.platform_top_m))
        for o in scene.obstacles
        if o.floor_footprint(footprint.platform_top_m) is not None
    )
    radii = np.array([d.radius_m for d in discs])
    lowest = min(box_clearance(footprint, (q[0], q[1], q[2]), discs, radii) for q in trace.q)
    assert lowest > 0.0


def test_without_avoidance_the_robot_collides(scene):
    summary = run_case(scene, scene.case("sim1_no_avoidance"), kinematic=True)
    assert len(summary.collided_obstacles) >= 2
    assert summary.min_clearance < 0
