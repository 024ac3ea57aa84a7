"""Benchmark figures of the robot models: dynamics (8) against MuJoCo, the law's cost for TIAGo.

``bench_figures()`` returns the JSON records that ``python -m mobmanip_planner.bench`` prints:

* ``mujoco_dynamics_max_rel_error``: the largest relative difference between the paper robot's
  M(q) and bias forces F(q, q_dot) (8) (hand-written model, friction off) and MuJoCo's
  ``mj_fullM`` / ``qfrc_bias`` for the same URDF, over random states (``core/sim/mujoco_model.py``);
* ``tiago_law_us``: one evaluation of the law (26) for TIAGo (compiled C), microseconds;
  ``tiago_law_build_s``: building (and, on a cold cache, generating and compiling) TIAGo's law.

MuJoCo and example-robot-data are test/benchmark dependencies: without them the figure is
reported as ``NaN`` with a ``note``.
"""

from __future__ import annotations

import time

import numpy as np

#: random states of the MuJoCo comparison (the issue asks for at least 100)
MUJOCO_STATES = 200


def random_states(model, count: int, seed: int = 8):
    """``count`` random (q, q_dot) within the joint limits (unlimited coordinates in [-pi, pi])."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(model.q_min), model.q_min, -np.pi)
    hi = np.where(np.isfinite(model.q_max), model.q_max, np.pi)
    for _ in range(count):
        yield rng.uniform(lo, hi), rng.uniform(-2.0, 2.0, model.n)


def relative_error(ours: np.ndarray, reference: np.ndarray) -> float:
    """max |ours - reference| / max |reference| (the scale of the quantity)."""
    return float(np.max(np.abs(ours - reference)) / max(float(np.max(np.abs(reference))), 1e-300))


def dynamics_against_mujoco(
    model, urdf_text: str, gravity_m_s2: float, states: int = MUJOCO_STATES, seed: int = 8
) -> dict[str, float]:
    """Max relative errors of M(q) and F(q, q_dot) (no friction) of ``model`` against MuJoCo
    built from ``urdf_text``: ``{"mass_matrix": ..., "bias": ..., "states": ...}``."""
    from .core.sim.dynamics import Dynamics
    from .core.sim.mujoco_model import mujoco_robot

    dynamics = Dynamics(model, include_friction=False)
    engine = mujoco_robot(urdf_text, model.joint_names, gravity_m_s2)
    worst_m = worst_b = 0.0
    for q, q_dot in random_states(model, states, seed):
        worst_m = max(worst_m, relative_error(dynamics.mass_matrix(q), engine.mass_matrix(q)))
        worst_b = max(worst_b, relative_error(dynamics.bias(q, q_dot), engine.bias(q, q_dot)))
    return {"mass_matrix": worst_m, "bias": worst_b, "states": states}


def paper_dynamics_against_mujoco(states: int = MUJOCO_STATES) -> dict[str, float]:
    """The hand-written paper robot against MuJoCo reading its generated URDF."""
    from .core.model.paper_robot import GRAVITY_M_S2, PaperRobot
    from .description.paper_urdf import paper_robot_urdf

    robot = PaperRobot()
    return dynamics_against_mujoco(robot, paper_robot_urdf(robot.params), GRAVITY_M_S2, states)


def tiago_law_timing(repeats: int = 2000) -> dict[str, float]:
    """Build TIAGo's law (26) and time one compiled evaluation at its home configuration."""
    from .core.law.planning_law import Gains, PlanningLaw
    from .core.model.robots import home_configuration, robot_model

    start = time.perf_counter()
    model = robot_model("tiago")
    law = PlanningLaw(model)
    build_s = time.perf_counter() - start
    q = home_configuration(model)
    q_dot = np.zeros(model.n)
    gains = Gains.uniform(model, 3.6, 3.0, 1.0)
    goal = np.asarray(law.kinematics(q)[0]) + np.array([1.0, 0.5, 0.1])
    zero3, zero_n = np.zeros(3), np.zeros(model.n)
    args = (q, q_dot, goal, zero3, zero3, gains.lambda_v, gains.lambda_l, gains.lambda_ll, zero_n)
    law.acceleration(*args)
    start = time.perf_counter()
    for _ in range(repeats):
        law.acceleration(*args)
    per_call_us = (time.perf_counter() - start) / repeats * 1e6
    return {"law_us": per_call_us, "build_s": build_s}


def bench_figures() -> list[dict]:
    """The records for ``python -m mobmanip_planner.bench``."""
    records = []
    try:
        result = paper_dynamics_against_mujoco()
        records.append(
            {
                "name": "mujoco_dynamics_max_rel_error",
                "value": max(result["mass_matrix"], result["bias"]),
                "unit": "",
            }
        )
    except ImportError as error:
        records.append(
            {
                "name": "mujoco_dynamics_max_rel_error",
                "value": float("nan"),
                "unit": "",
                "note": f"mujoco not installed ({error})",
            }
        )
    try:
        timing = tiago_law_timing()
        records.append({"name": "tiago_law_us", "value": timing["law_us"], "unit": "us"})
        records.append({"name": "tiago_law_build_s", "value": timing["build_s"], "unit": "s"})
    except Exception as error:  # noqa: BLE001 - example-robot-data missing: report, do not fail the bench
        records.append(
            {
                "name": "tiago_law_us",
                "value": float("nan"),
                "unit": "us",
                "note": f"TIAGo unavailable ({type(error).__name__}: {error})",
            }
        )
    return records


if __name__ == "__main__":
    import json

    for record in bench_figures():
        print(json.dumps(record))
