"""Seeded scene families of the sweep (``mobmanip-sweep --family``, the bench's ``rooms_sweep``).

Each family builds scenario mappings in the schema of ``msg_docs/scenario.md`` (obstacles
``sphere``, ``cylinder`` and ``box``: ``{type: box, center, size, yaw}``), for the paper robot:
its platform box spans x in [-0.18, 0.38] m (forward from the axle), y in [-0.2, 0.2] m and
z up to 0.3 m, so turning in place needs a circle of radius :data:`TURN_RADIUS_M` (0.43 m, the
farthest corner); with the arm horizontal (q7 = 0) the end-effector is :data:`ARM_REACH_M`
(0.7 m) ahead of the axle at height q6. Every scene is feasible by construction: each family's
docstring states the clearance its construction guarantees. The robot starts at the origin in
the paper's arm configuration; a family draws its scene in a local frame (robot heading +x) and
the whole scene is then turned by a random angle about the origin.

A scene's generator is seeded from (seed, family, index) alone (:func:`scene_rng`), so a scene
is the same whichever other scenes are drawn, and whichever process draws it. Each scenario
carries the paper's built-in cases and the sweep's case ``sweep``: online scaling (31) within the
control limits, the disturbance and the noise of simulation 3, a time limit of 90 s.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, field

import numpy as np

from .case import BUILTIN_CASES
from .random_scenes import PAPER_START_Q, _disc_route_exists, random_scene_data

TURN_RADIUS_M = math.hypot(0.38, 0.2)  #: the platform box's farthest corner from the axle
ARM_REACH_M = 0.7  #: x_r + l2 + l3: axle -> end-effector with the arm horizontal
PLATFORM_TOP_M = 0.3
GOAL_CLEARANCE_M = 0.15  #: every goal clears every obstacle surface by at least this
SAFETY_ZONE_M = 0.5  #: the paper's safety zone
POST_RADIUS_M = 0.1  #: posts of the walls built from floor cylinders
POST_PITCH_M = 0.3  #: centre to centre: gaps of 0.1 m, far narrower than the 0.40 m box
POST_HEIGHT_M = 0.2  #: as the paper's cylinders: below the arm (end-effector at 0.44 m at the start)
#: the sweep's case (the issue's settings: limits, online scaling, disturbance, noise)
SWEEP_CASE = dict(BUILTIN_CASES["online_scaling"], disturbance=True, noise=True, time_limit_s=90.0)


@dataclass(frozen=True)
class Scene:
    """One generated scene: its scenario mapping and what the construction chose (``info``)."""

    family: str
    index: int
    seed: int
    data: dict
    info: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return f"{self.family}-{self.seed}-{self.index:04d}"


def scene_rng(seed: int, family: str, index: int) -> np.random.Generator:
    """The generator of one scene, from (seed, family, index) only."""
    return np.random.default_rng([int(seed), zlib.crc32(family.encode()), int(index)])


def _cases() -> dict:
    return {**{name: dict(values) for name, values in BUILTIN_CASES.items()}, "sweep": dict(SWEEP_CASE)}


def _cyl(x, y, radius, height=POST_HEIGHT_M, z0=0.0) -> dict:
    return {"type": "cylinder", "center": [x, y, z0 + height / 2], "radius": radius, "height": height}


def _sphere(x, y, z, radius) -> dict:
    return {"type": "sphere", "center": [x, y, z], "radius": radius}


def _box(center, size, yaw=0.0) -> dict:
    return {"type": "box", "center": list(center), "size": list(size), "yaw": float(yaw)}


def _posts(a, b, pitch=POST_PITCH_M) -> list[tuple[float, float]]:
    """Post centres from a to b (both ends), equally spaced at most ``pitch`` apart."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    count = max(1, int(math.ceil(np.linalg.norm(b - a) / pitch)))
    return [tuple(a + (b - a) * t) for t in np.linspace(0.0, 1.0, count + 1)]


def _post_obstacles(centres, radius=POST_RADIUS_M) -> list[dict]:
    unique = dict.fromkeys((round(x, 6), round(y, 6)) for x, y in centres)
    return [_cyl(x, y, radius) for x, y in unique]


def _turned(obstacles, goal, phi: float):
    """Obstacles and goal turned by ``phi`` about the vertical through the origin."""
    c, s = math.cos(phi), math.sin(phi)

    def turn(p):
        return [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]]

    out = []
    for o in obstacles:
        o = dict(o, center=turn(o["center"]))
        if o["type"] == "box":
            o["yaw"] = math.remainder(o["yaw"] + phi, 2 * math.pi)
        out.append(o)
    return out, turn(goal)


