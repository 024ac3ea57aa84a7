"""Route search figures (``python -m mobmanip_planner.bench_route``; the lead wires
:func:`figures` into ``bench.py``).

* ``route_search_ms_p50`` / ``route_search_ms_p95``: one route decision in the paper scene,
  over ``SEEDS`` seeds (``RouteSettings.seed``), inline.
* ``route_length_ratio``: the median, over the paper scene's seeds and the other scene
  families, of the platform route's length over that of BIT* with Dubins curves of 0.3 m (the
  search before issue 16) on the same scene and seed, where both find a route.
* ``route_search_p95_ms_obstacles_<N>``: p95 of one search among N small floor obstacles
  scattered over a square whose side grows with sqrt(N) (a fixed density), the goal 6 m away.
* :func:`compare` (``--compare``): every option of the module text of ``route_search.py`` on
  every scene family, as a table (ms p50/p95, length ratio, solved share).
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from .core.planning.route_geometry import Disc, Rect
from .core.planning.route_search import (
    Footprint,
    RouteRequest,
    SearchOptions,
    path_length_m,
    plan_route,
)
from .core.planning.settings import RouteSettings

SEEDS = 20
#: the paper robot's box (``RobotModel.platform_box_m``) and reach
BOX = Footprint((-0.18, 0.38), (-0.2, 0.2), 0.3, 0.585, (0.3, 2.2))
#: the search before issue 16
BEFORE = SearchOptions(stages=(("dubins", 0.3),), planner="BITstar", simplify=False)


def _only(space: str, radius_m: float) -> SearchOptions:
    return SearchOptions(stages=((space, radius_m),))


OPTIONS = {
    "dubins_0.3_bitstar": BEFORE,
    "dubins_0.3_rrtconnect": _only("dubins", 0.3),
    "dubins_0.005_rrtconnect": _only("dubins", 0.005),
    "reeds_shepp_0.3_rrtconnect": _only("reeds_shepp", 0.3),
    "reeds_shepp_0.05_rrtconnect": _only("reeds_shepp", 0.05),
    "reeds_shepp_0.005_rrtconnect": _only("reeds_shepp", 0.005),
    "dubins_0.3_then_0.005_then_reeds_shepp_0.005_rrtconnect (kept)": SearchOptions(),
}
OBSTACLE_COUNTS = (10, 100, 1000, 5000)


def _request(floor, goal, pose=(0.0, 0.0, 0.0), zone_m=0.25, arm=(), seed=0) -> RouteRequest:
    ee = (pose[0] + BOX.reach_m * math.cos(pose[2]), pose[1] + BOX.reach_m * math.sin(pose[2]), 0.6)
    zones = tuple(item.radius_m + zone_m for item in floor)
    return RouteRequest(pose, ee, goal, tuple(floor), zones, tuple(arm), BOX, RouteSettings(seed=seed))


def paper_request(seed: int = 0) -> RouteRequest:
    from .core import assemble
    from .core.io.scenario import load_scenario
    from .core.planning.route_search import request_for

    law = assemble.law_of()
    scene = load_scenario()
    q = np.array(scene.start_q)
    return request_for(
        Footprint.of(law.model),
        q,
        law.kinematics(q)[0],
        scene.goal,
        scene.obstacles,
        scene.safety_zone,
        RouteSettings(seed=seed),
    )


def wall_ahead(seed: int) -> RouteRequest:
    """Floor cylinders (r 0.1 m) in a wall whose surface is 0.55 m ahead of the axle; the goal
    2-3 m behind the robot."""
    rng = np.random.default_rng(seed)
    wall = [Disc(0.65, y, 0.1) for y in np.arange(-2.0, 2.01, 0.2)]
    goal = (-rng.uniform(2.0, 3.0), rng.uniform(-0.5, 0.5), 0.8)
    return _request(wall, goal, seed=seed)


def doorway(seed: int) -> RouteRequest:
    """A wall (a box's rectangle) across the way with one doorway 0.85-1.1 m wide."""
    rng = np.random.default_rng(seed)
    width, centre = rng.uniform(0.85, 1.1), rng.uniform(-1.0, 1.0)
    low, high = centre - width / 2, centre + width / 2
    walls = [
        Rect(1.5, 0.5 * (low - 8.0), 0.05, 0.5 * (low + 8.0), 0.0),
        Rect(1.5, 0.5 * (high + 8.0), 0.05, 0.5 * (8.0 - high), 0.0),
    ]
    return _request(walls, (3.2, rng.uniform(-1.0, 1.0), 0.8), zone_m=0.2, seed=seed)


def clutter(seed: int) -> RouteRequest:
    """11-16 floor cylinders at least 0.9 m apart surface to surface."""
    rng = np.random.default_rng(seed)
    discs: list[Disc] = []
    count = int(rng.integers(11, 17))
    for _ in range(5000):
        if len(discs) == count:
            break
        x, y, r = rng.uniform(0.8, 6.0), rng.uniform(-2.5, 2.5), rng.uniform(0.1, 0.3)
        if all(math.hypot(x - d.x, y - d.y) - r - d.radius_m >= 0.9 for d in discs):
            discs.append(Disc(x, y, r))
    goal = (6.8, rng.uniform(-1.0, 1.0), 0.8)
    discs = [d for d in discs if math.hypot(d.x - goal[0], d.y - goal[1]) > d.radius_m + 1.1]
    return _request(discs, goal, seed=seed)


def corridor(seed: int) -> RouteRequest:
    """A corridor 0.9-1.1 m wide with a right-angle turn, walls as box rectangles."""
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.9, 1.1)
    t = 0.05
    walls = [
        Rect(1.5, -w / 2 - t, 2.5, t, 0.0),  # right wall of the first leg, to x = 4
        Rect(1.5 - w / 2, w / 2 + t, 2.5 - w / 2, t, 0.0),  # left wall, to the turn
        Rect(4.0 + t, 1.5, t, 2.0 + w / 2, 0.0),  # the far wall, up the second leg
        Rect(4.0 - w - t, 1.5 + w / 2 + t, t, 1.5, 0.0),  # inner wall of the second leg
    ]
    goal = (4.0 - w / 2, 2.6, 0.8)
    return _request(walls, goal, pose=(-0.5, 0.0, 0.0), zone_m=0.15, seed=seed)


