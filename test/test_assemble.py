"""core/assemble.py: each case of the paper's scenario is built with the strategies it names."""

from dataclasses import replace

import numpy as np
import pytest

from mobmanip_planner.core import assemble
from mobmanip_planner.core.assemble import SIM3_NOISE, build_planner, build_plant, dynamics_of, law_of
from mobmanip_planner.core.io.scenario import load_scenario
from mobmanip_planner.core.planning.galicki import GalickiController
from mobmanip_planner.core.planning.law_controller import LawController
from mobmanip_planner.core.planning.route_worker import InlineRouteWorker
from mobmanip_planner.core.planning.scaling import OnlineScaling
from mobmanip_planner.core.planning.settings import RouteSettings, StopCriterion, TrackingGains
from mobmanip_planner.core.sim.plant import Disturbance

#: case -> (controller, online scaling, route planning, obstacles avoided), from paper_scenario.yaml
EXPECTED = {
    "sim1": (LawController, False, True, True),
    "sim2": (LawController, False, True, True),
    "sim3": (LawController, False, True, True),
    "sim1_no_avoidance": (LawController, False, False, False),
    "galicki": (GalickiController, False, True, True),
    "online_scaling": (LawController, True, True, True),
}


@pytest.fixture(scope="module")
def paper(config_dir):
    return load_scenario(config_dir / "paper_scenario.yaml")


@pytest.fixture
def built(paper):
    planners = []

    def build(case, **options):
        planner = build_planner(paper, case, **options)
        planners.append(planner)
        return planner

    yield build
    for planner in planners:
        planner.close()


def test_the_law_and_the_dynamics_are_built_once(law):
    assert law_of() is law_of("paper") is law
    assert dynamics_of(law) is dynamics_of(law)
    assert dynamics_of(law).model is law.model


def test_the_law_of_a_scenario_is_that_of_its_robot(paper, law, monkeypatch):
    assert law_of(paper) is law_of("paper") is law
    asked = []
    monkeypatch.setattr(assemble, "_robot_law", lambda robot: asked.append(robot) or "law of " + robot)
    assert law_of(replace(paper, robot="tiago")) == "law of tiago"
    assert law_of(replace(paper, robot="")) == "law of paper"  # default: the paper's robot
    assert law_of("tiago") == "law of tiago"
    assert asked == ["tiago", "paper", "tiago"]


def test_every_case_of_the_paper_scenario_is_listed(paper):
    assert set(paper.cases) == set(EXPECTED)


@pytest.mark.parametrize("name", list(EXPECTED))
def test_build_planner_gives_the_strategies_of_the_case(paper, built, law, name):
    controller, scaling, route, avoided = EXPECTED[name]
    case = paper.case(name)
    planner = built(case)
    assert type(planner.controller) is controller
    assert isinstance(planner.scaling, OnlineScaling) if scaling else planner.scaling is None
    worker = planner.route.worker
    assert isinstance(worker, InlineRouteWorker) if route else worker is None
    assert planner.route.obstacles == (paper.obstacles if avoided else ())
    assert planner.law is law and planner.dynamics is dynamics_of(law)
    np.testing.assert_array_equal(planner.gains.lambda_v, np.full(5, case.lambda_v))
    np.testing.assert_array_equal(planner.gains.lambda_l, np.full(5, case.lambda_l))
    np.testing.assert_array_equal(planner.gains.lambda_ll, np.full(3, case.lambda_ll))
    assert planner.settings.clip_controls == case.control_limits
    assert planner.period_s == pytest.approx(1.0 / case.control_rate_hz)
    assert planner.settings.time_limit_s == case.time_limit_s


def test_galicki_takes_the_case_coefficients_and_ignores_online_scaling(paper, built):
    case = replace(paper.case("galicki"), sigma=0.5, online_scaling=True)
    planner = built(case)
    assert isinstance(planner.controller, GalickiController) and planner.scaling is None
    # (32) is linear in sigma: the same V_c, q_dot scaled by 0.5 / 0.23
    q0 = np.array(paper.start_q)
    q_dot, V = planner.controller.velocity(q0, np.array(paper.goal), np.zeros(8), 0.0)
    q_dot_paper, V_paper = built(paper.case("galicki")).controller.velocity(
        q0, np.array(paper.goal), np.zeros(8), 0.0
    )
    assert V == pytest.approx(V_paper)
    np.testing.assert_allclose(q_dot, q_dot_paper * 0.5 / 0.23, rtol=1e-12)


