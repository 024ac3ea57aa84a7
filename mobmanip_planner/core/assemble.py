"""The factories: a scenario's case -> the law, the planner with its strategies, the plant.

The one place where core objects are put together; the offline runner (``runner.py``) and the
ROS nodes both build through it, so an offline run and a live run use the same objects.
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

from .io.scenario import Case, Scenario, obstacle_set
from .law.planning_law import Gains, PlanningLaw
from .model.paper_robot import PaperRobot
from .model.robots import robot_model
from .planning.galicki import GalickiController
from .planning.planner import Planner
from .planning.route_worker import InlineRouteWorker
from .planning.settings import RouteSettings, StopCriterion, TrackingGains
from .planning.scaling import OnlineScaling
from .sim.dynamics import Dynamics
from .sim.plant import Disturbance, MeasurementNoise, Plant

__all__ = [
    "paper_robot_law",
    "robot_law",
    "law_of",
    "dynamics_of",
    "build_planner",
    "build_plant",
    "obstacle_set",
    "SIM3_NOISE",
]


@lru_cache(maxsize=None)
def paper_robot_law() -> PlanningLaw:
    """The paper robot's compiled law (built once per process; C code cached on disk)."""
    return PlanningLaw(PaperRobot())


@lru_cache(maxsize=None)
def robot_law(robot: str = "paper") -> PlanningLaw:
    """The compiled law of a robot by name (``paper``, ``tiago``, a robot file in
    ``config/robots/``) or robot-file path; built once per process."""
    if robot == "paper":
        return paper_robot_law()
    return PlanningLaw(robot_model(robot))


def law_of(scenario: Scenario) -> PlanningLaw:
    """The compiled law of a scenario's robot (top-level key ``robot``, default the paper's)."""
    return robot_law(str(getattr(scenario, "robot", "paper") or "paper"))


@lru_cache(maxsize=None)
def dynamics_of(law: PlanningLaw) -> Dynamics:
    """The compiled dynamics (8) of a law's robot (built once per process)."""
    return Dynamics(law.model)


#: measurement noise of simulation 3 (the paper gives none): 1 mm / 1 mrad, 5 mm/s / 5 mrad/s
SIM3_NOISE = MeasurementNoise(position_std=1e-3, velocity_std=5e-3, seed=3)


def build_planner(
    scenario: Scenario, case: Case, law: PlanningLaw | None = None, route_worker=InlineRouteWorker
) -> Planner:
    """The planner of a case: law (26) or Galicki's (32), gains (constant or online scaling
    (31)), controls (29), obstacles, limits, route planning (``route_worker``: where searches
    run; ``ProcessRouteWorker`` for live nodes)."""
    law = law or paper_robot_law()
    gains = Gains.uniform(law.model, case.lambda_v, case.lambda_l, case.lambda_ll)
    controller = (
        GalickiController(law, case.sigma, case.mu, case.alpha) if case.controller == "galicki" else None
    )
    scaling = OnlineScaling(gains) if case.online_scaling and controller is None else None
    route = getattr(case, "route", RouteSettings())
    if not case.global_layer:
        route = replace(route, enabled=False)
    planner = Planner(
        law,
        gains,
        dynamics=dynamics_of(law),
        control_rate_hz=case.control_rate_hz,
        time_limit_s=case.time_limit_s,
        clip_controls=case.control_limits,
        stop=getattr(case, "stop", StopCriterion()),
        tracking=getattr(case, "tracking", TrackingGains()),
        route=route,
        controller=controller,
        scaling=scaling,
        route_worker=route_worker,
    )
    if case.collision_avoidance and scenario.obstacles:
        planner.set_obstacles(
            scenario.obstacles,
            obstacle_set(scenario.obstacles, scenario.safety_zone, scenario.delta, case.rho),
            scenario.safety_zone,
        )
    return planner


def build_plant(case: Case, law: PlanningLaw | None = None) -> Plant:
    """The simulated plant of a case: dynamics (8), disturbance and noise of simulation 3."""
    law = law or paper_robot_law()
    return Plant(
        law.model,
        dynamics_of(law),
        step_s=case.plant_step_s,
        disturbance=Disturbance() if case.disturbance else None,
        noise=SIM3_NOISE if case.noise else None,
        saturate=case.control_limits,
    )
