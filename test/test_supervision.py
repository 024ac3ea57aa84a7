"""core/planning/supervision.py: the supervision the live node runs, offline in simulated time.

Measurement judging on its own (none yet, refused, stale, a late loop, the stream's own rate),
then the paths that once needed DDS, against the simulated plant of simulation 2: a hold on
stale measurements and the resume, a plant restarted elsewhere, a braking fault on a robot that
does not follow its controls, and the re-plan of a robot settled off the goal (a biased sensor)."""

import math

import numpy as np
import pytest
from conftest import Q0

from mobmanip_planner.core.assemble import build_plant, dynamics_of
from mobmanip_planner.core.io.scenario import load_scenario
from mobmanip_planner.core.law.planning_law import Gains
from mobmanip_planner.core.planning.command import State
from mobmanip_planner.core.planning.planner import Planner
from mobmanip_planner.core.planning.settings import PlannerSettings, SupervisionSettings
from mobmanip_planner.core.planning.step_io import Measured, StepInput
from mobmanip_planner.core.planning.supervision import Supervision

FRESH = Measured(Q0, np.zeros(8))


# --- judging a measurement --------------------------------------------------------------------
@pytest.mark.parametrize(
    "inp, words",
    [
        (StepInput(0.0, None), "no valid /joint_states received yet"),
        (StepInput(0.0, FRESH, refused="implausible: x", refused_age_s=0.1), "implausible: x"),
        (StepInput(0.0, FRESH, refused="implausible: x", refused_age_s=0.5), ""),  # > resume_after_s
        (StepInput(0.0, Measured(Q0, np.zeros(8), age_s=0.3)), "stale: no valid one for more than 0.250 s"),
        (StepInput(0.0, Measured(Q0, np.zeros(8), age_s=0.3), late_s=0.2), ""),  # the loop was late
        (StepInput(0.0, Measured(Q0, np.zeros(8), age_s=0.3), stream_period_s=0.1), ""),  # 5 periods
        (StepInput(0.0, Measured(Q0, np.zeros(8), age_s=0.6), stream_period_s=0.1), "more than 0.500 s"),
        (StepInput(0.0, FRESH), ""),
    ],
)
def test_a_measurement_is_judged_by_presence_plausibility_and_age(inp, words):
    problem = Supervision().judge(inp)
    assert (words in problem) if words else problem == ""


def test_the_stream_is_named_as_the_node_reads_it():
    supervision = Supervision(SupervisionSettings(source="odom and joint_states"))
    assert supervision.judge(StepInput(0.0, None)) == "no valid odom and joint_states received yet"


def test_a_new_kind_of_problem_changes_the_reason_new_numbers_do_not():
    supervision = Supervision()
    assert supervision.hold_on("/joint_states stale: no valid one for more than 0.250 s")
    assert not supervision.hold_on("/joint_states stale: no valid one for more than 0.500 s")
    assert supervision.hold_on("implausible measurement: base_x = 1e9")
    assert supervision.state is State.FAULT and supervision.reason.startswith("implausible")
    assert supervision.release() is None and supervision.state is State.IDLE and not supervision.hold


# --- against the simulated plant --------------------------------------------------------------
@pytest.fixture(scope="module")
def case():
    return load_scenario().case("sim2")


def planner_for(law, case, **settings):
    gains = Gains.uniform(law.model, case.lambda_v, case.lambda_l, case.lambda_ll)
    return Planner(law, gains, dynamics_of(law), PlannerSettings(**settings), route_worker=None)


class Loop:
    """Planner -> zero-order hold -> plant -> measurement at 100 Hz in simulated time, with the
    measurement's arrival under the test's control (as the node's stream delivers it)."""

    def __init__(self, law, case, planner=None):
        self.law, self.planner, self.plant = law, planner or planner_for(law, case), build_plant(case, law)
        self.plant.reset(Q0)
        self.t, self.last, self.outputs = 0.0, None, []
        self.bias = np.zeros(8)  # a sensor's bias on the measured state

    def run(self, seconds, goal=None, delivered=True, until=None):
        """Step for ``seconds``; ``delivered`` False: no new measurement arrives meanwhile."""
        for k in range(int(round(seconds / self.planner.period_s))):
            if delivered or self.last is None:
                q, q_dot = self.plant.measure()
                self.last = (q + self.bias, q_dot, self.t)
            q, q_dot, arrived = self.last
            inp = StepInput(self.t, Measured(q, q_dot, age_s=self.t - arrived), goal=goal if k == 0 else None)
            out = self.planner.step(inp)
            self.outputs.append(out)
            self.plant.step(out.u, self.planner.period_s)
            self.t += self.planner.period_s
            if until is not None and out.state is until:
                break
        return self.outputs[-1]

    def error(self, goal) -> float:
        return float(np.linalg.norm(self.law.kinematics(self.plant.state.q)[0] - goal))


