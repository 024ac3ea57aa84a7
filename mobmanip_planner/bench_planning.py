"""Benchmark groups of the planning layer (``python -m mobmanip_planner.bench``).

* ``route_search``: one route decision on the paper's scene (``route_search.plan_route``),
  inline, its time and route length.
* ``control_step_during_search``: ``Planner.step`` at 100 Hz in wall time while route searches
  run in the worker process, as in the live node: p50, p99 and max of the step (wall time, and
  the control thread's own CPU time: the difference is time it waited for a CPU), the periods
  overrun, and the searches' own time. The step never waits for a search.
* ``clutter_sweep``: random cluttered scenes (``core/io/random_scenes.py``, fixed seed) run with
  control limits, online scaling, the disturbance and the noise of simulation 3; a scene counts
  as reached only when the run says so *and* the true final error is <= 1 cm, no collision
  point entered an obstacle and every commanded control stayed within its limits. A run that
  claims success without meeting these is a false success. Any exception fails the figure.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from .bench_route import paper_request
from .core import assemble
from .core.io.random_scenes import random_scenes
from .core.io.scenario import load_scenario
from .core.planning.route_search import path_length_m, plan_route
from .core.planning.route_worker import ProcessRouteWorker
from .core.runner import run_case
from .ros.control_loop import realtime_thread

#: the control thread's SCHED_FIFO priority, as the planner node runs it (its default
#: ``realtime_priority``) where the system permits; the figures say which policy it got
CONTROL_PRIORITY = 20

#: the sweep's scenes and seed (the issue asks for at least 20, fixed)
CLUTTER_SCENES = 20
CLUTTER_SEED = 0
#: what counts as reached in the sweep
REACHED_ERROR_M = 0.01


def bench_route_search(quick: bool, emit) -> None:
    request = paper_request()
    times, lengths = [], []
    for _ in range(2 if quick else 5):
        started = time.perf_counter()
        route = plan_route(request)
        times.append(time.perf_counter() - started)
        if route.kind != "route":
            raise RuntimeError(f"the paper scene gave '{route.kind}': {route.reason}")
        lengths.append(path_length_m(route.platform_path))
    emit("route_search_ms", 1e3 * float(np.median(times)), "ms", reps=len(times))
    emit("route_search_ms_max", 1e3 * float(np.max(times)), "ms")
    emit("route_platform_length_m", float(np.median(lengths)), "m")


def bench_control_step_during_search(quick: bool, emit) -> None:
    """The planner (its own route worker process, as in the node) steps at 100 Hz in wall time
    along the paper scene's route while a second worker process searches routes without pause;
    the stepping thread is scheduled as the node's control thread (``CONTROL_PRIORITY``)."""
    import os

    law = assemble.law_of()
    scene = load_scenario()
    planner = assemble.build_planner(scene, scene.case("sim2"), law, route_worker=ProcessRouteWorker)
    load = ProcessRouteWorker()
    try:
        request = paper_request()
        planner.reset(np.array(scene.start_q))
        planner.set_goal(np.array(scene.goal), 0.0)
        period = planner.period_s
        policy = realtime_thread(CONTROL_PRIORITY)  # processes started from here on run ordinary
        steps, cpu, searches, search_started, late = [], [], [], None, 0
        start = next_tick = time.perf_counter()
        while time.perf_counter() - start < (3.0 if quick else 10.0):
            if not load.busy:  # a search runs all the time
                if search_started is not None and load.poll() is not None:
                    searches.append(time.perf_counter() - search_started)
                search_started = time.perf_counter()
                load.submit(request)
            q_ref, q_dot_ref = (np.array(x) for x in planner.reference)  # perfect tracking
            t0, c0 = time.perf_counter(), time.thread_time()
            planner.step(t0 - start, q_ref, q_dot_ref)
            steps.append(time.perf_counter() - t0)
            cpu.append(time.thread_time() - c0)  # the step's own work, without preemption
            next_tick += period
            pause = next_tick - time.perf_counter()
            if pause > 0:
                time.sleep(pause)
            else:
                late += 1
        if not searches:
            raise RuntimeError("no route search finished in the worker during the measurement")
        steps = np.array(steps) * 1e6
        emit(
            "control_step_during_search_p50_us",
            float(np.percentile(steps, 50)),
            "us",
            reps=int(steps.size),
            policy=policy,
        )
        emit("control_step_during_search_p99_us", float(np.percentile(steps, 99)), "us")
        emit("control_step_during_search_max_us", float(np.max(steps)), "us")
        emit("control_step_periods_overrun", float(late), "count")
        cpu = np.array(cpu) * 1e6  # wall minus this: time the thread waited for a CPU
        emit("control_step_during_search_cpu_p99_us", float(np.percentile(cpu, 99)), "us")
        emit("control_step_during_search_cpu_max_us", float(np.max(cpu)), "us")
        emit("route_search_in_worker_ms", 1e3 * float(np.median(searches)), "ms", searches=len(searches))
    finally:
        if hasattr(os, "sched_setscheduler"):
            try:
                os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
            except OSError:
                pass
        planner.close()
        load.close()


def sweep_case(scene):
    """The sweep's case: online scaling within the control limits, disturbance and noise."""
    return replace(scene.case("online_scaling"), disturbance=True, noise=True, time_limit_s=90.0)


def judged(summary) -> tuple[bool, bool]:
    """(reached as measured, false success): from the run's true state, not its word."""
    measured = (
        summary.final_error <= REACHED_ERROR_M
        and summary.min_clearance > 0.0
        and summary.max_control_ratio <= 1.0 + 1e-9
        and summary.max_joint_limit_violation <= 1e-6
    )
    return summary.reached and measured, summary.reached and not measured


def bench_clutter_sweep(quick: bool, emit) -> None:
    scenes = random_scenes(4 if quick else CLUTTER_SCENES, seed=CLUTTER_SEED)
    reached, false_successes, times, clearances = 0, 0, [], []
    for scene in scenes:
        summary = run_case(scene, sweep_case(scene))
        ok, false = judged(summary)
        reached += ok
        false_successes += false
        clearances.append(summary.min_clearance)
        if ok:
            times.append(summary.final_time)
    emit("clutter_sweep_scenes", float(len(scenes)), "count", seed=CLUTTER_SEED)
    emit("clutter_sweep_reached_share", reached / len(scenes), "ratio")
    emit("clutter_sweep_false_successes", float(false_successes), "count")
    emit("clutter_sweep_median_T_s", float(np.median(times)) if times else float("nan"), "s")
    emit("clutter_sweep_min_clearance_m", float(np.min(clearances)), "m")
