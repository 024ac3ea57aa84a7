"""Benchmarks of the planner: ``python -m mobmanip_planner.bench [--quick] [--only NAME]``.

Prints one JSON object per line, ``{"name": ..., "value": ..., "unit": ...}`` (value a float;
NaN with an ``"error"`` key when a figure could not be measured). Timings use
``time.perf_counter``; micro-benchmarks report the median (and ``_p90``) of many single calls
after a warm-up. Whole runs are timed once (their loop's wall time is in RunSummary).

Groups (``--only`` selects the groups whose name contains NAME):

``law_free``        one evaluation of law (26), obstacle-free (q_ddot_o = 0)
``law_obstacles``   law (26) including the perturbation (21)-(22) of all collision points and
                    all obstacles of the paper scene (Avoidance call + law call), at a state
                    inside safety zones
``route_search``    one route decision (OMPL) in the paper scene (``bench_planning.py``)
``control_step_during_search``  Planner.step at 100 Hz while route searches run (p50/p99/max)
``plant``           one RK4 plant step (2 ms) and one control period (10 ms)
``control_step``    one full ``Planner.step`` (law in RK4 + controls (29) + status), sim2, moving
``free_run``        the obstacle-free sim2 run, kinematic and with the plant; TOPP-RA ratio
``sim2``            the paper scene's sim2 run (planner + plant); TOPP-RA ratio
``online_scaling``  the paper scene's online_scaling run (planner + plant); TOPP-RA ratio
``clutter_sweep``   20 random cluttered scenes (seed 0), limits, online scaling, disturbance, noise
``robots``          dynamics (8) against MuJoCo; law (26) for TIAGo (``bench_robots.py``)
``cloud``           a 100,000-point cloud to voxel obstacles and their set (``bench_sensing.py``)
``obstacles_scale`` law step p99 with 10, 100, 1,000 and 5,000 obstacles (``bench_obstacles.py``)
``route_scale``     route search p50/p95, paper scene and 10 .. 5,000 obstacles (``bench_route.py``)
``mujoco_plant``    sim2 and TIAGo with MuJoCo integrating, against the built-in plant (``bench_mujoco.py``)
``rooms_sweep``     the six room families (204 scenes) and the 1 vs 2 worker speed-up (``bench_sweep.py``)

TOPP-RA (``toppra``, imported only here): the planned path of a run (its q_ref) is retimed
time-optimally under the same control limits u_min <= u <= u_max with u from (29)
(``Dynamics.controls``); ``*_T_over_topp`` is the run's task time over that optimum.
``--quick`` runs only the micro-benchmarks with fewer repetitions (used by the tests).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import traceback

from . import bench_planning as planning
from .bench_topp import TOPP_GRIDPOINTS, TOPP_WAYPOINTS, time_optimal
from .core import assemble

import numpy as np

#: a state of the paper scene with collision points inside safety zones (platform near
#: cylinder 1, arm raised towards sphere 1)
OBSTACLE_STATE = np.array([0.15, 0.6, 1.0, 0.0, 0.0, 1.1, 0.6, 0.6])


# --- output ------------------------------------------------------------------------------
def emit(name: str, value, unit: str, out=None, **extra) -> None:
    """Print one figure as a JSON line (NaN/inf are printed as JSON NaN/Infinity)."""
    record = {"name": name, "value": float(value), "unit": unit}
    record.update(extra)
    print(json.dumps(record), file=out or sys.stdout, flush=True)


def emit_error(name: str, unit: str, error: BaseException | str, out=None) -> None:
    text = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
    emit(name, float("nan"), unit, out=out, error=text)


def emit_stats(name: str, samples_s: np.ndarray, unit: str, out=None) -> None:
    """Median and p90 of per-call times (seconds) in ``unit`` ('us' or 'ms')."""
    scale = {"us": 1e6, "ms": 1e3, "s": 1.0}[unit]
    samples = np.asarray(samples_s) * scale
    emit(name, np.median(samples), unit, out=out, reps=int(samples.size))
    emit(f"{name}_p90", np.percentile(samples, 90), unit, out=out)


def time_calls(fn, reps: int, warmup: int) -> np.ndarray:
    """Per-call wall times (s) of ``fn()``: ``warmup`` untimed calls, then ``reps`` timed ones."""
    for _ in range(warmup):
        fn()
    samples = np.empty(reps)
    clock = time.perf_counter
    for i in range(reps):
        t0 = clock()
        fn()
        samples[i] = clock() - t0
    return samples


# --- shared objects ----------------------------------------------------------------------
def _core():
    from .core import runner
    from .core.io.scenario import load_scenario

    return runner, load_scenario


def _free_scenario():
    from .core.base.paths import config_dir
    from .core.io.scenario import load_scenario

    return load_scenario(config_dir() / "free_space_scenario.yaml")


def _law_inputs(law, q):
    model = law.model
    n, m, k = model.n, model.m, model.k
    q = np.asarray(q, dtype=float)
    q_dot = np.zeros(n)
    q_dot[3:5] = (1.0, 0.8)  # moving wheels (a nonholonomic-consistent q_dot is not needed here)
    goal = np.array([3.5, 2.0, 1.0])
    zeros_m = np.zeros(m)
    return (q, q_dot, goal, zeros_m, zeros_m, np.full(n - k, 2.2), np.full(n - k, 1.1), np.full(k, 1.0))


# --- groups ------------------------------------------------------------------------------
def bench_law_free(quick: bool, out) -> None:
    runner, _ = _core()
    law = assemble.law_of()
    args = _law_inputs(law, OBSTACLE_STATE)
    zeros = np.zeros(law.model.n)
    samples = time_calls(lambda: law.acceleration(*args, zeros), reps=2000 if quick else 20000, warmup=200)
    emit_stats("law_free_us", samples, "us", out)


def bench_law_obstacles(quick: bool, out) -> None:
    runner, load_scenario = _core()
    from .core.io.scenario import obstacle_set
    from .core.obstacles.avoidance import Avoidance

    law = assemble.law_of()
    scenario = load_scenario()
    case = scenario.case("sim2")
    avoidance = Avoidance(
        law, obstacle_set(scenario.obstacles, scenario.safety_zone, scenario.delta, case.rho)
    )
    args = _law_inputs(law, OBSTACLE_STATE)
    q, q_dot = args[0], args[1]
    points, jac = law.points_and_jacobians(q)
    result = avoidance.obstacles.perturbation(points, jac, q_dot)

    def once():
        q_ddot_o = avoidance(q, q_dot)[0]
        return law.acceleration(*args, q_ddot_o)

    samples = time_calls(once, reps=1000 if quick else 10000, warmup=100)
    emit_stats("law_obstacles_us", samples, "us", out)
    emit("law_obstacles_n_obstacles", len(scenario.obstacles), "count", out)
    emit("law_obstacles_n_collision_points", law.n_collision_points, "count", out)
    try:  # pairs (collision point, obstacle) inside a safety zone: proves the state is a loaded one
        emit("law_obstacles_active_pairs", int(result.n_active), "count", out)
    except Exception as exc:  # noqa: BLE001 - the attribute belongs to code under development
        emit_error("law_obstacles_active_pairs", "count", exc, out)
    emit("law_obstacles_kappa_sum", float(result.kappa_sum), "1", out)
    # breakdown of the Avoidance call (which also returns the min clearance of the points)
    reps = 500 if quick else 5000
    for name, fn in (
        ("law_obstacles_points_jacobians_us", lambda: law.points_and_jacobians(q)),
        ("law_obstacles_perturbation_21_us", lambda: avoidance.obstacles.perturbation(points, jac, q_dot)),
        ("law_obstacles_avoidance_call_us", lambda: avoidance(q, q_dot)),
    ):
        emit_stats(name, time_calls(fn, reps=reps, warmup=50), "us", out)


def bench_plant(quick: bool, out) -> None:
    runner, load_scenario = _core()
    law = assemble.law_of()
    dynamics = assemble.dynamics_of(law)
    scenario = load_scenario()
    case = scenario.case("sim2")
    plant = assemble.build_plant(case, law)
    q0 = np.array(scenario.start_q)
    u = np.asarray(dynamics.controls(q0, np.zeros(law.model.n), np.zeros(law.model.n)), dtype=float)
    u = u + np.array([1.0, 0.5, 0.0, 0.0, 0.0])  # hold the arm, roll the platform gently
    for duration, name in ((0.002, "plant_step_us"), (0.01, "plant_control_period_us")):
        plant.reset(q0)
        samples = time_calls(lambda: plant.step(u, duration), reps=1000 if quick else 5000, warmup=50)
        emit_stats(name, samples, "us", out)


def bench_control_step(quick: bool, out) -> None:
    runner, load_scenario = _core()
    from .core.planning.command import State

    law = assemble.law_of()
    scenario = load_scenario()
    case = scenario.case("sim2")
    planner = assemble.build_planner(scenario, case, law)
    q0 = np.array(scenario.start_q)
    planner.reset(q0)
    planner.set_goal(np.array(scenario.goal), 0.0)
    period = planner.period_s
    reps, warmup = (200, 20) if quick else (1500, 50)
    samples = []
    t = 0.0
    clock = time.perf_counter
    for i in range(reps + warmup):
        q, q_dot = (np.array(x) for x in planner.reference)  # perfect tracking
        t0 = clock()
        command = planner.step(t, q, q_dot)
        dt = clock() - t0
        if i >= warmup and command.state == State.MOVING:
            samples.append(dt)
        if command.state != State.MOVING:
            break
        t += period
    if not samples:
        raise RuntimeError(f"planner left 'moving' at once (state {command.state}: {command.reason})")
    emit_stats("control_step_us", np.array(samples), "us", out)
    emit("control_step_budget_fraction", np.median(samples) / period, "ratio", out)


def _emitter(out):
    return lambda name, value, unit, **extra: emit(name, value, unit, out, **extra)


def _planning(name: str):
    """A bench group of ``bench_planning``'s function ``name`` (its figures emitted to ``out``)."""
    return lambda quick, out: getattr(planning, name)(quick, _emitter(out))