def scattered(count: int, seed: int) -> RouteRequest:
    """``count`` floor discs (r 0.05-0.1 m) at 0.5 per m^2; start and goal 6 m apart, cleared."""
    rng = np.random.default_rng(seed)
    side = max(math.sqrt(count / 0.5), 8.0)
    xy = rng.uniform(-side / 2, side / 2, (count, 2))
    start, goal = np.array([-3.0, 0.0]), np.array([3.0, 0.0])
    keep = (np.linalg.norm(xy - start, axis=1) > 1.0) & (np.linalg.norm(xy - goal, axis=1) > 1.2)
    discs = [Disc(float(x), float(y), float(r)) for (x, y), r in zip(xy[keep], rng.uniform(0.05, 0.1, count))]
    return _request(discs, (3.0, 0.0, 0.8), pose=(-3.0, 0.0, 0.0), zone_m=0.15, seed=seed)


FAMILIES = {"wall_ahead": wall_ahead, "doorway": doorway, "clutter": clutter, "corridor": corridor}


def _timed(request: RouteRequest, options: SearchOptions, decided=("route",)):
    """(ms, the decision is one of ``decided``, the route's length)."""
    started = time.perf_counter()
    route = plan_route(request, options=options)
    elapsed_ms = 1e3 * (time.perf_counter() - started)
    length = path_length_m(route.platform_path) if route.kind == "route" else math.nan
    return elapsed_ms, route.kind in decided, length


def _p(values, q) -> float:
    return float(np.percentile(values, q)) if len(values) else math.nan


def figures(seeds: int = SEEDS, emit=print) -> list[dict]:
    """The figures of the module text, each printed (``emit``) as one JSON object."""
    out: list[dict] = []

    def add(name, value, unit, **extra):
        record = {"name": name, "value": float(value), "unit": unit, **extra}
        out.append(record)
        if emit is not None:
            emit(json.dumps(record))

    plan_route(paper_request(0))  # OMPL's import and the paper robot's model, once
    ratios, paper_ms = [], []
    for seed in range(seeds):
        request = paper_request(seed)
        ms, ok, length = _timed(request, SearchOptions())
        paper_ms.append(ms)
        _, ok_before, before = _timed(request, BEFORE)
        if ok and ok_before:
            ratios.append(length / before)
    add("route_search_ms_p50", _p(paper_ms, 50), "ms", seeds=seeds)
    add("route_search_ms_p95", _p(paper_ms, 95), "ms", seeds=seeds)
    for family in FAMILIES.values():
        for seed in range(max(seeds // 4, 2)):
            request = family(seed)
            _, ok, length = _timed(request, SearchOptions())
            _, ok_before, before = _timed(request, BEFORE)
            if ok and ok_before:
                ratios.append(length / before)
    add("route_length_ratio", float(np.median(ratios)) if ratios else math.nan, "1", routes=len(ratios))
    for count in OBSTACLE_COUNTS:
        times, solved = [], 0
        for seed in range(max(seeds // 2, 3)):
            ms, ok, _ = _timed(scattered(count, seed), SearchOptions(), ("route", "direct"))
            times.append(ms)
            solved += ok
        add(f"route_search_p95_ms_obstacles_{count}", _p(times, 95), "ms", solved=solved, runs=len(times))
    return out


def compare(seeds: int = SEEDS) -> list[dict]:
    """Every option on every family: ms p50/p95, length ratio to BIT* Dubins, solved share."""
    families = {"paper": paper_request, **FAMILIES}
    rows = []
    for family, make in families.items():
        requests = [make(seed) for seed in range(seeds)]
        before = [_timed(r, BEFORE) for r in requests]
        for name, options in OPTIONS.items():
            runs = before if options is BEFORE else [_timed(r, options) for r in requests]
            ms = [m for m, _, _ in runs]
            ratio = [a[2] / b[2] for a, b in zip(runs, before) if a[1] and b[1]]
            row = {
                "family": family,
                "option": name,
                "ms_p50": round(_p(ms, 50), 1),
                "ms_p95": round(_p(ms, 95), 1),
                "length_ratio": round(float(np.median(ratio)), 3) if ratio else None,
                "solved": f"{sum(ok for _, ok, _ in runs)}/{len(runs)}",
            }
            rows.append(row)
            print(json.dumps(row), flush=True)
    return rows


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--compare", action="store_true", help="every option on every scene family")
    parser.add_argument("--seeds", type=int, default=SEEDS)
    args = parser.parse_args(argv)
    if args.compare:
        compare(args.seeds)
    else:
        figures(args.seeds)


if __name__ == "__main__":
    main()