def test_stale_measurements_hold_without_feedback_and_the_goal_resumes(law, case):
    loop = Loop(law, case)
    goal = law.kinematics(Q0)[0] + np.array([0.4, 0.3, 0.05])
    assert loop.run(0.05, goal=goal).state is State.MOVING
    held = loop.run(0.5, delivered=False)
    assert held.state is State.FAULT and "stale" in held.reason
    assert np.allclose(held.command.q_dot_ref, 0.0)  # held at rest
    stale_steps = [o for o in loop.outputs[-50:] if o.state is State.FAULT]
    assert 20 <= len(stale_steps) <= 26  # stale after 0.25 s of silence, not before
    assert all(np.all(o.u >= law.model.u_min) and np.all(o.u <= law.model.u_max) for o in stale_steps)
    resumed = loop.run(0.01)
    assert resumed.state is State.MOVING and any("resuming" in text for _, text in resumed.events)
    assert loop.run(20.0, until=State.REACHED).state is State.REACHED
    assert loop.error(goal) < 0.01


def test_a_plant_restarted_elsewhere_resumes_the_goal_from_where_it_is(law, case):
    loop = Loop(law, case)
    goal = law.kinematics(Q0)[0] + np.array([0.5, 0.0, 0.0])
    loop.run(1.0, goal=goal)
    loop.run(1.0, delivered=False)  # the plant is gone
    assert loop.outputs[-1].state is State.FAULT
    elsewhere = Q0 + np.array([0.2, -0.1, 0.1, 0.0, 0.0, 0.3, 0.1, 0.0])
    loop.plant.reset(elsewhere)  # a new plant, at another configuration, at rest
    first = loop.run(0.01)
    assert first.state is State.MOVING
    np.testing.assert_allclose(first.command.q_ref, elsewhere, atol=1e-9)  # planned from there, at rest
    assert loop.run(25.0, until=State.REACHED).state is State.REACHED, loop.outputs[-1].reason
    assert loop.error(goal) < 0.01


def test_a_robot_that_does_not_follow_its_controls_is_braked_in_fault(law, case):
    """The wheels are wired the wrong way round (the plant gets -u on both): the platform runs
    away from every plan restarted from it, and within the re-plan window the planner holds in a
    braking fault instead of chasing it."""
    loop = Loop(law, case)
    step = loop.plant.step
    loop.plant.step = lambda u, h: step(np.concatenate([-u[:2], u[2:]]), h)
    goal = law.kinematics(Q0)[0] + np.array([0.4, 0.3, 0.05])
    out = loop.run(3.0, goal=goal, until=State.FAULT)
    assert out.state is State.FAULT and "does not follow its plan" in out.reason and "braking" in out.reason
    assert loop.t < 3.0
    held = loop.run(0.01)
    q_measured = loop.last[0]
    assert held.state is State.FAULT
    np.testing.assert_allclose(held.command.q_ref, q_measured)  # it stops where the robot is
    assert np.all(held.u >= law.model.u_min) and np.all(held.u <= law.model.u_max)


def test_a_robot_settled_off_the_goal_is_planned_again_and_reached_as_measured(law, case):
    """A sensor 1.5 cm off in the platform's x: the plan reaches the goal, the measured
    end-effector does not (the platform's pose is not fed back); after a stall window the plan
    restarts from the measured state and the goal is reached as measured."""
    loop = Loop(law, case)
    goal = law.kinematics(Q0)[0] + np.array([0.4, 0.3, 0.05])
    loop.run(1.0, goal=goal)
    loop.bias[0] = 0.015  # from here on (at the start the plan would begin at the biased state)
    out = loop.run(30.0, until=State.REACHED)
    assert out.state is State.REACHED, out.reason
    events = [text for o in loop.outputs for _, text in o.events]
    assert any("measured end-effector" in e and "planning from the measured state" in e for e in events)
    measured_ee = law.kinematics(loop.plant.state.q + loop.bias)[0]
    assert np.linalg.norm(measured_ee - goal) < 0.006


def test_the_same_run_gives_the_same_steps(law, case):
    """Deterministic in simulated time: two runs, the same controls."""
    runs = []
    for _ in range(2):
        loop = Loop(law, case)
        goal = law.kinematics(Q0)[0] + np.array([0.3, 0.0, 0.0])
        loop.run(0.5, goal=goal)
        loop.run(0.4, delivered=False)
        loop.run(0.5)
        runs.append(np.array([o.u for o in loop.outputs]))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert math.isfinite(float(runs[0].sum()))