def _figures(module: str, **kwargs):
    """A bench group of the figures of a bench module (:func:`_emit_figures`)."""
    return lambda quick, out: _emit_figures(module, out, **kwargs)


def _emit_figures(module: str, out, **kwargs) -> None:
    """The figures of a bench module with ``figures(**kwargs) -> [{"name", "value", "unit", ...}]``."""
    import importlib

    for record in importlib.import_module(f"mobmanip_planner.{module}").figures(**kwargs):
        record = dict(record)
        emit(record.pop("name"), record.pop("value"), record.pop("unit"), out, **record)


def bench_robots(quick: bool, out) -> None:
    """Dynamics (8) against MuJoCo and TIAGo's law (``bench_robots.py``)."""
    from .bench_robots import bench_figures

    for record in bench_figures():
        record = dict(record)
        emit(record.pop("name"), record.pop("value"), record.pop("unit"), out, **record)


# --- runs and TOPP-RA ----------------------------------------------------------------------
def _run(scenario, case, kinematic: bool = False):
    """Run a case, recording the planned path (q_ref of every step)."""
    runner, _ = _core()
    path = []
    observer = runner.RunObserver(on_step=lambda command, q, q_dot: path.append(np.array(command.q_ref)))
    summary = runner.run_case(scenario, case, observer=observer, kinematic=kinematic)
    return summary, np.array(path)


