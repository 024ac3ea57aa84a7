"""Batches of offline runs: the engine of ``mobmanip-sweep`` and of the gain search (Sec. 3.3).

A :class:`Job` is one offline run (``runner.run_case``) of a scenario (a :class:`Scenario`, a
scenario mapping, or a file path, read in the worker) with a case (a :class:`Case` or a case
name). :func:`run_jobs` runs a list of jobs inline, in a process pool (start method ``spawn``
by default: CasADi's and the ROS wheels' state does not survive ``fork`` well) or on Ray, and
returns one row (a JSON-ready dict) per job, sorted by the jobs' keys, so the rows are the same
whatever the number of workers. A run that raises is a row with state ``error`` and the message,
never dropped; a scene whose obstacle type this build cannot read yet (``box``) is ``skipped``.

A row: the job's ``info``, then ``case``, ``state``, ``reason``, ``reached`` (the run's claim),
``false_success`` (claimed, but the true final error > 1 cm, a clearance <= 0, a control beyond
its limits or a joint limit exceeded), ``final_time``, ``final_error``, ``min_clearance``,
``max_control_ratio``, ``max_planned_control_ratio``, ``max_joint_limit_violation``, ``steps``,
``events``. No wall-clock figure enters a row (they would differ between runs).
"""

from __future__ import annotations

import math
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .runner import run_case

#: true final error beyond this is no success (m)
REACHED_ERROR_M = 0.01
#: the pool's default start method (``fork`` is refused for the reason in the module text)
START_METHOD = "spawn"
RAY_HINT = "pip install 'mobmanip_planner[ray]' (Ray 2.61)"


@dataclass(frozen=True)
class Job:
    key: tuple  #: orders the rows (e.g. (family, index, case))
    scenario: Any  #: Scenario, scenario mapping or path of a scenario file
    case: Any  #: Case, or the name of one of the scenario's cases
    kinematic: bool = False  #: perfect tracking instead of the plant (``run_case``)
    info: dict = field(default_factory=dict)  #: copied to the front of the row
    overrides: dict = field(default_factory=dict)  #: ``dataclasses.replace`` of the case
    law: Any = None  #: a law object (inline runs only: it does not travel to workers)


def available_cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover (not Linux)
        return max(1, os.cpu_count() or 1)


