"""The planner node's parameters (``msg_docs/nodes.md``, declared with descriptors, read once into
:class:`PlannerNodeSettings`), the status fields before a first command, and the warm-up of the
compiled law's first calls; the node's case, planner and obstacle intake built from them."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..core.assemble import build_planner, obstacle_set
from ..core.planning.settings import SupervisionSettings
from ..core.planning.step_io import StepInput
from ..core.planning.route_worker import ProcessRouteWorker
from ..visual.markers import apply_marker_array, obstacle_markers
from .robot_choice import start_configuration
from .control_loop import realtime_thread, signals_ignored
from .conversions import obstacle_input
from .measurement import Plausibility
from .obstacle_intake import ObstacleIntake
from .params import declare_bool, declare_int, declare_number, declare_string


#: the planner's number parameters: (name, default, low, high, unit, description)
NUMBER_PARAMETERS = (
    ("control_rate_hz", 100.0, 1.0, 1000.0, "Hz", "rate of the control loop (planner step, command)"),
    (
        "state_timeout_s",
        0.25,
        0.001,
        10.0,
        "s",
        "age of the latest valid measurement beyond which the planner "
        "faults and holds (at least 5 periods of the measured stream)",
    ),
    (
        "resume_after_s",
        0.3,
        0.0,
        10.0,
        "s",
        "good measurements needed for this long after an implausible one before the planner resumes",
    ),
    (
        "status_rate_hz",
        10.0,
        0.1,
        100.0,
        "Hz",
        "rate of planner/status and diagnostics (also on every change)",
    ),
    ("markers_rate_hz", 10.0, 0.0, 100.0, "Hz", "rate of planner/robot_markers; 0 disables them"),
    (
        "limit_margin",
        0.1,
        0.0,
        10.0,
        "m or rad",
        "a measured position beyond a joint limit by more than this is implausible",
    ),
    ("max_speed", 200.0, 0.1, 1e4, "m/s or rad/s", "a measured speed above this is implausible"),
    (
        "obstacle_range_m",
        6.0,
        0.1,
        1e4,
        "m",
        "obstacles farther than this from the way from the platform to the goal are culled",
    ),
    (
        "obstacle_max_z_m",
        3.0,
        0.0,
        1e4,
        "m",
        "obstacles (with their zone) wholly above this height are culled",
    ),
)


@dataclasses.dataclass(frozen=True)
class PlannerNodeSettings:
    """The planner node's parameters, read once (``msg_docs/nodes.md``; defaults as declared)."""

    scenario_path: str = ""
    case_name: str = "sim2"
    robot: str = ""
    world_frame: str = "world"
    control_rate_hz: float = 100.0
    state_timeout_s: float = 0.25
    resume_after_s: float = 0.3
    status_rate_hz: float = 10.0
    markers_rate_hz: float = 10.0
    limit_margin: float = 0.1
    max_speed: float = 200.0
    obstacle_range_m: float = 6.0
    obstacle_max_z_m: float = 3.0
    use_scenario_obstacles: bool = True
    base_from_odom: bool = False
    max_obstacles: int = 256
    realtime_priority: int = 20

    @property
    def period_s(self) -> float:
        return 1.0 / self.control_rate_hz

    @property
    def supervision(self) -> SupervisionSettings:
        """How the planner judges this node's measurements (``core/planning/supervision.py``)."""
        return SupervisionSettings(
            state_timeout_s=self.state_timeout_s,
            resume_after_s=self.resume_after_s,
            source="odom and joint_states" if self.base_from_odom else "/joint_states",
        )

    def plausibility(self, model) -> Plausibility:
        """The plausibility checks of ``model``'s measurements (``measurement.py``)."""
        return Plausibility(
            tuple(model.joint_names),
            model.q_min,
            model.q_max,
            self.limit_margin,
            self.max_speed,
            fresh_s=max(self.state_timeout_s, 0.5),
        )


def declare_planner_parameters(node) -> PlannerNodeSettings:
    """Declare every parameter of ``mobmanip-planner`` on ``node``; their values."""
    p = {}
    p["scenario_path"] = declare_string(
        node, "scenario", "", "scenario YAML file; empty: the paper's scenario shipped in config/"
    )
    p["case_name"] = declare_string(node, "case", "sim2", "case of the scenario (gains and switches)")
    p["robot"] = declare_string(
        node,
        "robot",
        "",
        "robot: paper, tiago or a robot file; empty: the scenario's (top-level key robot, default paper)",
    )
    p["world_frame"] = declare_string(
        node, "world_frame", "world", "frame id that goals and obstacle markers must be expressed in"
    )
    for name, default, low, high, unit, description in NUMBER_PARAMETERS:
        p[name] = declare_number(node, name, default, description, low, high, unit)
    p["use_scenario_obstacles"] = declare_bool(
        node,
        "use_scenario_obstacles",
        True,
        "start with the scenario's obstacles (then updated by obstacles); false: no obstacles until "
        "obstacles arrives",
    )
    p["base_from_odom"] = declare_bool(
        node,
        "base_from_odom",
        False,
        "take base_x, base_y, base_theta and their rates from nav_msgs/Odometry "
        "on odom (joint_states then needs only the wheel and arm joints)",
    )
    p["max_obstacles"] = declare_int(
        node, "max_obstacles", 256, "obstacles kept after culling, nearest first", 0, 100_000
    )
    p["realtime_priority"] = declare_int(
        node,
        "realtime_priority",
        20,
        "SCHED_FIFO priority of the control thread where the system allows it "
        "(root, or an rtprio limit as ros2_control's set-up gives; the node's other threads run at 10); "
        "0: ordinary scheduling",
        0,
        99,
    )
    return PlannerNodeSettings(**p)