def _scenario(rng, family: str, obstacles, goal, description: str) -> tuple[dict, float]:
    phi = float(rng.uniform(-math.pi, math.pi))
    obstacles, goal = _turned(obstacles, goal, phi)
    start = list(PAPER_START_Q)
    start[2] = phi  # heading; the arm joints are the paper's
    round_all = lambda v: [round(float(x), 9) for x in v]  # noqa: E731
    for o in obstacles:
        o["center"] = round_all(o["center"])
    data = {
        "start_q": start,
        "goal": round_all(goal),
        "obstacles": obstacles,
        "safety_zone": SAFETY_ZONE_M,
        "description": f"{family} scene (core/io/scene_families.py): {description}",
        "cases": _cases(),
    }
    return data, phi


# --- the families ---------------------------------------------------------------------------
def doorway(rng):
    """A wall of floor posts across the way, 1.6-2.4 m ahead, 8 m long, with one doorway
    0.85-1.1 m wide (surface to surface) whose centre is within 0.8 m of the straight way; the
    goal (arm height) is 1-2 m beyond the wall.

    Feasible: the 0.40 m wide box passes the doorway straight with >= 0.225 m each side; the
    turning circle (0.43 m) clears the wall by >= 1.0 m at the start and the goal is >= 1 m
    beyond it, so the robot can turn in place on both sides; the goal clears all surfaces by
    >= 0.9 m. The posts' gaps (0.1 m) do not let the box through anywhere else."""
    d, width = rng.uniform(1.6, 2.4), rng.uniform(0.85, 1.1)
    y_door = rng.uniform(-0.8, 0.8)
    edge = width / 2 + POST_RADIUS_M
    centres = _posts((d, y_door + edge), (d, 4.0)) + _posts((d, y_door - edge), (d, -4.0))
    goal = [d + rng.uniform(1.0, 2.0), y_door + rng.uniform(-1.0, 1.0), rng.uniform(0.6, 1.2)]
    text = f"doorway {width:.3f} m wide at {d:.2f} m"
    return _post_obstacles(centres), goal, text, {"door_width_m": width, "wall_x_m": d}


def wall_ahead(rng):
    """The robot faces a low wall whose surface is 0.55 m ahead of the axle (2-3 m long): a row
    of floor cylinders (radius 0.1-0.15 m, 0.1 m gaps) or, in half the scenes, one box (0.2-0.4
    m thick, 0.3 m high); the goal (arm height) is 2-3 m behind the robot.

    Feasible: turning in place sweeps a circle of radius 0.43 m, which clears the wall by
    0.12 m; the arm (end-effector 0.44 m high at the start) passes >= 0.14 m above the wall's
    top (<= 0.3 m); behind the robot nothing stands. The goal clears all surfaces by >= 2 m."""
    length = rng.uniform(2.0, 3.0)
    if rng.random() < 0.5:
        radius = rng.uniform(0.1, 0.15)
        x = 0.55 + radius
        pitch, n = 2 * radius + 0.1, int(length / 2 / (2 * radius + 0.1))
        centres = [(x, k * pitch) for k in range(-n, n + 1)]  # one post right ahead of the axle
        obstacles, kind = _post_obstacles(centres, radius), "cylinders"
    else:
        thick = rng.uniform(0.2, 0.4)
        obstacles, kind = [_box((0.55 + thick / 2, 0.0, 0.15), (thick, length, 0.3))], "box"
    goal = [-rng.uniform(2.0, 3.0), rng.uniform(-0.5, 0.5), rng.uniform(0.6, 1.2)]
    return obstacles, goal, f"a wall of {kind} 0.55 m ahead, goal behind", {"wall": kind}


