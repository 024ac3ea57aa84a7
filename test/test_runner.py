"""core/runner.py: the offline loop planner -> hold -> plant -> measurement, and its verdicts."""

import json
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import GOAL, Q0
from test_paper_robot import paper_f

from mobmanip_planner.core import runner
from mobmanip_planner.core.io.scenario import ObstacleSpec, load_scenario
from mobmanip_planner.core.planning.command import State
from mobmanip_planner.core.runner import (
    JOINT_LIMIT_TOLERANCE,
    REACHED_TOLERANCE_M,
    KinematicPlant,
    RunObserver,
    _judge_reached,
    run_case,
)
from mobmanip_planner.core.sim.plant import PlantDiverged, PlantFault, PlantInputFault


@pytest.fixture(scope="module")
def free_space(config_dir):
    return load_scenario(config_dir / "free_space_scenario.yaml")


@pytest.fixture(scope="module")
def quick(free_space):
    """Sim-1 gains at 20 Hz: the same motion in a fifth of the steps."""
    return replace(free_space.case("sim1"), control_rate_hz=20.0)


class Trace(RunObserver):
    def __init__(self):
        super().__init__(on_start=self.start, on_step=self.step, on_end=self.end)
        self.started, self.commands, self.q, self.ended = [], [], [], []

    def start(self, scenario, case, planner):
        self.started.append((scenario, case, planner))

    def step(self, command, q, q_dot):
        self.commands.append(command)
        self.q.append(q.copy())

    def end(self, summary):
        self.ended.append(summary)


@pytest.fixture(scope="module")
def kinematic_run(free_space):
    trace = Trace()
    summary = run_case(free_space, free_space.case("sim1"), observer=trace, kinematic=True)
    return summary, trace


def test_kinematic_free_space_run_reaches_the_goal(kinematic_run, free_space):
    summary, trace = kinematic_run
    assert summary.reached and summary.state == "reached" and summary.reason == ""
    # the final error is that of the last state, by the paper's f(q)
    assert summary.final_error == pytest.approx(np.linalg.norm(paper_f(trace.q[-1]) - GOAL), abs=1e-12)
    assert summary.final_error <= 1e-3
    assert (
        summary.case == "sim1" and summary.scenario == free_space.source and summary.goal == [3.5, 2.0, 1.0]
    )
    assert summary.max_constraint_residual <= 1e-6 and summary.min_clearance == np.inf
    assert summary.manipulability_final >= 0.98 * summary.manipulability_max_possible


def test_the_observer_sees_every_step_and_the_summary(kinematic_run):
    summary, trace = kinematic_run
    assert len(trace.started) == 1 and trace.ended == [summary]
    assert len(trace.commands) == summary.steps
    t = np.array([c.t_s for c in trace.commands])
    np.testing.assert_allclose(np.diff(t), 0.01, atol=1e-12)
    assert t[0] == 0.0 and summary.final_time == pytest.approx(t[-1])
    assert trace.commands[-1].state == State.REACHED
    # kinematic: the measured state is the planned one
    np.testing.assert_allclose(trace.q[0], Q0)
    planned_next = [c.q_ref for c in trace.commands[1:]]
    np.testing.assert_allclose(np.array(trace.q[1:]), np.array(planned_next), atol=1e-12)


def test_kinematic_plant_follows_the_plan_exactly(law, free_space):
    from mobmanip_planner.core.assemble import build_planner

    planner = build_planner(free_space, free_space.case("sim1"), law)
    planner.reset(Q0)
    planner.set_goal(GOAL, 0.0)
    plant = KinematicPlant(planner, Q0)
    for i in range(3):
        q, q_dot = plant.measure()
        planner.step(0.01 * i, q, q_dot)
        plant.step(np.zeros(5), 0.01)
        np.testing.assert_array_equal(plant.state.q, planner.reference[0])
        np.testing.assert_array_equal(plant.measure()[1], planner.reference[1])
    assert plant.measure()[0] is not plant.q  # a copy, not the plant's own array
    planner.close()


