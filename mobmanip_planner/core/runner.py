"""The offline closed loop: planner -> zero-order hold -> plant -> measurement, in simulated time.

The ROS nodes wire the same :class:`~.planner.Planner` and plant over DDS in wall time; this
module wires them in one process, so an offline run needs no DDS and is reproducible.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .assemble import build_planner, build_plant, law_of, obstacle_set
from .io.scenario import Case, Scenario
from .io.world_events import WorldPlayer
from .io.summary import RunStatistics, RunSummary, control_ratio, control_smoothness
from .law.planning_law import PlanningLaw
from .obstacles.avoidance import Avoidance
from .planning.feasibility import check_task
from .planning.command import FINAL_STATES, Command, State
from .planning.planner import Planner
from .planning.step_io import StepInput
from .sim.plant import PlantFault


class KinematicPlant:
    """A plant that follows the plan exactly (no dynamics): measured state = planned state."""

    def __init__(self, planner: Planner, q0: np.ndarray):
        self.planner = planner
        self.q, self.q_dot = np.array(q0, dtype=float), np.zeros(len(q0))

    def step(self, u: np.ndarray, duration_s: float) -> None:
        self.q, self.q_dot = (np.array(x) for x in self.planner.reference)

    def reset(self, q0) -> None:
        self.q, self.q_dot = np.array(q0, dtype=float), np.zeros(len(q0))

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
    #: the obstacles changed (scenario ``events``): the time and the current ``ObstacleSpec``s
    on_obstacles: Callable[[float, tuple], None] = lambda t_s, specs: None


def run_case(
    scenario: Scenario,
    case: Case,
    observer: RunObserver | None = None,
    law: PlanningLaw | None = None,
    kinematic: bool = False,
) -> RunSummary:
    """Run one case of a scenario to its end (reached, stuck, fault) or its time limit (also
    while ``waiting`` for a free way: then not reached, with the reason). The scenario's
    ``events`` are played in simulated time (``world_events.WorldPlayer``).

    ``kinematic=True`` replaces the plant by perfect tracking of the plan (no dynamics).
    """
    observer = observer or RunObserver()
    law = law or law_of(scenario)
    model = law.model
    q0 = np.array(scenario.start_configuration(model), dtype=float)
    goal = np.array(scenario.goal)
    obstacles = (
        obstacle_set(scenario.obstacles, scenario.safety_zone, scenario.delta, case.rho)
        if scenario.obstacles
        else None
    )
    rejection = check_task(law, q0, goal, obstacles)
    if rejection:  # impossible before any motion: no step, no plant
        return unfinished_summary(scenario, case, law, q0, State.REJECTED, rejection)
    planner = build_planner(scenario, case, law, obstacles=obstacles)  # the set built once
    plant = KinematicPlant(planner, q0) if kinematic else build_plant(case, law)
    plant.reset(q0)
    # clearances are reported for every obstacle, whether the planner avoids them or not
    referee = Avoidance(law, obstacles) if obstacles is not None else None
    world = WorldPlayer(scenario, case.rho) if scenario.events else None
    # the task starts from the true start at rest (a live goal starts from the measurement)
    planner.reset(q0)
    planner.set_goal(goal, 0.0)
    observer.on_start(scenario, case, planner)

    stats = RunStatistics(u_min=model.u_min, u_max=model.u_max)
    q_min, q_max = model.q_min.tolist(), model.q_max.tolist()
    period = planner.period_s
    t = 0.0
    wall_start = time.perf_counter()
    max_steps = int(np.ceil(case.time_limit_s / period)) + 2
    command = None
    planned_ratio, clipped_steps, fault, controls = 0.0, 0, "", []
    for _ in range(max_steps):
        q_meas, q_dot_meas = plant.measure()
        update = None
        if world is not None:
            world.advance(t)
            update = world.update_for_planner(t)
            if update is not None:
                observer.on_obstacles(t, update.specs)
                update = update if case.collision_avoidance else None
        command = planner.step(StepInput.of(t, q_meas, q_dot_meas, obstacles=update)).command
        planned_ratio = max(
            planned_ratio, float(np.max(control_ratio(command.u_planned, model.u_min, model.u_max)))
        )
        clipped_steps += bool(np.any(command.u != command.u_requested))
        controls.append(command.u)
        q_true, q_dot_true = plant.state.q, plant.state.q_dot
        _, A_q_dot, w = law.monitor(q_true, q_dot_true)
        residual, w = float(np.linalg.norm(A_q_dot)), float(w[0])
        excess = max(max(lo - x, x - hi, 0.0) for x, lo, hi in zip(q_true.tolist(), q_min, q_max))
        # the contract's clearance: distance to the obstacle's surface (the law's clearance (20)
        # is that less the enlargement delta)
        if world is not None:
            clearance = world.clearance_per_obstacle(law, q_true)
        else:
            clearance = (
                referee.clearance_per_obstacle(q_true) + scenario.delta if referee is not None else None
            )
        stats.add(t, command.u, clearance, residual, w, excess)
        observer.on_step(command, q_meas, q_dot_meas)
        if command.state in FINAL_STATES:
            break
        try:
            plant.step(command.u, period)
        except PlantFault as exc:
            fault = f"the plant failed at t = {t:.2f} s: {exc}"
            break
        t += period
    wall = time.perf_counter() - wall_start
    planner.close()

    q_end = plant.state.q
    final_error = float(np.linalg.norm(law.kinematics(q_end)[0] - np.array(scenario.goal)))
    state, reason = (command.state, command.reason) if command is not None else (State.FAULT, "no step ran")
    if fault:
        state, reason = State.FAULT, fault
    elif state == State.WAITING:
        reason = f"time limit of {case.time_limit_s:g} s reached while waiting: {reason}"
    elif state == State.REACHED:
        state, reason = _judge_reached(planner, final_error, stats, planned_ratio, case.control_limits)
    summary = RunSummary(
        reached=state == State.REACHED,
        state=str(state),
        reason=reason,
        case=case.name,
        scenario=scenario.source,
        goal=list(scenario.goal),
        final_time=t,
        final_error=final_error,
        min_clearance=stats.min_clearance,
        max_constraint_residual=stats.max_constraint_residual,
        max_control_ratio=float(np.max(stats.peak_control_ratio)),
        peak_control_ratio=stats.peak_control_ratio.tolist(),
        peak_abs_control=stats.peak_abs_control.tolist(),
        manipulability_initial=stats.manipulability_initial,
        manipulability_final=stats.manipulability_final,
        manipulability_max=stats.manipulability_max,
        manipulability_max_possible=model.manipulability_max(),
        max_joint_limit_violation=stats.max_joint_limit_violation,
        collided_obstacles=sorted(stats.collided_obstacles),
        steps=stats.steps,
        wall_time_s=wall,
        real_time_factor=t / wall if wall > 0 else float("inf"),
        max_planned_control_ratio=planned_ratio,
        clipped_steps=clipped_steps,
        events=list(planner.events),
        **dict(
            zip(
                ("max_control_jump", "control_ripple_rms"),
                control_smoothness(np.array(controls), model.u_min, model.u_max, period),
            )
        ),
    )
    observer.on_end(summary)
    return summary


#: joint-limit excess of the measured motion that still counts as within the limits
JOINT_LIMIT_TOLERANCE = 1e-6
#: largest true end-effector error at the end that counts as reached (m): the planner's own
#: test uses the filtered noisy measurement against 5 mm; the true state may differ by the
#: noise and the disturbance of simulation 3
REACHED_TOLERANCE_M = 0.01


def _judge_reached(
    planner: Planner, final_error_m: float, stats: RunStatistics, planned_ratio: float, control_limits: bool
) -> tuple[State, str]:
    """``reached`` only when the measured end state is at the goal and the whole run kept the
    joint limits (and, with control limits, planned controls within them): never the planner's
    own claim alone."""
    if final_error_m > REACHED_TOLERANCE_M:
        return (
            State.STUCK,
            f"the planner reached its plan but the measured end-effector is {final_error_m:.4f} m from "
            "the goal",
        )
    if stats.max_joint_limit_violation > JOINT_LIMIT_TOLERANCE:
        return State.STUCK, f"goal reached with a joint-limit excess of {stats.max_joint_limit_violation:.4f}"
    if control_limits and planned_ratio > 1.0 + 1e-9:
        return State.STUCK, f"goal reached, but the plan asked for {planned_ratio:.3f} x a control limit"
    return State.REACHED, ""


def unfinished_summary(
    scenario: Scenario,
    case: Case,
    law: PlanningLaw,
    q,
    state: str,
    reason: str,
    final_time: float = 0.0,
    steps: int = 0,
    wall_time_s: float = 0.0,
) -> RunSummary:
    """The summary of a run without its statistics: a task refused before any motion
    (``feasibility.check_task``), a run stopped by a signal or an error (``run.py``). What is
    known (the end-effector's error at ``q``, None: unknown); NaN (JSON null) for the statistics
    only a finished run has (``msg_docs/limits.md``)."""
    model = law.model
    q = None if q is None else np.asarray(q, dtype=float)
    finite = q is not None and bool(np.all(np.isfinite(q)))
    nan = float("nan")
    return RunSummary(
        case=case.name,
        scenario=scenario.source,
        goal=list(scenario.goal),
        reached=False,
        state=str(state),
        reason=reason,
        final_time=final_time,
        final_error=float(np.linalg.norm(law.kinematics(q)[0] - np.array(scenario.goal))) if finite else nan,
        min_clearance=nan,
        max_constraint_residual=nan,
        max_control_ratio=nan,
        peak_control_ratio=[nan] * (model.n - model.k),
        peak_abs_control=[nan] * (model.n - model.k),
        manipulability_initial=nan,
        manipulability_final=nan,
        manipulability_max=nan,
        manipulability_max_possible=model.manipulability_max(),
        max_joint_limit_violation=nan,
        collided_obstacles=[],
        steps=steps,
        wall_time_s=wall_time_s,
        real_time_factor=nan,
    )