def dense(rng, tries: int = 200):
    """11-16 obstacles, floor cylinders (0.2 m high) and spheres at arm height (centre
    0.6-1.0 m), radii 0.15-0.25 m, at least 0.9 m apart surface to surface (horizontally), in a
    7 m x 5 m room; goal 4.5-5.5 m ahead at arm height.

    Feasible: grown by the turning radius (0.43 m) the floor obstacles stay disjoint (gaps
    >= 0.9 > 2 x 0.43), and disjoint discs never cut the floor apart, so the robot can reach
    every pose off them turning freely; no surface lies within 1 m of the start axle or 0.6 m
    of the goal, and a 5 cm grid search confirms that the turning circle reaches within 0.6 m
    of the goal."""
    goal = np.array([rng.uniform(4.5, 5.5), rng.uniform(-1.0, 1.0), rng.uniform(0.6, 1.2)])
    count = int(rng.integers(11, 17))
    for _ in range(tries):
        placed = []  # (x, y, z, r, sphere)
        for _ in range(4000):
            if len(placed) == count:
                break
            x, y, r = rng.uniform(0.0, 7.0), rng.uniform(-2.5, 2.5), rng.uniform(0.15, 0.25)
            sphere = bool(rng.random() < 0.4)
            if math.hypot(x, y) < 1.0 + r or math.hypot(x - goal[0], y - goal[1]) < 0.6 + r:
                continue
            if any(math.hypot(x - p[0], y - p[1]) < r + p[3] + 0.9 for p in placed):
                continue
            placed.append((x, y, rng.uniform(0.6, 1.0) if sphere else 0.1, r, sphere))
        floor = [(p[0], p[1], p[3]) for p in placed if not p[4]]
        if len(placed) == count and _disc_route_exists(np.zeros(2), goal[:2], floor, TURN_RADIUS_M):
            obstacles = [_sphere(x, y, z, r) if s else _cyl(x, y, r) for x, y, z, r, s in placed]
            return obstacles, goal.tolist(), f"{count} obstacles 0.9 m apart", {"count": count}
    raise RuntimeError(f"no dense scene with {count} obstacles in {tries} tries")


def between(rng):
    """The goal at arm height (0.7-1.1 m) midway between two spheres of radius 0.2 m whose
    surfaces are 0.4-0.6 m apart, 2-3.5 m from the start, the pair's axis at any angle.

    Feasible: every point of the vertical plane that bisects the two centres is >= 0.4 m from
    both centres, so an arm lying in that plane (the arm of this robot lies in one vertical
    plane through its column) clears both surfaces by >= 0.2 m, and so does the goal; the
    spheres' bottoms are >= 0.2 m above the platform's top (0.3 m)."""
    gap, distance, bearing = rng.uniform(0.4, 0.6), rng.uniform(2.0, 3.5), rng.uniform(-1.0, 1.0)
    z, psi = rng.uniform(0.7, 1.1), rng.uniform(-math.pi, math.pi)
    goal = [distance * math.cos(bearing), distance * math.sin(bearing), z]
    half = gap / 2 + 0.2
    u = (math.cos(psi), math.sin(psi))
    obstacles = [_sphere(goal[0] + k * half * u[0], goal[1] + k * half * u[1], z, 0.2) for k in (-1, 1)]
    return obstacles, goal, f"goal between two spheres {gap:.3f} m apart", {"gap_m": gap}


def _table(width, depth, height):
    """A table in its own frame (front edge on x = 0, x into the table): top and four legs."""
    top = 0.04
    parts = [_box((depth / 2, 0.0, height - top / 2), (depth, width, top))]
    for x in (0.05, depth - 0.05):
        for y in (-(width / 2 - 0.05), width / 2 - 0.05):
            parts.append(_box((x, y, (height - top) / 2), (0.05, 0.05, height - top)))
    return parts, height


def _shelf(width, depth, first, spacing, levels=3):
    """A shelf unit in its own frame (front on x = 0): boards at ``first + k spacing``, a top,
    two sides and a back panel (boards 0.03 m thick)."""
    t, top = 0.03, first + levels * spacing
    boards = [first + k * spacing for k in range(levels)]
    parts = [_box((depth / 2, 0.0, h + t / 2), (depth, width - 2 * t, t)) for h in [*boards, top]]
    for y in (-(width - t) / 2, (width - t) / 2):
        parts.append(_box((depth / 2, y, (top + t) / 2), (depth, t, top + t)))
    parts.append(_box((depth - t / 2, 0.0, (top + t) / 2), (t, width, top + t)))
    return parts, [h + t for h in boards]


