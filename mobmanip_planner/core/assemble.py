"""The factories: a scenario's case -> the law, the planner with its strategies, the plant.

The one place where core objects are put together; the offline runner (``runner.py``) and the
ROS nodes both build through it, so an offline run and a live run use the same objects.
"""

from __future__ import annotations

from functools import lru_cache

from .io.case import ControllerKind
from .io.scenario import Case, Scenario, obstacle_set
from .law.planning_law import Gains, PlanningLaw
from .model.paper_robot import PaperRobot
from .model.robots import robot_model
from .planning.galicki import GalickiController
from .planning.planner import Planner
from .planning.route_worker import InlineRouteWorker
from .planning.settings import PlannerSettings, SupervisionSettings
from .planning.step_io import ObstacleUpdate
from .planning.scaling import OnlineScaling
from .sim.dynamics import Dynamics
from .sim.plant import Disturbance, MeasurementNoise, Plant

__all__ = [
    "law_of",
    "dynamics_of",
    "build_planner",
    "build_plant",
    "obstacle_set",
    "SIM3_NOISE",
]


@lru_cache(maxsize=None)
def _robot_law(robot: str) -> PlanningLaw:
    if robot == "paper":
        return PlanningLaw(PaperRobot())
    return PlanningLaw(robot_model(robot))


def law_of(robot: str | Scenario = "paper") -> PlanningLaw:
    """The compiled law of a robot: by name (``paper``, ``tiago``, a robot file in
    ``config/robots/``), robot-file path, or a scenario's robot (top-level key ``robot``,
    default the paper's). Built once per process (C code cached on disk)."""
    if isinstance(robot, Scenario):
        robot = robot.robot
    return _robot_law(str(robot or "paper"))


@lru_cache(maxsize=None)
def dynamics_of(law: PlanningLaw) -> Dynamics:
    """The compiled dynamics (8) of a law's robot (built once per process)."""
    return Dynamics(law.model)


#: measurement noise of simulation 3 (the paper gives none): 1 mm / 1 mrad, 5 mm/s / 5 mrad/s
SIM3_NOISE = MeasurementNoise(position_std=1e-3, velocity_std=5e-3, seed=3)


def build_planner(
    scenario: Scenario,
    case: Case,
    law: PlanningLaw | None = None,
    route_worker=InlineRouteWorker,
    supervision: SupervisionSettings = SupervisionSettings(),
    obstacles=None,
) -> Planner:
    """The planner of a case: law (26) or Galicki's (32), gains (constant or online scaling
    (31)), controls (29), obstacles, limits, route planning (``route_worker``: where searches
    run; ``ProcessRouteWorker`` for live nodes; the case's ``route.enabled`` switches it) and
    the supervision of the measurements (``supervision``: the live node's parameters);
    ``obstacles``: the scenario's ``ObstacleSet`` when the caller has built it already (the
    case's ``rho``), else it is built here."""
    law = law or law_of(scenario)
    gains = Gains.uniform(law.model, case.lambda_v, case.lambda_l, case.lambda_ll)
    galicki = case.controller == ControllerKind.GALICKI
    controller = GalickiController(law, case.sigma, case.mu, case.alpha) if galicki else None
    scaling = OnlineScaling(gains) if case.online_scaling and not galicki else None
    settings = PlannerSettings(
        control_rate_hz=case.control_rate_hz,
        time_limit_s=case.time_limit_s,
        clip_controls=case.control_limits,
        stop=case.stop,
        tracking=case.tracking,
        route=case.route,
        supervision=supervision,
    )
    planner = Planner(
        law,
        gains,
        dynamics_of(law),
        settings,
        controller=controller,
        scaling=scaling,
        route_worker=route_worker,
    )
    if case.collision_avoidance and scenario.obstacles:
        planner.set_obstacles(
            ObstacleUpdate(
                scenario.obstacles,
                obstacles
                if obstacles is not None
                else obstacle_set(scenario.obstacles, scenario.safety_zone, scenario.delta, case.rho),
                scenario.safety_zone,
            )
        )
    return planner


def build_plant(case: Case, law: PlanningLaw | None = None) -> Plant:
    """The simulated plant of a case: dynamics (8) integrated by the built-in plant (the default
    and the reference) or by MuJoCo (``plant: {engine: mujoco}``), with the disturbance and noise
    of simulation 3 and the same saturation."""
    law = law or law_of("paper")
    options = dict(
        step_s=case.plant_step_s,
        disturbance=Disturbance() if case.disturbance else None,
        noise=SIM3_NOISE if case.noise else None,
        saturate=case.control_limits,
    )
    if case.plant_engine == "mujoco":
        from .sim.mujoco_plant import MujocoPlant  # mujoco is imported only when asked for

        return MujocoPlant(law.model, **options)
    return Plant(law.model, dynamics_of(law), **options)
