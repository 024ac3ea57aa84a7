"""Law step with thousands of obstacles: ``law_step_p99_us_obstacles_<N>`` for N = 10 .. 5000.

One law step is what the planner pays per control period for (21)-(26): the obstacle term
(``Avoidance``: collision points, the compiled pair kernel over the *selected* obstacles, J^T g)
and the law (26) itself. The scene is a field of N obstacles at a fixed density
(:data:`DENSITY_PER_M2`: spheres, vertical cylinders and yawed boxes, centres 0.2 .. 1.8 m high),
so the robot always meets about the same number of obstacles whatever N: only the total count
grows. The paper robot drives three laps of a 1.2 m circle about the field's centre at 1 m/s
(1 cm per 10 ms period) with its arm sweeping, and every step is timed; the p99 includes the
steps where the selection is made again (``core/obstacles/local_selection.py``; about one step
in 25 here). The cost grows with the obstacles *near* the robot: measured on this machine, p99
~30 us at 1 obstacle/m^2, ~48 us at 4/m^2, ~70 us at 12.5/m^2 (5000 obstacles in 20 x 20 m).

``python -m mobmanip_planner.bench_obstacles`` prints one JSON line per figure, as the bench.
"""

from __future__ import annotations

import json
import math
import sys
import time

import numpy as np

#: obstacles per square metre of floor (a cluttered store room, everywhere)
DENSITY_PER_M2 = 1.0
#: obstacle counts of the figures
COUNTS = (10, 100, 1000, 5000)
SEED = 16
SAFETY_ZONE_M = 0.3


def obstacle_field(n: int, seed: int = SEED):
    """(shapes, side_m): N obstacles at :data:`DENSITY_PER_M2` in a square centred on the origin."""
    from .core.obstacles.box import Box
    from .core.obstacles.shapes import Cylinder, Sphere

    rng = np.random.default_rng(seed)
    side = math.sqrt(n / DENSITY_PER_M2)
    centres = rng.uniform([-side / 2, -side / 2, 0.2], [side / 2, side / 2, 1.8], (n, 3))
    shapes = []
    for k, (x, y, z) in enumerate(centres):
        if k % 3 == 0:
            shapes.append(Sphere((x, y, z), float(rng.uniform(0.04, 0.12))))
        elif k % 3 == 1:
            shapes.append(Cylinder((x, y, 0.3), float(rng.uniform(0.03, 0.08)), 0.6))
        else:
            size = tuple(float(v) for v in rng.uniform(0.06, 0.2, 3) * 2.0)
            shapes.append(Box((x, y, z), size, float(rng.uniform(-math.pi, math.pi))))
    return shapes, side


def _trajectory(steps: int) -> np.ndarray:
    """States q of three laps of a 1.2 m circle at 1 cm per step, the arm sweeping."""
    s = np.arange(steps) * 0.01
    angle = s / 1.2
    q = np.zeros((steps, 8))
    q[:, 0], q[:, 1] = 1.2 * np.cos(angle), 1.2 * np.sin(angle)
    q[:, 2] = angle + math.pi / 2
    q[:, 5] = 0.8 * np.sin(0.7 * s)
    q[:, 6] = 0.9 + 0.35 * np.sin(0.5 * s)
    q[:, 7] = 0.8 + 0.6 * np.sin(0.9 * s)
    return q


def law_step_samples(n: int, steps: int = 3000, law=None) -> tuple[np.ndarray, dict]:
    """Per-step wall times (s) of Avoidance + law (26) along the trajectory, and details."""
    from .core import assemble
    from .core.obstacles.avoidance import Avoidance
    from .core.obstacles.obstacle_set import ObstacleSet

    law = law or assemble.law_of()
    shapes, side = obstacle_field(n)
    build = time.perf_counter()
    obstacles = ObstacleSet(shapes, safety_zone_m=SAFETY_ZONE_M, delta_m=0.005, rho=3000.0)
    avoidance = Avoidance(law, obstacles)
    build = time.perf_counter() - build
    model = law.model
    nk, k = model.n - model.k, model.k
    zeros_m = np.zeros(model.m)
    goal = np.array([3.0, 2.0, 1.0])
    gains = (np.full(nk, 2.2), np.full(nk, 1.1), np.full(k, 1.0))
    q_dot = np.zeros(model.n)
    q_dot[3:5] = (13.0, 13.5)
    states = _trajectory(steps)
    for q in states[:50]:  # warm-up (compiled code, caches)
        law.acceleration(q, q_dot, goal, zeros_m, zeros_m, *gains, avoidance(q, q_dot)[0])
    avoidance.selections = 0
    samples = np.empty(steps)
    clock = time.perf_counter
    active = 0
    for i, q in enumerate(states):
        t0 = clock()
        push, kappa_sum, _ = avoidance(q, q_dot)
        law.acceleration(q, q_dot, goal, zeros_m, zeros_m, *gains, push)
        samples[i] = clock() - t0
        active += kappa_sum > 0.0
    selected = avoidance.selected
    details = {
        "side_m": side,
        "build_s": build,
        "selections": avoidance.selections,
        "selected_last": len(obstacles) if selected is None else int(selected.size),
        "steps_in_a_zone": active,
    }
    return samples, details


def figures(steps: int = 3000, counts=COUNTS) -> list[dict]:
    """``law_step_p99_us_obstacles_<N>`` (and the median) for each N (``bench.py`` prints them;
    run alone, this module prints them as JSON lines)."""
    from .core import assemble

    law = assemble.law_of()
    out = []
    for n in counts:
        samples, details = law_step_samples(n, steps, law)
        us = samples * 1e6
        out.append(
            {
                "name": f"law_step_p99_us_obstacles_{n}",
                "value": float(np.percentile(us, 99)),
                "unit": "us",
                "median_us": float(np.median(us)),
                "steps": int(samples.size),
                **details,
            }
        )
    return out


if __name__ == "__main__":  # pragma: no cover
    for record in figures():
        print(json.dumps(record), file=sys.stdout, flush=True)