def _placed(parts, origin, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    out = []
    for p in parts:
        x, y, z = p["center"]
        centre = (origin[0] + c * x - s * y, origin[1] + s * x + c * y, z)
        out.append(_box(centre, p["size"], yaw))
    return out


def shelf(rng):
    """A table (top 0.7-0.8 m high, on four legs) and a shelf unit (boards 0.45-0.55 m apart,
    the lowest 0.4-0.5 m high), built from boxes, each 2-3 m from the start and facing it; the
    goal is on one of them: 0.17-0.3 m above the table top, or 0.17-0.25 m above a shelf board,
    0.05-0.2 m behind the front edge (a shelf's: and >= 0.17 m before its back panel), >= 0.2 m
    from the sides.

    Feasible: with the arm horizontal at the goal's height the axle stands 0.7 m before the goal,
    the platform's front >= 0.12 m before the furniture's front; the arm's line then clears the
    board or top below, the board above, the sides and the back by >= 0.17 m (the goal too). The two
    pieces stand 1.2-1.6 rad apart as seen from the start, >= 1 m apart (the tests check it)."""
    bearing = rng.uniform(-0.5, 0.5)
    other = bearing + rng.choice([-1.0, 1.0]) * rng.uniform(1.2, 1.6)
    d_goal, d_other = rng.uniform(2.0, 3.0), rng.uniform(2.0, 3.0)
    width, depth = rng.uniform(0.9, 1.3), rng.uniform(0.6, 0.8)
    table, table_h = _table(width, depth, rng.uniform(0.7, 0.8))
    s_width, s_depth = rng.uniform(0.8, 1.2), rng.uniform(0.35, 0.45)
    unit, board_tops = _shelf(s_width, s_depth, rng.uniform(0.4, 0.5), rng.uniform(0.45, 0.55))
    on_table = bool(rng.random() < 0.5)
    if on_table:
        level, half = table_h + rng.uniform(0.17, 0.3), width / 2
    else:
        level, half = board_tops[int(rng.integers(0, 2))] + rng.uniform(0.17, 0.25), s_width / 2
    depth_max = 0.2 if on_table else s_depth - 0.2  # a shelf's back panel: >= 0.17 m behind the goal
    local_goal = (rng.uniform(0.05, depth_max), rng.uniform(-(half - 0.2), half - 0.2))
    poses = {"table": (d_goal, bearing), "shelf": (d_other, other)}
    if not on_table:
        poses = {"table": (d_other, other), "shelf": (d_goal, bearing)}
    obstacles = []
    for name, parts in (("table", table), ("shelf", unit)):
        d, b = poses[name]
        obstacles += _placed(parts, (d * math.cos(b), d * math.sin(b)), b)
    c, s = math.cos(bearing), math.sin(bearing)
    gx, gy = (
        d_goal * c + c * local_goal[0] - s * local_goal[1],
        d_goal * s + s * local_goal[0] + c * local_goal[1],
    )
    target = "table" if on_table else "shelf"
    return obstacles, [gx, gy, level], f"goal on the {target}", {"target": target, "table_boxes": len(table)}


def corridor(rng):
    """A closed corridor of floor posts, 1.1-1.3 m wide (surface to surface), 2.6-3.6 m straight
    ahead then a 90-degree turn (left or right) and 1.5-2.5 m more; the goal (arm height) is
    within 0.15 m of the second leg's centre line, 0.6 m before its closed end.

    Feasible: the straight legs leave >= 0.35 m each side of the 0.40 m box; at the start and
    at the corner (axle on both centre lines) the turning circle (0.43 m) clears the walls by
    >= 0.12 m (the back wall is 0.6 m behind the start axle: 0.17 m); the goal clears the walls
    by >= 0.4 m and the end wall by 0.6 m. The posts' gaps (0.1 m) keep the box inside."""
    l1, l2, width = rng.uniform(2.0, 3.0), rng.uniform(1.5, 2.5), rng.uniform(1.1, 1.3)
    side = float(rng.choice([-1.0, 1.0]))
    h, r = width / 2 + POST_RADIUS_M, POST_RADIUS_M
    back, end = -0.6 - r, side * (l2 + 0.6 + r)
    centres = (
        _posts((back, -side * h), (l1 + h, -side * h))  # outer wall, first leg
        + _posts((l1 + h, -side * h), (l1 + h, end))  # outer wall, second leg
        + _posts((back, side * h), (l1 - h, side * h))  # inner wall, first leg
        + _posts((l1 - h, side * h), (l1 - h, end))  # inner wall, second leg
        + _posts((back, -h), (back, h))  # closed behind the start
        + _posts((l1 - h, end), (l1 + h, end))  # closed end
    )
    goal = [l1 + rng.uniform(-0.15, 0.15), side * l2, rng.uniform(0.6, 1.1)]
    text = f"corridor {width:.3f} m wide, turn {'left' if side > 0 else 'right'}"
    return _post_obstacles(centres), goal, text, {"width_m": width, "corner_x_m": l1, "side": side}


def clutter(rng):
    """The random cluttered scenes of the paper's kind (``random_scenes.py``: its docstring
    states their guarantees), with the paper's start; drawn by :func:`family_scene` directly."""
    data = random_scene_data(rng)
    return data["obstacles"], data["goal"], "random clutter", {}


#: family name -> generator(rng) -> (obstacles, goal, description, info)
FAMILIES = {
    "doorway": doorway,
    "wall_ahead": wall_ahead,
    "dense": dense,
    "between": between,
    "shelf": shelf,
    "corridor": corridor,
    "clutter": clutter,
}
#: the families of ``--family all`` and of the bench's rooms sweep
ROOM_FAMILIES = ("doorway", "wall_ahead", "dense", "between", "shelf", "corridor")


def family_scene(family: str, seed: int, index: int) -> Scene:
    """Scene ``index`` of ``family`` for ``seed``."""
    if family not in FAMILIES:
        raise ValueError(f"unknown scene family {family!r}; use one of {', '.join(FAMILIES)}")
    rng = scene_rng(seed, family, index)
    if family == "clutter":  # as random_scenes.py draws it: the paper's start, no turn
        data = dict(random_scene_data(rng), cases=_cases())
        return Scene(family, index, seed, data, {})
    obstacles, goal, text, info = FAMILIES[family](rng)
    data, phi = _scenario(rng, family, obstacles, goal, text)
    return Scene(family, index, seed, data, {**info, "turn_rad": phi})


def family_scenes(family: str, count: int, seed: int = 0) -> list[Scene]:
    return [family_scene(family, seed, i) for i in range(count)]


def uses_boxes(data: dict) -> bool:
    return any(o.get("type") == "box" for o in data.get("obstacles") or [])


def boxes_supported() -> bool:
    """Whether ``core/io/scenario.py`` reads ``type: box`` yet."""
    from .scenario import OBSTACLE_KEYS

    return "box" in OBSTACLE_KEYS


# --- independent geometry (the tests' check of the constructions) ---------------------------
def surface_distance(obstacle: dict, points) -> np.ndarray:
    """Euclidean distance (negative inside) from points (N, 3) to an obstacle mapping's surface:
    exact for spheres, cylinders and (yawed) boxes; independent of ``core/obstacles``."""
    p = np.atleast_2d(np.asarray(points, dtype=float)) - np.asarray(obstacle["center"], dtype=float)
    kind = obstacle["type"]
    if kind == "sphere":
        return np.linalg.norm(p, axis=1) - obstacle["radius"]
    if kind == "cylinder":
        q = np.stack(
            [np.hypot(p[:, 0], p[:, 1]) - obstacle["radius"], np.abs(p[:, 2]) - obstacle["height"] / 2], 1
        )
    elif kind == "box":
        c, s = math.cos(obstacle["yaw"]), math.sin(obstacle["yaw"])
        local = np.stack([c * p[:, 0] + s * p[:, 1], -s * p[:, 0] + c * p[:, 1], p[:, 2]], 1)
        q = np.abs(local) - np.asarray(obstacle["size"], dtype=float) / 2
    else:
        raise ValueError(f"no distance for obstacle type {kind!r}")
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    return outside + np.minimum(np.max(q, axis=1), 0.0)


def min_surface_distance(obstacles, points) -> float:
    points = np.atleast_2d(np.asarray(points, dtype=float))
    return min((float(surface_distance(o, points).min()) for o in obstacles), default=math.inf)


def platform_points(x: float, y: float, heading: float, spacing: float = 0.02) -> np.ndarray:
    """Points filling the platform box at an axle pose (for clearance checks)."""
    xs, ys = np.arange(-0.18, 0.38 + 1e-9, spacing), np.arange(-0.2, 0.2 + 1e-9, spacing)
    zs = np.array([0.05, 0.15, PLATFORM_TOP_M])
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    c, s = math.cos(heading), math.sin(heading)
    px, py = X.ravel(), Y.ravel()
    return np.stack([x + c * px - s * py, y + s * px + c * py, Z.ravel()], 1)


def turning_circle_points(x: float, y: float, count: int = 180) -> np.ndarray:
    """The turning disc (radius 0.43 m about the axle) at heights of the platform."""
    a = np.linspace(0.0, 2 * math.pi, count, endpoint=False)
    radii = TURN_RADIUS_M * np.linspace(0.0, 1.0, 12)
    ring = np.concatenate([np.stack([x + r * np.cos(a), y + r * np.sin(a)], 1) for r in radii])
    count = len(ring)
    return np.vstack([np.column_stack([ring, np.full(count, z)]) for z in (0.05, 0.15, PLATFORM_TOP_M)])
