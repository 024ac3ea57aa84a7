"""MuJoCo as the plant (``core/sim/mujoco_plant.py``): the same motion as the hand-written plant (8),
the rolling constraints kept, end stops, faults, and the paper scene (sim2) reached in closed loop
with MuJoCo integrating."""

import dataclasses

import numpy as np
import pytest

pytest.importorskip("mujoco")

from mobmanip_planner import bench_mujoco  # noqa: E402
from mobmanip_planner.core import runner  # noqa: E402
from mobmanip_planner.core.assemble import dynamics_of, law_of  # noqa: E402
from mobmanip_planner.core.io.case_sections import PLANT_ENGINES  # noqa: E402
from mobmanip_planner.core.io.scenario import load_scenario  # noqa: E402
from mobmanip_planner.core.assemble import build_plant  # noqa: E402
from mobmanip_planner.core.sim.mujoco_plant import MujocoPlant  # noqa: E402
from mobmanip_planner.core.sim.plant import Disturbance, Plant, PlantInputFault  # noqa: E402

Q0 = np.array([0, 0, np.pi / 2, 0, 0, 0, 0.5, 0.3])  # the paper's q_0


@pytest.fixture(scope="module")
def law():
    return law_of("paper")


def _random_controls(model, count: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    return [0.5 * rng.uniform(model.u_min, model.u_max) for _ in range(count)]


@pytest.mark.parametrize("disturbed", [False, True])
def test_mujoco_plant_moves_as_the_builtin_plant_and_keeps_the_rolling_constraints(law, disturbed):
    model = law.model
    disturbance = Disturbance() if disturbed else None
    engine = MujocoPlant(model, step_s=0.002, disturbance=disturbance)
    reference = Plant(model, dynamics_of(law), step_s=0.002, disturbance=disturbance)
    engine.reset(Q0)
    reference.reset(Q0)
    for u in _random_controls(model, 100):  # 1 s, a new random control every 10 ms
        a, b = engine.step(u, 0.01), reference.step(u, 0.01)
    assert a.t_s == pytest.approx(1.0) and b.t_s == pytest.approx(1.0)
    assert np.max(np.abs(a.q - b.q)) < 1e-8
    assert np.max(np.abs(a.q_dot - b.q_dot)) < 1e-7
    assert np.max(np.abs(a.eta - b.eta)) < 1e-7
    assert np.max(np.abs(a.q_dot)) > 0.1  # it did move
    # A(q) q_dot = 0: MuJoCo has no nonholonomic element, the plant's constraint forces keep it
    assert engine.max_constraint_residual < 1e-8
    A = np.asarray(law.monitor(a.q, a.q_dot)[1], dtype=float)
    assert np.linalg.norm(A) < 1e-8


def test_mujoco_plant_stops_the_arm_at_its_limits_and_refuses_bad_controls(law):
    model = law.model
    plant = MujocoPlant(model, step_s=0.002)
    plant.reset(Q0)
    u = np.zeros(model.n - model.k)
    u[3] = model.u_min[3]  # the prismatic joint into its lower stop (q2 = 0.5 m)
    for _ in range(50):
        state = plant.step(u, 0.01)
    assert state.q[6] == model.q_min[6] and state.q_dot[6] == 0.0 and plant.stop_count > 0
    with pytest.raises(PlantInputFault):
        plant.step([np.nan] * 5, 0.01)
    with pytest.raises(PlantInputFault):
        plant.step([0.0] * 4, 0.01)
    # saturation as the built-in plant: clipped to the limits, the mask says which
    plant.step(np.asarray(model.u_max) * 3, 0.01)
    assert plant.last_clipped.all() and np.array_equal(plant.last_u_applied, model.u_max)


def test_mujoco_plant_reset_and_measure(law):
    scenario = load_scenario(None)
    case = dataclasses.replace(scenario.case("sim3"), plant_engine="mujoco")  # disturbance and noise
    plant = build_plant(case, law)
    assert isinstance(plant, MujocoPlant)
    assert plant.disturbance is not None and plant.noise is not None and plant.step_s == case.plant_step_s
    plant.reset(Q0, t_s=2.0)
    assert plant.t_s == 2.0 and np.array_equal(plant.state.q, Q0) and not plant.state.q_dot.any()
    q, q_dot = plant.measure()
    assert 0 < np.max(np.abs(q - Q0)) < 0.01 and 0 < np.max(np.abs(q_dot)) < 0.05
    assert PLANT_ENGINES == ("builtin", "mujoco")


def test_paper_scene_sim2_reached_in_closed_loop_with_mujoco_integrating(law):
    """run_case with MuJoCo integrating (the case's plant_engine: mujoco): reached,
    the final error and the task time T as with the built-in plant; the bench's figures."""
    runs = bench_mujoco.sim2_against_builtin()
    engine, builtin = runs["mujoco"], runs["builtin"]
    assert builtin.reached, builtin.reason
    assert engine.reached, engine.reason
    assert engine.final_error < 0.005
    assert abs(engine.final_error - builtin.final_error) < 1e-6
    assert abs(engine.final_time - builtin.final_time) <= 0.02
    assert engine.max_constraint_residual < 1e-8
    records = {r["name"]: r for r in bench_mujoco.figures(runs, tiago=False)}
    assert records["mujoco_plant_sim2_final_error_m"]["value"] == engine.final_error
    assert records["mujoco_plant_sim2_T_s"]["value"] == engine.final_time
    assert records["builtin_plant_sim2_T_s"]["value"] == builtin.final_time
    assert all(r["unit"] in ("m", "s", "") for r in records.values())


def test_tiago_reached_in_closed_loop_with_mujoco_integrating():
    """TIAGo's scenario (case sim2) with MuJoCo integrating: reached, the constraints kept (MuJoCo
    reads TIAGo's URDF with its inconsistent arm_1_link inertia made consistent)."""
    from mobmanip_planner.core.base.errors import InputError
    from mobmanip_planner.core.base.paths import config_dir
    from mobmanip_planner.description.resolve import example_robot_data_dir

    try:  # TIAGo's URDF
        example_robot_data_dir()
    except InputError:
        pytest.skip("example-robot-data (TIAGo's URDF) is not installed")

    scenario = load_scenario(config_dir() / "tiago_scenario.yaml")
    summary = runner.run_case(scenario, dataclasses.replace(scenario.case("sim2"), plant_engine="mujoco"))
    assert summary.reached, summary.reason
    assert summary.final_error < 0.005 and summary.max_constraint_residual < 1e-8
