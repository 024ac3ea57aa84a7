"""Benchmark group ``rooms_sweep`` (``python -m mobmanip_planner.bench``): the scene families.

``figures(scenes_per_family)`` runs ``scenes_per_family`` scenes (seed :data:`SEED`) of each of
the six room families of ``core/io/scene_families.py`` (doorway, wall_ahead, dense, between,
shelf, corridor) with the sweep's case (control limits, online scaling, disturbance, noise)
through ``mobmanip-sweep``'s engine (``core/batch.py``, all cores), and returns the figures as
``{"name", "value", "unit", ...}`` dicts:

* ``rooms_sweep_scenes`` (run, skipped ones excluded: see ``rooms_sweep_skipped``),
  ``rooms_sweep_reached_share`` (reached as measured: true final error <= 1 cm, clearance > 0,
  controls within the limits) with ``rooms_sweep_wilson_lower`` (Wilson 95 %),
  ``rooms_sweep_false_successes``, ``rooms_sweep_errors``, ``rooms_sweep_min_surface_clearance_m``,
  ``rooms_sweep_T_median_s``, ``rooms_sweep_T_p95_s``;
* per family: ``rooms_sweep_<family>_reached_share``, ``..._wilson_lower``,
  ``..._false_successes``, ``..._min_surface_clearance_m``;
* ``sweep_speedup_2_workers``: the wall time of one small batch (:data:`SPEEDUP_BATCH`) on one
  worker over its time on two warm pool workers, in this run (the pool's start-up, paid once
  per sweep, is ``sweep_pool_startup_s``).
"""

from __future__ import annotations

import os
import time

from .core.batch import Pool, available_cores, run_jobs
from .core.io.scene_families import ROOM_FAMILIES
from .sweep import family_jobs, summarize

SEED = 0
#: 6 x 34 = 204 scenes (the issue asks for at least 200 in six families)
SCENES_PER_FAMILY = 34
#: (family, scenes) of the speed-up batch
SPEEDUP_BATCH = (("between", 8), ("wall_ahead", 8), ("dense", 8))


def _figure(name: str, value, unit: str, **extra) -> dict:
    value = float("nan") if value is None else float(value)
    return {"name": name, "value": value, "unit": unit, **extra}


def sweep_figures(rows, prefix: str = "rooms_sweep") -> list[dict]:
    total = summarize(rows, "all")
    out = [
        _figure(f"{prefix}_scenes", total["scenes"], "count", seed=SEED, families=list(ROOM_FAMILIES)),
        _figure(f"{prefix}_reached_share", total["reached_share"], "ratio"),
        _figure(f"{prefix}_wilson_lower", total["wilson_lower"], "ratio"),
        _figure(f"{prefix}_false_successes", total["false_successes"], "count"),
        _figure(f"{prefix}_errors", total["errors"], "count"),
        _figure(f"{prefix}_skipped", total["skipped"], "count"),
        _figure(f"{prefix}_min_surface_clearance_m", total["min_clearance"], "m"),
        _figure(f"{prefix}_T_median_s", total["T_median"], "s"),
        _figure(f"{prefix}_T_p95_s", total["T_p95"], "s"),
    ]
    for family in dict.fromkeys(r["family"] for r in rows):
        line = summarize([r for r in rows if r["family"] == family], family)
        failures = {}
        for r in rows:
            if r["family"] == family and r["state"] != "skipped" and not r["reached"]:
                failures[r["state"]] = failures.get(r["state"], 0) + 1
        out += [
            _figure(
                f"{prefix}_{family}_reached_share",
                line["reached_share"],
                "ratio",
                scenes=line["scenes"],
                skipped=line["skipped"],
                failures=failures,
            ),
            _figure(f"{prefix}_{family}_wilson_lower", line["wilson_lower"], "ratio"),
            _figure(f"{prefix}_{family}_false_successes", line["false_successes"], "count"),
            _figure(f"{prefix}_{family}_min_surface_clearance_m", line["min_clearance"], "m"),
        ]
    return out


def speedup_figures(batch=SPEEDUP_BATCH, seed: int = SEED) -> list[dict]:
    """One worker (inline, warm) against two warm pool workers on the same jobs, in one run."""
    jobs = [job for family, count in batch for job in family_jobs([family], count, seed, ["sweep"])]
    run_jobs(jobs[:1], workers=1)  # warm this process (law, imports)
    start = time.perf_counter()
    one = run_jobs(jobs, workers=1)
    t_one = time.perf_counter() - start
    start = time.perf_counter()
    with Pool(2) as pool:
        pool.warm()
        t_start = time.perf_counter() - start
        start = time.perf_counter()
        two = run_jobs(jobs, pool=pool)
        t_two = time.perf_counter() - start
    same = one == two
    return [
        _figure(
            "sweep_speedup_2_workers",
            t_one / t_two,
            "x",
            runs=len(jobs),
            one_worker_s=t_one,
            two_workers_s=t_two,
            identical_rows=same,
            cores=available_cores(),
            load_average_1min=os.getloadavg()[0],  # other work on the cores lowers the ratio
        ),
        _figure("sweep_pool_startup_s", t_start, "s", workers=2),
    ]


def figures(scenes_per_family: int = SCENES_PER_FAMILY, workers: int | None = None, speedup: bool = True):
    """The group's figures (see the module text)."""
    jobs = family_jobs(ROOM_FAMILIES, scenes_per_family, SEED, ["sweep"])
    start = time.perf_counter()
    rows = run_jobs(jobs, workers=workers)
    wall = time.perf_counter() - start
    out = sweep_figures(rows)
    out.append(_figure("rooms_sweep_wall_time_s", wall, "s", workers=workers or available_cores()))
    if speedup:
        out += speedup_figures()
    return out


if __name__ == "__main__":  # pragma: no cover
    import json
    import sys

    for figure in figures(int(sys.argv[1]) if len(sys.argv) > 1 else SCENES_PER_FAMILY):
        print(json.dumps(figure), flush=True)