def _emit_run(prefix: str, summary, out) -> None:
    emit(f"{prefix}_realtime_factor", summary.real_time_factor, "x", out)
    emit(f"{prefix}_task_time_s", summary.final_time, "s", out)
    emit(f"{prefix}_wall_time_s", summary.wall_time_s, "s", out)
    emit(f"{prefix}_reached", 1.0 if summary.reached else 0.0, "bool", out, state=summary.state)
    emit(f"{prefix}_final_error_m", summary.final_error, "m", out)
    emit(f"{prefix}_max_control_ratio", summary.max_control_ratio, "ratio", out)


def _topp_figures(prefix: str, summary, path: np.ndarray, out) -> None:
    try:
        result = time_optimal(path)
    except Exception as exc:  # noqa: BLE001 - report, do not stop the bench
        emit_error(f"{prefix}_T_over_topp", "ratio", exc, out)
        return
    note = (
        {}
        if summary.reached
        else {
            "note": f"run ended '{summary.state}' without reaching the goal: T is its end time, the path "
            "a partial one"
        }
    )
    emit(
        f"{prefix}_topp_time_s",
        result["duration"],
        "s",
        out,
        gridpoints=TOPP_GRIDPOINTS,
        waypoints=TOPP_WAYPOINTS,
        **note,
    )
    emit(
        f"{prefix}_T_over_topp",
        summary.final_time / result["duration"],
        "ratio",
        out,
        reached=bool(summary.reached),
        **note,
    )
    emit(f"{prefix}_topp_max_control_ratio", result["max_control_ratio"], "ratio", out)
    emit(f"{prefix}_topp_path_constraint_residual", result["constraint_residual"], "ratio", out)
    emit(f"{prefix}_topp_compute_ms", result["compute_s"] * 1e3, "ms", out)
    if result["points_dropped"]:  # the end of a failed run (non-finite or blown-up plan)
        emit(f"{prefix}_topp_path_points_dropped", result["points_dropped"], "count", out)


