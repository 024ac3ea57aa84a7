"""``mobmanip-sweep``: run scene families or a folder of scenario files, in parallel.

    mobmanip-sweep --family all --scenes 20 --seed 0 --workers 2 --out rows.jsonl
    mobmanip-sweep --scenarios my_scenes/ --case sim3 --case sweep
    mobmanip-sweep --family dense --ray auto

Scenes come from the families of ``core/io/scene_families.py`` (``--family``, repeatable or a
comma list, ``all`` = the six room families) or from the ``*.yaml`` files of a folder
(``--scenarios``); each scene runs each ``--case`` (default ``sweep``: online scaling within
the control limits, the disturbance and the noise of simulation 3). Runs go to a process pool
(``--workers``, default all cores) or to Ray (``--ray auto|ADDRESS|local``; ``pip install
.[ray]``); ``core/batch.py`` is the engine. ``--out`` gets one JSON row per run (``-``: stdout),
sorted by (family, index, case): the same seed gives the same rows whatever the workers. Then
stdout gets one summary line per family (and per case, with several), and ``family: all`` when
there are several: the reached share (reached as measured, no false success) with its Wilson
95 % interval, false successes, errors, skipped scenes, T median and p95 over the reached runs,
and the minimum clearance to a surface. Exit status 0, 1 when any run raised, 2 on bad options.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from .core.batch import Job, available_cores, run_jobs
from .core.io.scene_families import FAMILIES, ROOM_FAMILIES, family_scene

WILSON_Z = 1.959963984540054  #: two-sided 95 %


def wilson_interval(successes: int, trials: int, z: float = WILSON_Z) -> tuple[float, float]:
    """Wilson score interval of a binomial share (NaNs for no trials)."""
    if trials <= 0:
        return math.nan, math.nan
    p = successes / trials
    denominator = 1.0 + z * z / trials
    centre = p + z * z / (2 * trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials))
    low = 0.0 if successes <= 0 else max(0.0, (centre - half) / denominator)
    high = 1.0 if successes >= trials else min(1.0, (centre + half) / denominator)
    return low, high


def family_names(values) -> list[str]:
    names: list[str] = []
    for value in values or []:
        for name in (part.strip() for part in value.split(",")):
            if not name:
                continue
            expanded = list(ROOM_FAMILIES) if name == "all" else [name]
            for n in expanded:
                if n not in FAMILIES:
                    raise ValueError(f"unknown family {n!r}; use all or one of {', '.join(FAMILIES)}")
                if n not in names:
                    names.append(n)
    return names


def family_jobs(families, scenes: int, seed: int, cases, **job_options) -> list[Job]:
    """Jobs of ``scenes`` scenes of each family, each run with each case."""
    jobs = []
    for family in families:
        for index in range(scenes):
            scene = family_scene(family, seed, index)
            for k, case in enumerate(cases):
                info = {"scene": scene.name, "family": family, "index": index, "seed": seed}
                jobs.append(Job((family, index, k), scene.data, case, info=info, **job_options))
    return jobs


def folder_jobs(folder, cases, seed: int, **job_options) -> list[Job]:
    """Jobs of the scenario files (``*.yaml``, ``*.yml``) of ``folder``, sorted by name."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"--scenarios {folder}: not a folder")
    files = sorted(p for p in folder.iterdir() if p.suffix in (".yaml", ".yml") and p.is_file())
    if not files:
        raise ValueError(f"--scenarios {folder}: no *.yaml files")
    family = folder.resolve().name or "scenarios"
    jobs = []
    for index, path in enumerate(files):
        for k, case in enumerate(cases):
            info = {"scene": path.stem, "family": family, "index": index, "seed": seed, "file": str(path)}
            jobs.append(Job((family, index, k), str(path), case, info=info, **job_options))
    return jobs


def _percentile(values, q):
    return float(np.percentile(values, q)) if values else None