@dataclasses.dataclass
class StatusFields:
    """Status fields when no command has been computed yet (the contract's keys, unknown values)."""

    state: str
    reason: str = ""
    error_norm: float = float("nan")
    planned_error_norm: float = float("nan")
    manipulability: float = float("nan")
    min_clearance: float = float("nan")
    constraint_residual: float = float("nan")
    gains: tuple = (float("nan"), float("nan"))


def warm_up(scenario, case, law) -> None:
    """A few moving steps of a throw-away planner (no route search), so that the first step
    after the first goal does not pay for first calls (measured: 26 ms instead of 2 ms)."""
    try:
        planner = build_planner(scenario, case, law, route_worker=None)
        q = np.asarray(scenario.start_q, dtype=float)
        goal = law.kinematics(q)[0] + np.array([0.05, 0.0, 0.0])
        for k in range(3):
            planner.step(StepInput.of(k * 0.01, q, np.zeros_like(q), goal=goal if k == 0 else None))
        planner.close()
    except Exception:  # noqa: BLE001 - only an optimisation
        pass


def node_case(settings: PlannerNodeSettings, case):
    """The case as the node runs it: its rate replaces the case's (the plant step is the plant
    node's business, at most one period)."""
    period = settings.period_s
    return dataclasses.replace(
        case, control_rate_hz=settings.control_rate_hz, plant_step_s=min(case.plant_step_s, period)
    )


def node_planner(settings: PlannerNodeSettings, scenario, case, law):
    """The node's planner, warmed up, planning from the scenario's start: route searches in a
    process of their own, started with SIGINT/SIGTERM ignored (a Ctrl-C to the process group while
    it imports would print a traceback; ``mobmanip_planner.ros`` sets its quiet handler there)."""
    warm_up(scenario, case, law)
    with signals_ignored():
        planner = build_planner(
            scenario, case, law, route_worker=ProcessRouteWorker, supervision=settings.supervision
        )
    planner.reset(start_configuration(scenario, settings.robot, law.model))
    return planner


class ObstacleFeed:
    """The node's obstacle intake (``obstacle_intake.py``; with the scenario's obstacles to begin
    with when ``use_scenario_obstacles``; ``where()`` gives (platform xy, goal) for culling) and
    its updates as the step's input: :meth:`take` once per new set."""

    def __init__(self, settings: PlannerNodeSettings, scenario, case, where, logger):
        initial = None
        if settings.use_scenario_obstacles and scenario.obstacles:
            markers = obstacle_markers(
                scenario.obstacles, scenario.safety_zone, frame_id=settings.world_frame
            )
            initial = apply_marker_array({}, markers)
        self.intake = ObstacleIntake(
            lambda specs, zone: obstacle_set(specs, zone, scenario.delta, case.rho),
            scenario.safety_zone,
            settings.world_frame,
            settings.obstacle_range_m,
            settings.obstacle_max_z_m,
            settings.max_obstacles,
            where,
            logger,
            initial_markers=initial,
            on_start=lambda: realtime_thread(1 if settings.realtime_priority else 0),
        )
        self.avoided, self.cap, self.logger = case.collision_avoidance, settings.max_obstacles, logger
        self.specs, self.zone = (), scenario.safety_zone  # the obstacles in effect (markers)
        self.latest = None  # the intake's latest update (its error and counts are in the status)

    @property
    def key(self) -> tuple:
        """What changes the status: the latest update (by identity) and its error."""
        return id(self.latest), self.latest.error if self.latest is not None else ""

    def take(self):
        """The intake's latest update as a ``StepInput``'s obstacles when it is a new set (None
        when nothing changed, or the case avoids no obstacles); logs what it kept."""
        update = self.intake.latest
        if update is None or update is self.latest:
            return None
        previous, self.latest = self.latest, update
        if previous is not None and previous.specs == update.specs and previous.zone == update.zone:
            return None  # the same set again (a re-published latched array)
        self.specs, self.zone = update.specs, update.zone
        self.logger.info(
            f"obstacles: {len(update.specs)} kept of {update.received} ({update.culled} out of range, "
            f"{update.capped} over the cap of {self.cap}; {1e3 * update.seconds:.0f} ms)"
        )
        return obstacle_input(update) if self.avoided else None

    def close(self) -> None:
        self.intake.close()
