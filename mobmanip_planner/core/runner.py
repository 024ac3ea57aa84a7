"""The offline closed loop: planner -> zero-order hold -> plant -> measurement, in simulated time.

The ROS nodes wire the same :class:`~.planner.Planner` and plant over DDS in wall time; this
module wires them in one process, so an offline run needs no DDS and is reproducible.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np

from .law import Gains, PlanningLaw
from .planner import FINAL_STATES, Command, Planner, State
from .robots.paper_robot import PaperRobot
from .scenario import Case, Scenario
from .summary import RunStatistics, RunSummary


@lru_cache(maxsize=None)
def paper_robot_law() -> PlanningLaw:
    """The paper robot's compiled law (built once per process; C code cached on disk)."""
    return PlanningLaw(PaperRobot())


class KinematicPlant:
    """A plant that follows the plan exactly (no dynamics): measured state = planned state."""

    def __init__(self, planner: Planner, q0: np.ndarray):
        self.planner = planner
        self.q, self.q_dot = np.array(q0, dtype=float), np.zeros(len(q0))

    def step(self, u: np.ndarray, duration_s: float) -> None:
        self.q, self.q_dot = (np.array(x) for x in self.planner.reference)

    def measure(self):
        return self.q.copy(), self.q_dot.copy()

    def true_state(self):
        return self.q, self.q_dot


@dataclass
class RunObserver:
    """Receives every step of a run (recording, progress display). Methods may be no-ops."""

    on_start: Callable[[Scenario, Case, Planner], None] = lambda scenario, case, planner: None
    on_step: Callable[[Command, np.ndarray, np.ndarray], None] = lambda command, q, q_dot: None
    on_end: Callable[[RunSummary], None] = lambda summary: None


def run_case(scenario: Scenario, case: Case, observer: RunObserver | None = None,
             law: PlanningLaw | None = None) -> RunSummary:
    """Run one case of a scenario to its end (reached, stuck, fault) or its time limit."""
    observer = observer or RunObserver()
    law = law or paper_robot_law()
    model = law.model
    gains = Gains.uniform(model, case.lambda_v, case.lambda_l, case.lambda_ll)
    planner = Planner(law, gains, control_rate_hz=case.control_rate_hz, time_limit_s=case.time_limit_s,
                      clip_controls=case.control_limits)
    q0 = np.array(scenario.start_q)
    goal = np.array(scenario.goal)
    plant = KinematicPlant(planner, q0)
    planner.reset(q0)
    planner.set_goal(np.array(scenario.goal), 0.0)
    observer.on_start(scenario, case, planner)

    stats = RunStatistics(u_min=model.u_min, u_max=model.u_max)
    period = planner.period_s
    t = 0.0
    wall_start = time.perf_counter()
    max_steps = int(np.ceil(case.time_limit_s / period)) + 2
    command = None
    for _ in range(max_steps):
        q_meas, q_dot_meas = plant.measure()
        command = planner.step(t, q_meas, q_dot_meas)
        q_true, q_dot_true = plant.true_state()
        residual = float(np.linalg.norm(law.kinematics(q_true)[2] @ q_dot_true))
        w = float(law.errors(q_true, q_dot_true, goal, np.zeros(model.m))[4][0])
        excess = float(np.max(np.maximum(model.q_min - q_true, 0) + np.maximum(q_true - model.q_max, 0)))
        stats.add(t, command.u, None, residual, w, excess)
        observer.on_step(command, q_true, q_dot_true)
        if command.state in FINAL_STATES:
            break
        plant.step(command.u, period)
        t += period
    wall = time.perf_counter() - wall_start

    q_end, _ = plant.true_state()
    final_error = float(np.linalg.norm(law.kinematics(q_end)[0] - np.array(scenario.goal)))
    state = command.state if command is not None else State.FAULT
    summary = RunSummary(
        reached=state == State.REACHED, state=state, reason=command.reason if command else "no step ran",
        case=case.name, scenario=scenario.source, goal=list(scenario.goal),
        final_time=t, final_error=final_error, min_clearance=stats.min_clearance,
        max_constraint_residual=stats.max_constraint_residual,
        max_control_ratio=float(np.max(stats.peak_control_ratio)),
        peak_control_ratio=stats.peak_control_ratio.tolist(), peak_abs_control=stats.peak_abs_control.tolist(),
        manipulability_initial=stats.manipulability_initial, manipulability_final=stats.manipulability_final,
        manipulability_max=stats.manipulability_max, manipulability_max_possible=model.manipulability_max(),
        max_joint_limit_violation=stats.max_joint_limit_violation,
        collided_obstacles=sorted(stats.collided_obstacles), steps=stats.steps, wall_time_s=wall,
        real_time_factor=t / wall if wall > 0 else float("inf"),
    )
    observer.on_end(summary)
    return summary