def summarize(rows, family: str, case: str | None = None) -> dict:
    """The summary line of some rows (see the module text)."""
    run = [r for r in rows if r["state"] != "skipped"]
    ok = [r for r in run if r["reached"] and not r["false_success"]]
    low, high = wilson_interval(len(ok), len(run))
    times = [r["final_time"] for r in ok if r.get("final_time") is not None]
    clearances = [r["min_clearance"] for r in run if r.get("min_clearance") is not None]
    line = {
        "family": family,
        **({"case": case} if case is not None else {}),
        "scenes": len(run),
        "reached_share": len(ok) / len(run) if run else None,
        "wilson_lower": None if math.isnan(low) else low,
        "wilson_upper": None if math.isnan(high) else high,
        "false_successes": sum(bool(r["false_success"]) for r in run),
        "errors": sum(r["state"] == "error" for r in run),
        "skipped": len(rows) - len(run),
        "T_median": _percentile(times, 50),
        "T_p95": _percentile(times, 95),
        "min_clearance": min(clearances) if clearances else None,
    }
    return line


def summaries(rows) -> list[dict]:
    """One line per family (per family and case when there are several cases), then ``all``."""
    cases = list(dict.fromkeys(r["case"] for r in rows))
    families = list(dict.fromkeys(r["family"] for r in rows))
    lines = []
    for family in families:
        for case in cases if len(cases) > 1 else [None]:
            mine = [r for r in rows if r["family"] == family and (case is None or r["case"] == case)]
            lines.append(summarize(mine, family, case))
    if len(families) > 1:
        for case in cases if len(cases) > 1 else [None]:
            lines.append(summarize([r for r in rows if case is None or r["case"] == case], "all", case))
    return lines


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mobmanip-sweep", description=__doc__.split("\n\n")[0])
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--family", action="append", help=f"all, or of: {', '.join(FAMILIES)} (repeatable)")
    src.add_argument("--scenarios", metavar="DIR", help="a folder of scenario YAML files")
    p.add_argument("--scenes", type=int, default=10, help="scenes per family (default 10)")
    p.add_argument("--seed", type=int, default=0, help="scene seed (default 0)")
    p.add_argument("--case", action="append", help="case name (repeatable; default sweep)")
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    p.add_argument("--ray", metavar="auto|ADDRESS", default=None, help="run on a Ray cluster")
    p.add_argument("--out", metavar="rows.jsonl", default=None, help="one JSON row per run (- = stdout)")
    p.add_argument("--time-limit", type=float, default=None, help="override each case's time_limit_s")
    p.add_argument("--kinematic", action="store_true", help="perfect tracking instead of the plant")
    p.add_argument("--start-method", default="spawn", choices=("spawn", "forkserver", "fork"))
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    cases = args.case or ["sweep"]
    options = {"kinematic": args.kinematic}
    if args.time_limit is not None:
        options["overrides"] = {"time_limit_s": args.time_limit}
    try:
        if args.scenes < 0 or (args.workers is not None and args.workers < 1):
            raise ValueError("--scenes must be >= 0 and --workers >= 1")
        if args.scenarios:
            jobs = folder_jobs(args.scenarios, cases, args.seed, **options)
        else:
            jobs = family_jobs(family_names(args.family), args.scenes, args.seed, cases, **options)
    except (ValueError, RuntimeError) as exc:
        print(f"mobmanip-sweep: {exc}", file=sys.stderr)
        return 2
    workers = args.workers or available_cores()
    start = time.perf_counter()
    try:
        rows = run_jobs(
            jobs,
            workers=workers,
            ray_address=args.ray,
            progress=not args.no_progress,
            start_method=args.start_method,
        )
    except RuntimeError as exc:  # e.g. --ray without Ray
        print(f"mobmanip-sweep: {exc}", file=sys.stderr)
        return 2
    wall = time.perf_counter() - start
    if args.out:
        text = "".join(json.dumps(row, sort_keys=False) + "\n" for row in rows)
        if args.out == "-":
            sys.stdout.write(text)
        else:
            Path(args.out).write_text(text)
    for line in summaries(rows):
        print(json.dumps(line), flush=True)
    where = f"Ray ({args.ray})" if args.ray else f"{workers} worker(s)"
    print(f"mobmanip-sweep: {len(rows)} runs in {wall:.1f} s on {where}", file=sys.stderr)
    return 1 if any(r["state"] == "error" for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
