"""core/planning/progress.py: reached after the dwell, a settled-off robot, the stall ladder, and
``stuck`` at once for a robot that makes no measured progress (issue 16: turning in circles)."""

import numpy as np
from conftest import Q0

from mobmanip_planner.core.planning.command import Command, State
from mobmanip_planner.core.planning.progress import Next, ProgressWatch
from mobmanip_planner.core.planning.settings import RouteSettings, StopCriterion
from mobmanip_planner.core.planning.target_path import PathTarget

GOAL = np.array([2.0, 0.0, 1.0])
PERIOD = 0.01


def command(end_effector, planned_error, q_dot=0.0):
    end_effector = np.asarray(end_effector, dtype=float)
    return Command(
        t_s=0.0,
        u=np.zeros(5),
        u_planned=np.zeros(5),
        u_requested=np.zeros(5),
        q_ref=Q0,
        q_dot_ref=np.full(8, q_dot),
        q_ddot_ref=np.zeros(8),
        state=State.MOVING,
        error_norm=float(np.linalg.norm(end_effector - GOAL)),
        planned_error_norm=planned_error,
        end_effector=end_effector,
    )


def watch(time_limit_s=120.0):
    return ProgressWatch(StopCriterion(), RouteSettings(), time_limit_s, PERIOD, 8)


def run(w, seconds, make, path=None, searching=False):
    """Judge ``make(t)`` every period; the first verdict that is not go_on, and its time."""
    for k in range(int(round(seconds / PERIOD))):
        t = k * PERIOD
        verdict = w.judge(t, make(t), GOAL, path, searching)
        if verdict.next != Next.GO_ON:
            return verdict, t
    return None, None


def test_at_the_goal_for_the_dwell_is_reached():
    verdict, t = run(watch(), 2.0, lambda t: command(GOAL, 0.0))
    assert verdict.next == Next.REACHED and abs(t - 0.3) < 0.02


def test_the_plan_there_and_the_robot_not_is_planned_again_after_a_stall_window():
    verdict, t = run(watch(), 5.0, lambda t: command(GOAL + [0.015, 0.0, 0.0], 0.0))
    assert verdict.next == Next.SETTLED_OFF and "15.0 mm" in verdict.text and abs(t - 2.0) < 0.05


def test_a_robot_turning_in_circles_is_stuck_at_once_with_the_measured_error():
    """The plan moves (so the plan's own stall detector sees no stall), the measured end-effector
    circles 1 m from the goal: stuck after the progress window, not at the time limit."""

    def circling(t):
        ee = GOAL + [np.cos(t), np.sin(t), 0.0]
        return command(ee, 1.0, q_dot=1.0)

    verdict, t = run(watch(), 60.0, circling)
    window = ProgressWatch.PROGRESS_WINDOWS * RouteSettings().stall_window_s
    assert verdict.next == Next.STUCK and "no progress towards the goal" in verdict.text
    assert "measured end-effector error 1.000 m" in verdict.text and abs(t - window) < 0.05


def test_a_slow_steady_approach_is_progress():
    verdict, _ = run(watch(), 30.0, lambda t: command(GOAL + [3.0 - 0.05 * t, 0.0, 0.0], 3.0, q_dot=1.0))
    assert verdict is None


def test_progress_along_a_route_counts_even_away_from_the_goal():
    """A detour: the measured end-effector moves along the route's path away from the goal (the
    plan's own stall ladder is left out: ``searching`` None, no route planning)."""
    path = PathTarget(np.array([[0.0, 0.0, 1.0], [0.0, 3.0, 1.0], [2.0, 3.0, 1.0], GOAL]), 1.0, 1.0)
    away = lambda t: command([0.0, 0.15 * t, 1.0], 2.0, q_dot=1.0)  # noqa: E731
    assert run(watch(), 20.0, away, path=path, searching=None) == (None, None)
    verdict, _ = run(watch(), 20.0, away, path=None, searching=None)  # off a route it is no progress
    assert verdict.next == Next.STUCK


def test_no_stall_is_judged_while_a_route_is_searched():
    verdict, _ = run(watch(), 30.0, lambda t: command(GOAL + [1.0, 0.0, 0.0], 1.0), searching=True)
    assert verdict is None


def test_a_stalled_plan_gets_a_kick_first():
    verdict, t = run(watch(), 10.0, lambda t: command(GOAL + [1.0, 0.0, 0.0], 1.0))
    assert verdict.next == Next.KICK and "acceleration kick" in verdict.text and 2.0 < t < 2.1


def test_the_time_limit_ends_stuck_quoting_the_measured_error():
    verdict, t = run(watch(time_limit_s=1.0), 2.0, lambda t: command(GOAL + [3.0 - t, 0, 0], 3.0, 1.0))
    assert verdict.next == Next.STUCK and "time limit of 1 s" in verdict.text and abs(t - 1.0) < 0.02