def test_online_scaling_ceiling_is_the_case_gains(paper, built):
    planner = built(paper.case("online_scaling"))
    np.testing.assert_array_equal(planner.scaling.nominal.lambda_v, np.full(5, 3.6))
    np.testing.assert_array_equal(planner.scaling.nominal.lambda_l, np.full(5, 3.0))


def test_sections_and_the_route_worker_reach_the_planner(paper, built):
    stop, tracking = StopCriterion(dwell_s=0.5), TrackingGains(kp=300.0)
    case = replace(paper.case("sim2"), stop=stop, tracking=tracking, route=RouteSettings(max_routes=5))
    made = []

    class Worker(InlineRouteWorker):
        def __init__(self):
            super().__init__()
            made.append(self)

    planner = built(case, route_worker=Worker)
    settings = planner.settings
    assert settings.stop is stop and settings.tracking is tracking and settings.route.max_routes == 5
    assert made == [planner.route.worker]
    # the flat switch global_layer turns the route off whatever the section says
    off = built(replace(case, global_layer=False, route=RouteSettings(enabled=True)))
    assert off.route.worker is None and off.settings.route.enabled is False


def test_obstacles_ignored_without_collision_avoidance(paper, built):
    planner = built(replace(paper.case("sim1"), collision_avoidance=False))
    assert planner.route.obstacles == () and planner.route.worker is not None
    assert planner.push.avoidance is None


@pytest.mark.parametrize(
    "name, disturbed, noisy, saturated",
    [("sim1", False, False, False), ("sim2", False, False, True), ("sim3", True, True, True)],
)
def test_build_plant_honours_disturbance_noise_and_limits(paper, law, name, disturbed, noisy, saturated):
    case = paper.case(name)
    plant = build_plant(case)
    assert isinstance(plant.disturbance, Disturbance) if disturbed else plant.disturbance is None
    assert plant.noise is (SIM3_NOISE if noisy else None)
    assert plant.saturate is saturated and plant.step_s == case.plant_step_s
    assert plant.dynamics is dynamics_of(law)


def test_sim3_plant_measures_with_1_mm_and_5_mm_s_noise(paper):
    plant = build_plant(paper.case("sim3"))
    plant.reset(np.array(paper.start_q))
    q_true, q_dot_true = plant.state.q.copy(), plant.state.q_dot.copy()
    samples = [plant.measure() for _ in range(400)]
    q_noise = np.array([q for q, _ in samples]) - q_true
    q_dot_noise = np.array([v for _, v in samples]) - q_dot_true
    assert np.std(q_noise) == pytest.approx(1e-3, rel=0.1)
    assert np.std(q_dot_noise) == pytest.approx(5e-3, rel=0.1)
    assert abs(np.mean(q_noise)) < 2e-4
    # without noise the measurement is the true state
    quiet = build_plant(paper.case("sim2"))
    quiet.reset(np.array(paper.start_q))
    np.testing.assert_array_equal(quiet.measure()[0], quiet.state.q)


def test_disturbance_moves_the_plant_off_the_undisturbed_motion(paper):
    q0 = np.array(paper.start_q)
    plants = [build_plant(paper.case(name)) for name in ("sim2", "sim3")]
    for plant in plants:
        plant.reset(q0)
        for _ in range(10):
            plant.step(np.zeros(5), 0.01)
    calm, disturbed = (p.state.q for p in plants)
    assert np.linalg.norm(disturbed - calm) > 1e-5


def test_obstacle_set_is_reexported(paper):
    obstacles = assemble.obstacle_set(paper.obstacles, paper.safety_zone, paper.delta, 3000.0)
    assert len(obstacles) == len(paper.obstacles) == 6
