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

from .avoidance import Avoidance, obstacle_set
from .dynamics import Dynamics
from .galicki import GalickiController
from .law import Gains, PlanningLaw
from .scaling import OnlineScaling
from .plant import Disturbance, MeasurementNoise, Plant
from .planner import FINAL_STATES, Command, GlobalLayerSettings, Planner, State
from .robots.paper_robot import PaperRobot
from .scenario import Case, Scenario
from .summary import RunStatistics, RunSummary


@lru_cache(maxsize=None)
def paper_robot_law() -> PlanningLaw:
    """The paper robot's compiled law (built once per process; C code cached on disk)."""
    return PlanningLaw(PaperRobot())


@lru_cache(maxsize=None)
def dynamics_of(law: PlanningLaw) -> Dynamics:
    """The compiled dynamics (8) of a law's robot (built once per process)."""
    return Dynamics(law.model)


#: measurement noise of simulation 3 (the paper gives none): 1 mm / 1 mrad, 5 mm/s / 5 mrad/s
SIM3_NOISE = MeasurementNoise(position_std=1e-3, velocity_std=5e-3, seed=3)


def build_planner(scenario: Scenario, case: Case, law: PlanningLaw | None = None) -> Planner:
    """The planner of a case: law (26), gains, controls (29), obstacles, limits."""
    law = law or paper_robot_law()
    gains = Gains.uniform(law.model, case.lambda_v, case.lambda_l, case.lambda_ll)
    planner = Planner(law, gains, dynamics=dynamics_of(law), control_rate_hz=case.control_rate_hz,
                      time_limit_s=case.time_limit_s, clip_controls=case.control_limits,
                      global_layer=GlobalLayerSettings(enabled=case.global_layer))
    planner.obstacle_specs = scenario.obstacles if case.collision_avoidance else ()
    if case.controller == "galicki":
        planner.galicki = GalickiController(law, case.sigma, case.mu, case.alpha)
    elif case.online_scaling:
        planner.scaling = OnlineScaling(gains)
    if case.collision_avoidance and scenario.obstacles:
        planner.perturbation = Avoidance(law, obstacle_set(scenario.obstacles, scenario.safety_zone,
                                                           scenario.delta, case.rho))
    return planner


def build_plant(case: Case, law: PlanningLaw | None = None) -> Plant:
    """The simulated plant of a case: dynamics (8), disturbance and noise of simulation 3."""
    law = law or paper_robot_law()
    return Plant(law.model, dynamics_of(law), step_s=case.plant_step_s,
                 disturbance=Disturbance() if case.disturbance else None,
                 noise=SIM3_NOISE if case.noise else None, saturate=case.control_limits)


class KinematicPlant:
    """A plant that follows the plan exactly (no dynamics): measured state = planned state."""

    def __init__(self, planner: Planner, q0: np.ndarray):
        self.planner = planner
        self.q, self.q_dot = np.array(q0, dtype=float), np.zeros(len(q0))

    def step(self, u: np.ndarray, duration_s: float) -> None:
        self.q, self.q_dot = (np.array(x) for x in self.planner.reference)

    def measure(self):
        return self.q.copy(), self.q_dot.copy()

    @property
    def state(self):
        return self


@dataclass
class RunObserver:
    """Receives every step of a run (recording, progress display). Methods may be no-ops."""

    on_start: Callable[[Scenario, Case, Planner], None] = lambda scenario, case, planner: None
    on_step: Callable[[Command, np.ndarray, np.ndarray], None] = lambda command, q, q_dot: None
    on_end: Callable[[RunSummary], None] = lambda summary: None


def run_case(scenario: Scenario, case: Case, observer: RunObserver | None = None,
             law: PlanningLaw | None = None, kinematic: bool = False) -> RunSummary:
    """Run one case of a scenario to its end (reached, stuck, fault) or its time limit.

    ``kinematic=True`` replaces the plant by perfect tracking of the plan (no dynamics).
    """
    observer = observer or RunObserver()
    law = law or paper_robot_law()
    model = law.model
    planner = build_planner(scenario, case, law)
    q0 = np.array(scenario.start_q)
    goal = np.array(scenario.goal)
    if kinematic:
        plant = KinematicPlant(planner, q0)
    else:
        plant = build_plant(case, law)
        plant.reset(q0)
    # clearances are reported for every obstacle, whether the planner avoids them or not
    referee = Avoidance(law, obstacle_set(scenario.obstacles, scenario.safety_zone, scenario.delta, case.rho)) \
        if scenario.obstacles else None
    planner.reset(q0)
    planner.set_goal(np.array(scenario.goal), 0.0)
    observer.on_start(scenario, case, planner)

    stats = RunStatistics(u_min=model.u_min, u_max=model.u_max)
    q_min, q_max = model.q_min.tolist(), model.q_max.tolist()
    period = planner.period_s
    t = 0.0
    wall_start = time.perf_counter()
    max_steps = int(np.ceil(case.time_limit_s / period)) + 2
    command = None
    for _ in range(max_steps):
        q_meas, q_dot_meas = plant.measure()
        command = planner.step(t, q_meas, q_dot_meas)
        q_true, q_dot_true = plant.state.q, plant.state.q_dot
        _, A_q_dot, w = law.monitor(q_true, q_dot_true)
        residual, w = float(np.linalg.norm(A_q_dot)), float(w[0])
        excess = max(max(lo - x, x - hi, 0.0) for x, lo, hi in zip(q_true.tolist(), q_min, q_max))
        clearance = referee.clearance_per_obstacle(q_true) if referee is not None else None
        stats.add(t, command.u, clearance, residual, w, excess)
        observer.on_step(command, q_meas, q_dot_meas)
        if command.state in FINAL_STATES:
            break
        plant.step(command.u, period)
        t += period
    wall = time.perf_counter() - wall_start

    q_end = plant.state.q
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