def _finite(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _unsupported(data) -> str:
    if isinstance(data, dict) and any(o.get("type") == "box" for o in data.get("obstacles") or []):
        from .io.scenario import OBSTACLE_KEYS

        if "box" not in OBSTACLE_KEYS:
            return "obstacle type 'box' is not read by core/io/scenario.py in this build"
    return ""


def _scenario_of(job: Job):
    from .io.scenario import Scenario, load_scenario, parse_scenario

    if isinstance(job.scenario, Scenario):
        return job.scenario
    if isinstance(job.scenario, dict):
        return parse_scenario(job.scenario, source=str(job.info.get("scene", "<sweep scene>")))
    return load_scenario(Path(job.scenario))


def case_of(scenario, case):
    """The case of a job: a Case as given; a name from the scenario; ``sweep`` when the scenario
    has none: its ``online_scaling`` case (or the built-in one) with the disturbance, the noise
    and a 90 s time limit (the settings of the bench's sweeps)."""
    from dataclasses import replace

    from .io.case import BUILTIN_CASES, Case

    if isinstance(case, Case):
        return case
    if case == "sweep" and "sweep" not in scenario.cases:
        base = scenario.cases.get("online_scaling") or Case(
            name="online_scaling", **BUILTIN_CASES["online_scaling"]
        )
        return replace(base, name="sweep", disturbance=True, noise=True, time_limit_s=90.0)
    return scenario.case(case)


def judged(summary) -> tuple[bool, bool]:
    """(reached as measured, false success): from the run's true state, not its word."""
    error = getattr(summary, "final_error", math.nan)
    clearance = getattr(summary, "min_clearance", math.nan)
    measured = (
        error is not None
        and error <= REACHED_ERROR_M
        and (clearance is None or not math.isfinite(clearance) or clearance > 0.0)
        and getattr(summary, "max_control_ratio", 0.0) <= 1.0 + 1e-9
        and getattr(summary, "max_joint_limit_violation", 0.0) <= 1e-6
    )
    return bool(summary.reached and measured), bool(summary.reached and not measured)


def _row(job: Job, case_name: str, **values) -> dict:
    row = {**job.info, "case": case_name, "state": "error", "reason": "", "reached": False}
    row["false_success"] = False
    row.update(values)
    return row


def run_job(job: Job) -> dict:
    """One row; never raises (an exception is a row with state ``error``)."""
    case_name = job.case if isinstance(job.case, str) else getattr(job.case, "name", str(job.case))
    skip = _unsupported(job.scenario)
    if skip:
        return _row(job, case_name, state="skipped", reason=skip)
    try:
        from dataclasses import replace

        scenario = _scenario_of(job)
        case = case_of(scenario, job.case)
        if job.overrides:
            case = replace(case, **job.overrides)
        summary = run_case(scenario, case, law=job.law, kinematic=job.kinematic)
        get = lambda key, default=math.nan: getattr(summary, key, default)  # noqa: E731
        _, false = judged(summary)
        return _row(
            job,
            case.name,
            state=str(get("state", "reached" if summary.reached else "stuck")),
            reason=str(get("reason", "")),
            reached=bool(summary.reached),
            false_success=false,
            **{
                key: _finite(float(get(key)))
                for key in (
                    "final_time",
                    "final_error",
                    "min_clearance",
                    "max_control_ratio",
                    "max_planned_control_ratio",
                    "max_joint_limit_violation",
                )
            },
            steps=int(get("steps", 0)),
            events=len(get("events", ())),
        )
    except Exception as exc:  # noqa: BLE001 - a run that raises is a row, never dropped
        return _row(job, case_name, state="error", reason=f"{type(exc).__name__}: {exc}")


def _progress(total: int, show: bool, desc: str):
    from tqdm import tqdm

    return tqdm(total=total, disable=not show, file=sys.stderr, desc=desc, unit="run", dynamic_ncols=True)


def run_jobs(
    jobs,
    workers: int | None = None,
    ray_address: str | None = None,
    progress: bool = False,
    start_method: str = START_METHOD,
    desc: str = "sweep",
    pool: "Pool | None" = None,
) -> list[dict]:
    """Rows of ``jobs`` sorted by their keys (see the module text). ``workers``: processes
    (default: all cores; 1 runs inline); ``ray_address``: run on Ray instead (``auto``, an
    address, or ``local`` for a local cluster; an already initialised Ray is used as it is);
    ``pool``: a :class:`Pool` of warm workers to use instead of a new one."""
    jobs = list(jobs)
    keys = [job.key for job in jobs]
    if len(set(keys)) != len(keys):
        raise ValueError("the jobs' keys must be distinct (they order the rows)")
    workers = available_cores() if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    if (ray_address is not None or workers > 1 or pool is not None) and any(
        job.law is not None for job in jobs
    ):
        raise ValueError("a job's law object runs inline only (workers = 1, no Ray)")
    with _progress(len(jobs), progress, desc) as bar:
        if ray_address is not None:
            rows = _run_ray(jobs, ray_address, bar)
        elif pool is not None:
            rows = pool.run(jobs, bar)
        elif workers == 1 or len(jobs) <= 1:
            rows = []
            for job in jobs:
                rows.append(run_job(job))
                bar.update()
        else:
            rows = _run_pool(jobs, min(workers, len(jobs)), start_method, bar)
    order = sorted(range(len(jobs)), key=lambda i: keys[i])
    return [rows[i] for i in order]


def _warm_worker() -> None:
    """A worker's start: the imports and the paper robot's compiled law, before any job."""
    from .assemble import law_of

    law_of("paper")


def _wait(seconds: float) -> int:
    time.sleep(seconds)
    return os.getpid()


class Pool:
    """A process pool of warm workers for several batches (``with Pool(2) as pool:
    pool.warm(); pool.run(jobs)``): what ``run_jobs`` uses once per call."""

    def __init__(self, workers: int, start_method: str = START_METHOD):
        self.workers = int(workers)
        context = multiprocessing.get_context(start_method)
        self.executor = ProcessPoolExecutor(self.workers, mp_context=context, initializer=_warm_worker)

    def warm(self) -> None:
        """Start every worker (and let it build its law) now, not in the first batch."""
        list(self.executor.map(_wait, [0.5] * self.workers))

    def run(self, jobs, bar=None) -> list[dict]:
        """Rows in the order of ``jobs``."""
        rows: list[dict | None] = [None] * len(jobs)
        futures = {self.executor.submit(run_job, job): i for i, job in enumerate(jobs)}
        for future in as_completed(futures):
            i = futures[future]
            try:
                rows[i] = future.result()
            except Exception as exc:  # noqa: BLE001 - the worker died: still a row
                job = jobs[i]
                rows[i] = _row(job, str(getattr(job.case, "name", job.case)), reason=f"worker: {exc!r}")
            if bar is not None:
                bar.update()
        return rows

    def close(self) -> None:
        self.executor.shutdown(wait=True, cancel_futures=True)

    def __enter__(self) -> "Pool":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _run_pool(jobs, workers: int, start_method: str, bar) -> list[dict]:
    with Pool(workers, start_method) as pool:
        return pool.run(jobs, bar)


def _run_ray(jobs, address: str, bar) -> list[dict]:
    try:
        import ray
    except ImportError:
        raise RuntimeError(f"--ray needs Ray, which is not installed: {RAY_HINT}") from None
    if not ray.is_initialized():
        try:
            ray.init(address=None if address == "local" else address, log_to_driver=False)
        except Exception as exc:  # noqa: BLE001 - e.g. no cluster at that address
            raise RuntimeError(
                f"Ray: cannot start or join {address!r}: {type(exc).__name__}: {exc}"
            ) from None
    remote = ray.remote(num_cpus=1)(run_job)
    refs = {remote.remote(job): i for i, job in enumerate(jobs)}
    rows: list[dict | None] = [None] * len(jobs)
    pending = list(refs)
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        for ref in done:
            i = refs[ref]
            try:
                rows[i] = ray.get(ref)
            except Exception as exc:  # noqa: BLE001 - a lost task: still a row
                job = jobs[i]
                rows[i] = _row(job, str(getattr(job.case, "name", job.case)), reason=f"ray: {exc!r}")
            bar.update()
    return rows