def test_clearances_are_refereed_even_when_the_planner_ignores_the_obstacles(free_space, quick, law):
    """A sphere on the end-effector's straight way, avoidance off: the run goes through it, and
    the summary's clearance is min over the run of |P_l - centre| - radius: the distance to the
    obstacle's surface (contract), not the law's clearance (20), which subtracts delta too."""
    centre = (paper_f(Q0) + GOAL) / 2
    scene = replace(free_space, obstacles=(ObstacleSpec("sphere", tuple(centre), 0.1),))
    case = replace(quick, collision_avoidance=False, global_layer=False)
    trace = Trace()
    summary = run_case(scene, case, observer=trace, kinematic=True)
    distance = min(
        float(np.min(np.linalg.norm(law.points_and_jacobians(q)[0] - centre, axis=1))) for q in trace.q
    )
    assert summary.min_clearance == pytest.approx(distance - 0.1, abs=1e-9)
    assert summary.min_clearance < -0.05 and summary.collided_obstacles == [0]


class OffsetPlant(KinematicPlant):
    """Measures the plan exactly, but its true state is ``offset`` away (a biased sensor)."""

    def __init__(self, planner, offset):
        super().__init__(planner, np.zeros(8))
        self.offset = np.asarray(offset, dtype=float)

    def reset(self, q0):
        self.q, self.q_dot = np.array(q0, dtype=float), np.zeros(8)

    @property
    def state(self):
        return SimpleNamespace(q=self.q + self.offset, q_dot=self.q_dot)


@pytest.fixture
def with_plant(monkeypatch):
    """run_case(kinematic=False) with the plant made by ``make(planner)``."""

    def install(make):
        built, original = {}, runner.build_planner

        def build_planner(*args, **kwargs):
            built["planner"] = original(*args, **kwargs)
            return built["planner"]

        monkeypatch.setattr(runner, "build_planner", build_planner)
        monkeypatch.setattr(runner, "build_plant", lambda case, law: make(built["planner"]))

    return install


@pytest.mark.parametrize(
    "offset, state, words",
    [
        (
            [0.05, 0, 0, 0, 0, 0, 0, 0],
            "stuck",
            "the planner reached its plan but the measured end-effector is",
        ),
        ([0.005, 0, 0, 0, 0, 0, 0, 0], "reached", ""),
        (
            [0, 0, 0, 0, 0, 0, -0.001, 0],
            "stuck",
            "joint-limit excess of 0.0010",
        ),  # q2 starts on its limit 0.5
    ],
)
def test_reached_is_judged_on_the_true_end_state(free_space, quick, with_plant, offset, state, words):
    with_plant(lambda planner: OffsetPlant(planner, offset))
    summary = run_case(free_space, quick)
    assert summary.state == state and summary.reached == (state == "reached")
    assert words in summary.reason
    # offsets in x (platform) and q2 (arm height) move the end-effector as much (plus the plan's own error,
    # < 1 mm)
    assert summary.final_error == pytest.approx(np.hypot(offset[0], offset[6]), abs=1e-3)
    if "end-effector" in words:
        assert f"{summary.final_error:.4f} m from the goal" in summary.reason


class FailingPlant(KinematicPlant):
    def __init__(self, planner, error, after):
        super().__init__(planner, np.zeros(8))
        self.error, self.after, self.steps = error, after, 0

    def reset(self, q0):
        self.q, self.q_dot = np.array(q0, dtype=float), np.zeros(8)

    def step(self, u, duration_s):
        self.steps += 1
        if self.steps > self.after:
            raise self.error
        super().step(u, duration_s)


