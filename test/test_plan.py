"""core/planning/plan.py: the plan's restarts and targets, the route follower, the push for a goal."""

import numpy as np
from conftest import Q0

from mobmanip_planner.core.assemble import obstacle_set
from mobmanip_planner.core.io.scenario import ObstacleSpec
from mobmanip_planner.core.planning.plan import Plan, Push, RouteFollower, actuated_rows
from mobmanip_planner.core.planning.route_search import Footprint
from mobmanip_planner.core.planning.settings import RouteSettings
from mobmanip_planner.core.planning.target_path import PathTarget


def test_a_plan_restarts_at_rest_unless_given_a_velocity():
    plan = Plan(8)
    assert plan.empty and not plan.on_route
    plan.restart(Q0)
    assert not plan.empty and np.all(plan.q_dot == 0) and plan.q is not Q0
    plan.restart(Q0, np.ones(8))
    np.testing.assert_array_equal(plan.q_dot, np.ones(8))


def test_a_plan_waits_at_rest_or_follows_a_path():
    plan = Plan(8)
    plan.wait_at([1.0, 2.0, 3.0])
    P, P_dot, P_ddot = plan.target
    np.testing.assert_array_equal(P, [1.0, 2.0, 3.0])
    assert not P_dot.any() and not P_ddot.any() and plan.path is None
    path = PathTarget(np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [2.0, 1.0, 1.0]]), 1.0, 1.0)
    plan.follow_path(path)
    assert plan.on_route and plan.speed_cap == 0.0
    plan.speed_cap = 0.5
    plan.advance_target(0.01, 1.0)
    assert path.s > 0.0


class Recorder:
    def __init__(self):
        self.requests, self.result = [], None

    def submit(self, request):
        self.requests.append(request)

    def poll(self):
        return self.result

    def cancel(self):
        self.result = None

    def close(self):
        pass


def test_the_route_follower_hands_over_one_decision_per_request(law):
    worker = Recorder()
    follower = RouteFollower(worker, Footprint.of(law.model), RouteSettings())
    assert follower.poll() is None  # nothing asked
    follower.request(Q0, law.kinematics(Q0)[0], np.array([2.0, 1.0, 1.0]), allow_direct=True)
    assert follower.pending and len(worker.requests) == 1 and worker.requests[0].allow_direct
    assert follower.poll() is None and follower.pending  # not decided yet
    worker.result = "decision"
    assert follower.poll() == "decision" and not follower.pending
    assert RouteFollower(None, Footprint.of(law.model), RouteSettings()).enabled is False


def test_the_push_uses_the_goals_view_of_the_obstacles_where_the_set_offers_one(law):
    sphere = ObstacleSpec("sphere", (0.5, 1.3, 0.7), 0.25)
    full = obstacle_set([sphere], 0.5, 0.005, 3000.0)
    push = Push(law)
    push.use(full)
    assert push.aim(None) is full and push(Q0, np.zeros(8))[2] < np.inf
    shrunk = obstacle_set([sphere], 0.3, 0.005, 3000.0)

    class ForGoal(type(full)):
        pass

    full.__class__ = ForGoal
    ForGoal.for_goal = lambda self, goal: shrunk
    push.use(full)
    assert push.aim(np.array([0.5, 1.0, 0.7])) is shrunk and push.avoidance.obstacles is shrunk
    push.use(None)
    assert push.aim(np.zeros(3)) is None and push(Q0, np.zeros(8)) == (0.0, 0.0, np.inf)


def test_the_actuated_rows_are_the_wheels_and_the_arm(law):
    np.testing.assert_array_equal(actuated_rows(law.model), [3, 4, 5, 6, 7])