def bench_free_run(quick: bool, out) -> None:
    scenario = _free_scenario()
    case = scenario.case("sim2")
    summary, _ = _run(scenario, case, kinematic=True)
    _emit_run("free_run_kinematic", summary, out)
    summary, path = _run(scenario, case, kinematic=False)
    _emit_run("free_run", summary, out)
    _topp_figures("free_run", summary, path, out)


def _paper_run(name: str, out) -> None:
    _, load_scenario = _core()
    scenario = load_scenario()
    summary, path = _run(scenario, scenario.case(name))
    _emit_run(name, summary, out)
    _topp_figures(name, summary, path, out)


def bench_sim2(quick: bool, out) -> None:
    _paper_run("sim2", out)


def bench_online_scaling(quick: bool, out) -> None:
    _paper_run("online_scaling", out)


#: (group name, function, figure reported as NaN if the group fails, its unit, runs in --quick)
GROUPS = (
    ("law_free", bench_law_free, "law_free_us", "us", True),
    ("law_obstacles", bench_law_obstacles, "law_obstacles_us", "us", True),
    ("route_search", _planning("bench_route_search"), "route_search_ms", "ms", True),
    (
        "control_step_during_search",
        _planning("bench_control_step_during_search"),
        "control_step_during_search_p99_us",
        "us",
        False,
    ),
    ("plant", bench_plant, "plant_step_us", "us", True),
    ("control_step", bench_control_step, "control_step_us", "us", True),
    ("free_run", bench_free_run, "free_run_realtime_factor", "x", False),
    ("sim2", bench_sim2, "sim2_realtime_factor", "x", False),
    ("online_scaling", bench_online_scaling, "online_scaling_realtime_factor", "x", False),
    ("clutter_sweep", _planning("bench_clutter_sweep"), "clutter_sweep_reached_share", "ratio", False),
    ("robots", bench_robots, "mujoco_dynamics_max_rel_error", "", False),
    ("cloud", _figures("bench_sensing"), "cloud_to_obstacles_ms_p95", "ms", False),
    ("obstacles_scale", _figures("bench_obstacles"), "law_step_p99_us_obstacles_5000", "us", False),
    ("route_scale", _figures("bench_route", emit=lambda *a, **k: None), "route_search_ms_p95", "ms", False),
    ("mujoco_plant", _figures("bench_mujoco"), "mujoco_plant_sim2_final_error_m", "m", False),
    ("rooms_sweep", _figures("bench_sweep"), "rooms_sweep_reached_share", "ratio", False),
)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m mobmanip_planner.bench", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--quick", action="store_true", help="micro-benchmarks only, fewer repetitions")
    parser.add_argument(
        "--only",
        metavar="NAME",
        help="run only the groups whose name contains NAME: " + ", ".join(g[0] for g in GROUPS),
    )
    args = parser.parse_args(argv)
    out = sys.stdout
    selected = [
        g
        for g in GROUPS
        if (args.only is None or args.only in g[0] or g[0] in args.only) and (g[4] or not args.quick)
    ]
    if not selected:
        parser.error(f"no benchmark group matches {args.only!r}")
    start = time.perf_counter()
    for name, fn, figure, unit, _ in selected:
        try:
            fn(args.quick, out)
        except Exception as exc:  # noqa: BLE001 - one failed figure never stops the bench
            traceback.print_exc(file=sys.stderr)
            emit_error(figure, unit, exc, out)
    emit("bench_total_s", time.perf_counter() - start, "s", out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