@pytest.mark.parametrize(
    "error",
    [
        PlantDiverged("plant diverged: speed of base_x 1e+04 beyond 1000"),
        PlantInputFault("u must be 5 finite values"),
        PlantFault("end stop broken"),
    ],
)
def test_a_plant_fault_mid_run_ends_the_run_in_fault_with_the_reason(free_space, with_plant, error):
    with_plant(lambda planner: FailingPlant(planner, error, after=4))
    summary = run_case(free_space, free_space.case("sim1"))
    assert summary.state == "fault" and not summary.reached
    assert summary.reason == f"the plant failed at t = 0.04 s: {error}"
    assert summary.steps == 5 and summary.final_time == pytest.approx(0.04)
    assert summary.to_json_dict()["state"] == "fault"


def test_a_diverging_real_plant_ends_in_fault(free_space, with_plant):
    """The simulated plant's own check: a speed beyond max_speed raises PlantDiverged (a
    FloatingPointError), which the runner reports as ``fault``."""
    from mobmanip_planner.core.assemble import build_plant

    def make(planner):
        plant = build_plant(free_space.case("sim1"))
        plant.max_speed = 1e-3  # any motion at all is "too fast"
        return plant

    with_plant(make)
    summary = run_case(free_space, free_space.case("sim1"))
    assert (
        summary.state == "fault" and "plant diverged" in summary.reason and "beyond 0.001" in summary.reason
    )
    assert issubclass(PlantDiverged, FloatingPointError)


def test_an_error_that_is_no_plant_fault_is_not_masked(free_space, with_plant):
    with_plant(lambda planner: FailingPlant(planner, FloatingPointError("a bug"), after=2))
    with pytest.raises(FloatingPointError, match="a bug"):
        run_case(free_space, free_space.case("sim1"))


def test_an_impossible_task_is_rejected_before_any_motion(free_space, with_plant):
    def no_plant(planner):
        raise AssertionError("no plant may be built for a rejected task")

    with_plant(no_plant)
    summary = run_case(free_space.with_goal([3.5, 2.0, 5.0]), free_space.case("sim1"))
    assert summary.state == "rejected" and not summary.reached and summary.steps == 0
    assert "above the arm's reach" in summary.reason
    assert summary.final_error == pytest.approx(np.linalg.norm(paper_f(Q0) - [3.5, 2.0, 5.0]))
    json.dumps(summary.to_json_dict(), allow_nan=False)


def test_without_start_q_the_run_starts_from_the_home_configuration(free_space, with_plant, robot):
    started = []

    class Recorder(FailingPlant):
        def reset(self, q0):
            started.append(np.array(q0))
            super().reset(q0)

    with_plant(lambda planner: Recorder(planner, PlantFault("stop"), after=0))
    summary = run_case(replace(free_space, start_q=None), free_space.case("sim1"))
    assert summary.state == "fault"
    from mobmanip_planner.core.model.robots import home_configuration

    np.testing.assert_array_equal(started[0], home_configuration(robot))


def stats(joint_limit_violation=0.0):
    return SimpleNamespace(max_joint_limit_violation=joint_limit_violation)


@pytest.mark.parametrize(
    "final_error, excess, planned, limits, state, words",
    [
        (0.0, 0.0, 0.9, True, State.REACHED, ""),
        (REACHED_TOLERANCE_M, 0.0, 0.9, True, State.REACHED, ""),
        (REACHED_TOLERANCE_M * 1.01, 0.0, 0.9, True, State.STUCK, "0.0101 m from the goal"),
        (0.0, JOINT_LIMIT_TOLERANCE * 2, 0.9, True, State.STUCK, "joint-limit excess"),
        (0.0, JOINT_LIMIT_TOLERANCE, 0.9, True, State.REACHED, ""),
        (0.0, 0.0, 1.2, True, State.STUCK, "1.200 x a control limit"),
        (0.0, 0.0, 1.2, False, State.REACHED, ""),  # without control limits the plan may exceed them
    ],
)
def test_judge_reached_never_trusts_the_planner_alone(final_error, excess, planned, limits, state, words):
    got, reason = _judge_reached(None, final_error, stats(excess), planned, limits)
    assert got == state and words in reason and (reason == "") == (state == State.REACHED)
