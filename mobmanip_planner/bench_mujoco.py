"""Benchmark figures of MuJoCo as the plant (``core/sim/mujoco_plant.py``) against the built-in plant.

``figures()`` returns the JSON records that ``python -m mobmanip_planner.bench`` prints: the paper
scene (sim2) run offline in closed loop twice, once with the hand-written plant (8) integrating and
once with MuJoCo (``core/runner.py``'s ``run_case`` with the case's ``plant_engine`` set to ``mujoco``):

* ``mujoco_plant_sim2_final_error_m``: |f(q(T)) - P_f| of the MuJoCo run (m);
* ``mujoco_plant_sim2_T_s`` and ``builtin_plant_sim2_T_s``: the task time T of each run (s);
* ``builtin_plant_sim2_final_error_m``: the built-in run's final error (m);
* ``mujoco_plant_sim2_final_error_difference_m``: |difference| of the two final errors (m);
* ``mujoco_plant_sim2_max_constraint_residual``: max |A(q) q_dot| of the MuJoCo run;
* ``mujoco_plant_sim2_reached``: 1 when the MuJoCo run reached the goal, else 0;
* ``mujoco_plant_sim2_wall_s`` and ``builtin_plant_sim2_wall_s``: wall time of each run (s);
* ``mujoco_plant_tiago_final_error_m``, ``mujoco_plant_tiago_T_s`` and their ``builtin_`` twins:
  the same for TIAGo's scenario (``config/tiago_scenario.yaml``, case sim2). MuJoCo refuses
  TIAGo's ``arm_1_link`` inertia (it violates A + B >= C): MuJoCo's copy has it made consistent
  (``core.sim.mujoco_model.consistent_inertias``), a small mismatch the closed loop absorbs.

Without ``mujoco`` the figures are ``NaN`` with a ``note``. ``python -m mobmanip_planner.bench_mujoco``
prints them alone.
"""

from __future__ import annotations

import dataclasses
import math


def sim2_against_builtin(case_name: str = "sim2", scenario_path=None) -> dict:
    """The two offline runs of a scenario's case (default: the paper scene's sim2):
    ``{"builtin": summary, "mujoco": summary}``."""
    from .core.assemble import law_of
    from .core.io.scenario import load_scenario
    from .core.runner import run_case

    scenario = load_scenario(scenario_path)
    case = scenario.case(case_name)
    law = law_of(scenario)
    builtin = run_case(scenario, case, law=law)
    engine = run_case(scenario, dataclasses.replace(case, plant_engine="mujoco"), law=law)
    return {"builtin": builtin, "mujoco": engine}


def figures(runs: dict | None = None, tiago: bool = True) -> list[dict]:
    """The records (``name``, ``value``, ``unit``) for the bench (``runs``: those of
    :func:`sim2_against_builtin`, run here when not given; ``tiago``: also TIAGo's scenario)."""
    try:
        import mujoco  # noqa: F401
    except ImportError as error:
        return [
            {
                "name": "mujoco_plant_sim2_final_error_m",
                "value": math.nan,
                "unit": "m",
                "note": f"mujoco not installed ({error})",
            }
        ]
    runs = runs or sim2_against_builtin()
    m, b = runs["mujoco"], runs["builtin"]
    records = [
        {"name": "mujoco_plant_sim2_final_error_m", "value": m.final_error, "unit": "m", "state": m.state},
        {"name": "builtin_plant_sim2_final_error_m", "value": b.final_error, "unit": "m", "state": b.state},
        {
            "name": "mujoco_plant_sim2_final_error_difference_m",
            "value": abs(m.final_error - b.final_error),
            "unit": "m",
        },
        {"name": "mujoco_plant_sim2_T_s", "value": m.final_time, "unit": "s"},
        {"name": "builtin_plant_sim2_T_s", "value": b.final_time, "unit": "s"},
        {"name": "mujoco_plant_sim2_max_constraint_residual", "value": m.max_constraint_residual, "unit": ""},
        {"name": "mujoco_plant_sim2_reached", "value": float(m.reached), "unit": ""},
        {"name": "mujoco_plant_sim2_wall_s", "value": m.wall_time_s, "unit": "s"},
        {"name": "builtin_plant_sim2_wall_s", "value": b.wall_time_s, "unit": "s"},
    ]
    if tiago:
        try:
            from .core.base.paths import config_dir

            both = sim2_against_builtin("sim2", config_dir() / "tiago_scenario.yaml")
        except Exception as error:  # noqa: BLE001 - TIAGo's URDF missing: report, do not fail the bench
            records.append(
                {
                    "name": "mujoco_plant_tiago_final_error_m",
                    "value": math.nan,
                    "unit": "m",
                    "note": f"TIAGo unavailable ({type(error).__name__}: {error})",
                }
            )
            return records
        for engine, summary in (("mujoco", both["mujoco"]), ("builtin", both["builtin"])):
            records.append(
                {
                    "name": f"{engine}_plant_tiago_final_error_m",
                    "value": summary.final_error,
                    "unit": "m",
                    "state": summary.state,
                }
            )
            records.append({"name": f"{engine}_plant_tiago_T_s", "value": summary.final_time, "unit": "s"})
    return records


if __name__ == "__main__":
    import json

    for record in figures():
        print(json.dumps(record))
