"""Random cluttered scenes of the paper's kind, for the sweep of the benchmark and the tests.

Each scene keeps the paper's start q0 and a goal 3-4.5 m away; obstacles lie near the straight
way from the start to the goal: cylinders standing on the floor (height 0.2 m, as the paper's)
and spheres at arm height (centre 0.6-1.0 m), radii 0.15-0.25 m, the paper's safety zone of
0.5 m. Surfaces are at least ``gap_m`` apart, none covers the start (1 m around the platform)
or the goal (its safety zone keeps off it), and a disc of ``disc_m`` diameter (a platform)
can pass from the start to the goal between the floor obstacles (checked on a 5 cm grid).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from .scenario import ObstacleSpec, Scenario, parse_scenario

PAPER_START_Q = (0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0, 0.5, 0.3)


def _disc_route_exists(start_xy, goal_xy, discs, clearance_m: float, cell_m: float = 0.05) -> bool:
    """A disc of radius ``clearance_m`` can go from ``start_xy`` to within 0.6 m of ``goal_xy``
    between ``discs`` ((x, y, r) floor footprints): breadth-first search on a bounded grid."""
    lo = np.minimum(start_xy, goal_xy) - 1.5
    hi = np.maximum(start_xy, goal_xy) + 1.5
    shape = tuple(np.ceil((hi - lo) / cell_m).astype(int) + 1)
    xs, ys = lo[0] + cell_m * np.arange(shape[0]), lo[1] + cell_m * np.arange(shape[1])
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    free = np.ones(shape, dtype=bool)
    for x, y, r in discs:
        free &= np.hypot(X - x, Y - y) > r + clearance_m
    target = np.hypot(X - goal_xy[0], Y - goal_xy[1]) <= 0.6
    start = tuple(np.round((np.asarray(start_xy) - lo) / cell_m).astype(int))
    if not free[start]:
        return False
    seen = np.zeros(shape, dtype=bool)
    seen[start] = True
    queue = deque([start])
    while queue:
        i, j = queue.popleft()
        if target[i, j]:
            return True
        for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            a, b = i + di, j + dj
            if 0 <= a < shape[0] and 0 <= b < shape[1] and free[a, b] and not seen[a, b]:
                seen[a, b] = True
                queue.append((a, b))
    return False


def random_scene(rng: np.random.Generator, **options) -> Scenario:
    """One scene (see the module text); ``cases`` are the built-in cases of the paper."""
    return parse_scenario(random_scene_data(rng, **options), source="<random scene>")


def random_scene_data(
    rng: np.random.Generator,
    obstacles: int = 4,
    gap_m: float = 0.75,
    disc_m: float = 0.44,
    safety_zone_m: float = 0.5,
    tries: int = 2000,
) -> dict:
    """One scene (see the module text) as a scenario mapping (msg_docs/scenario.md), no cases."""
    start = np.zeros(2)
    for _ in range(tries):
        distance, bearing = rng.uniform(3.0, 4.5), rng.uniform(-0.6, 1.2)
        goal = np.array([distance * math.cos(bearing), distance * math.sin(bearing), rng.uniform(0.7, 1.2)])
        specs: list[ObstacleSpec] = []
        placed = []  # (centre (3,), radius)
        for _ in range(200):
            if len(specs) == obstacles:
                break
            along = rng.uniform(0.25, 0.85)
            side = rng.uniform(-0.7, 0.7)
            direction = goal[:2] / np.linalg.norm(goal[:2])
            normal = np.array([-direction[1], direction[0]])
            xy = along * goal[:2] + side * normal
            radius = rng.uniform(0.15, 0.25)
            sphere = rng.random() < 0.4
            centre = np.array([*xy, rng.uniform(0.6, 1.0) if sphere else 0.1])
            if (
                np.linalg.norm(xy - start) < 1.0 + radius
                or np.linalg.norm(centre - goal) < safety_zone_m + 0.1
            ):
                continue
            if any(np.linalg.norm(centre[:2] - c[:2]) < radius + r + gap_m for c, r in placed):
                continue
            placed.append((centre, radius))
            specs.append(
                ObstacleSpec("sphere", tuple(centre), radius)
                if sphere
                else ObstacleSpec("cylinder", tuple(centre), radius, 0.2)
            )
        if len(specs) < obstacles:
            continue
        floor = [(c[0], c[1], r) for (c, r), spec in zip(placed, specs) if spec.type == "cylinder"]
        if not _disc_route_exists(start, goal[:2], floor, disc_m / 2):
            continue
        data = {
            "start_q": list(PAPER_START_Q),
            "goal": goal.tolist(),
            "safety_zone": safety_zone_m,
            "description": "random cluttered scene (core/io/random_scenes.py)",
            "obstacles": [
                {
                    "type": s.type,
                    "center": list(s.center),
                    "radius": s.radius,
                    **({"height": s.height} if s.type == "cylinder" else {}),
                }
                for s in specs
            ],
        }
        return data
    raise RuntimeError(f"no random scene with {obstacles} obstacles in {tries} tries")


def random_scenes(count: int, seed: int = 0, **options) -> list[Scenario]:
    """``count`` scenes from one seeded generator (the same list for the same seed)."""
    rng = np.random.default_rng(seed)
    return [random_scene(rng, **options) for _ in range(count)]
