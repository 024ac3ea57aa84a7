"""The end of a route: the final platform poses from which the arm reaches the goal, the arm's
approach between obstacles (the near-goal rule of ``route_search.py``), and the end-effector
path along the platform's poses (it leads when the platform drives forward, trails when it
backs up, and sweeps a circle of radius reach when the platform turns in place)."""

from __future__ import annotations

import math

import numpy as np

from dataclasses import replace

from .route_types import RouteKind, RouteRequest
from .route_geometry import (
    ArmObstacle,
    Disc,
    FloorIndex,
    Rect,
    circumradius_m,
    cores,
    platform_core_distances,
    point_items_distance,
)

#: spacing of the poses of the straight motions of the direct test and of the approach (m)
SAMPLE_SPACING_M = 0.05
#: final poses tried around the goal (headings, evenly spaced)
FINAL_POSE_CANDIDATES = 48
#: how far a final pose should keep outside the safety zones, where it can (m)
FINAL_ZONE_MARGIN_M = 0.1
#: the approach: straight ahead into the final pose (m), and the end-effector's clearance to
#: every obstacle surface along it (m)
APPROACH_M = 0.3
APPROACH_CLEARANCE_M = 0.1


def segment_clearance(a, b, center, radius_m: float) -> float:
    """Distance from the segment a-b to a ball's surface (negative: the segment enters it)."""
    a, b, center = (np.asarray(v, dtype=float) for v in (a, b, center))
    ab = b - a
    t = float(np.clip(np.dot(center - a, ab) / max(np.dot(ab, ab), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(a + t * ab - center) - radius_m)


def surface_clearance(request, points) -> float:
    """Least distance from points (L, 3) to any obstacle surface: the arm's obstacles and the
    floor items as vertical prisms."""
    best = math.inf
    if request.arm:
        best = float(np.min(arm_surface_distances(request.arm, points)))
    if request.floor:
        best = min(best, float(np.min(point_items_distance(points, request.floor))))
    return best


def arm_surface_distances(arm, points) -> np.ndarray:
    """Distance (L, M) from points (L, 3) to the surfaces of the arm's obstacles (balls at once)."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    out = np.empty((len(points), len(arm)))
    balls = [k for k, o in enumerate(arm) if o.half_sizes_m is None]
    if balls:
        centres = np.array([arm[k].center for k in balls], dtype=float)
        radii = np.array([arm[k].radius_m for k in balls], dtype=float)
        out[:, balls] = np.linalg.norm(points[:, None, :] - centres[None, :, :], axis=2) - radii
    for k, obstacle in enumerate(arm):
        if obstacle.half_sizes_m is not None:
            out[:, k] = obstacle.surface_distance(points)
    return out


def _approach_start(request, pose, approach_m: float = APPROACH_M) -> tuple[float, float, float]:
    x, y, heading = pose
    return (x - approach_m * math.cos(heading), y - approach_m * math.sin(heading), heading)


def _near_goal(request, reach_m: np.ndarray | float) -> np.ndarray:
    """Indices of the floor items that come within ``reach_m`` (per item, or one) of the goal."""
    if not request.floor:
        return np.zeros(0, dtype=int)
    rows = cores(request.floor)
    distance = np.hypot(rows[:, 0] - request.goal[0], rows[:, 1] - request.goal[1])
    return np.nonzero(distance <= np.hypot(rows[:, 2], rows[:, 3]) + reach_m)[0]


def approach_clearances(request, headings) -> np.ndarray:
    """Per final heading (H,): the least distance from the arm's approach segment (module text)
    to any obstacle surface."""
    headings = np.asarray(headings, dtype=float)
    goal = np.asarray(request.goal, dtype=float)
    t = np.linspace(0.0, 1.0, int(math.ceil(APPROACH_M / 0.02)) + 1)[None, :, None]
    back = np.stack([np.cos(headings), np.sin(headings), np.zeros_like(headings)], axis=1)[:, None, :]
    points = (goal - (1.0 - t) * APPROACH_M * back).reshape(-1, 3)
    best = np.full(len(points), np.inf)
    if request.arm:
        best = arm_surface_distances(request.arm, points).min(axis=1)
    near = _near_goal(
        request, APPROACH_M + APPROACH_CLEARANCE_M + np.array([d.radius_m for d in request.floor])
    )
    if len(near):
        best = np.minimum(best, point_items_distance(points, [request.floor[i] for i in near]).min(axis=1))
    return best.reshape(len(headings), -1).min(axis=1)


def _drive_in_is_valid(request, pose, index: FloorIndex) -> bool:
    """The platform's straight drive of ``APPROACH_M`` into ``pose`` is valid in ``index``."""
    start = np.array(_approach_start(request, pose))
    for t in np.linspace(0.0, 1.0, int(APPROACH_M / 0.02) + 1):
        p = start + t * (np.asarray(pose) - start)
        if index.clearance(p[0], p[1], pose[2]) <= 0.0:
            return False
    return True


def _final_candidates(request, radii, approach=None) -> list[tuple[tuple, bool]]:
    """(pose, arm approach clear) of the final poses valid for ``radii``, best first (see
    :func:`final_poses`); ``approach``: :func:`approach_clearances` of the headings, if known."""
    gx, gy, _ = request.goal
    px, py, _ = request.platform_pose
    straight = math.atan2(gy - py, gx - px)
    reach = request.footprint.reach_m
    headings = np.linspace(-math.pi, math.pi, FINAL_POSE_CANDIDATES, endpoint=False) + straight
    poses = np.column_stack([gx - reach * np.cos(headings), gy - reach * np.sin(headings), headings])
    poses[:, 2] = np.remainder(poses[:, 2] + math.pi, 2 * math.pi) - math.pi
    radii, zones = np.asarray(radii, dtype=float), np.array(request.floor_zone_m, dtype=float)
    near = _near_goal(request, reach + circumradius_m(request.footprint) + np.maximum(radii, zones))
    if len(near):
        distance = platform_core_distances(request.footprint, poses, [request.floor[i] for i in near])
        clear = (distance - radii[near]).min(axis=1)
        zone_clearance = (distance - zones[near]).min(axis=1)
    else:
        clear = zone_clearance = np.full(len(poses), np.inf)
    if approach is None:
        approach = approach_clearances(request, headings)
    open_ = approach >= APPROACH_CLEARANCE_M
    turn = np.abs(np.remainder(headings - straight + math.pi, 2 * math.pi) - math.pi)
    order = sorted(
        (i for i in range(len(poses)) if clear[i] > 0),
        key=lambda i: (
            not open_[i],
            zone_clearance[i] <= FINAL_ZONE_MARGIN_M,
            zone_clearance[i] <= 0,
            turn[i],
        ),
    )
    return [(tuple(float(v) for v in poses[i]), bool(open_[i])) for i in order]


def final_poses(request, radii: np.ndarray) -> list[tuple[float, float, float]]:
    """Platform poses from which the arm reaches the goal (the goal ``reach`` ahead), valid
    for the grown ``radii``, best first: the arm's approach clear, then clear of the safety
    zones by ``FINAL_ZONE_MARGIN_M`` (the law settles the platform a few centimetres from where
    the route leaves it), then outside them, then the heading closest to the straight way from
    the platform to the goal."""
    return [pose for pose, _ in _final_candidates(request, radii)]


def sample_straight(start, end, spacing_m: float = SAMPLE_SPACING_M) -> np.ndarray:
    """Poses of a differential drive going from ``start`` to ``end`` position: turn in place to
    the line, drive along it, turn in place to the final heading. (K, 3)."""
    (x0, y0, h0), (x1, y1, h1) = start, end
    length = math.hypot(x1 - x0, y1 - y0)
    line = math.atan2(y1 - y0, x1 - x0) if length > 1e-9 else h0
    poses = []
    turn = math.remainder(line - h0, 2 * math.pi)
    for t in np.linspace(0, 1, max(int(abs(turn) / 0.1), 1) + 1):
        poses.append((x0, y0, h0 + t * turn))
    for t in np.linspace(0, 1, max(int(length / spacing_m), 1) + 1):
        poses.append((x0 + t * (x1 - x0), y0 + t * (y1 - y0), line))
    turn = math.remainder(h1 - line, 2 * math.pi)
    for t in np.linspace(0, 1, max(int(abs(turn) / 0.1), 1) + 1):
        poses.append((x1, y1, line + t * turn))
    return np.array(poses)


def end_effector_path(request, platform_path: np.ndarray, approach_m: float = 0.0) -> np.ndarray:
    """End-effector points (K, 3) at the platform's poses + reach * heading, at heights blended
    from the start to the goal (reached where the last ``approach_m`` of the route begins), moved
    out of the safety zone of any obstacle at arm level; near-goal obstacles keep only
    ``APPROACH_CLEARANCE_M`` (module text). Starts at the end-effector now, ends at the goal."""
    reach = request.footprint.reach_m
    z_lo, z_hi = request.footprint.end_effector_z_m
    clearance = request.settings.arm_clearance_m
    start, goal = np.array(request.end_effector), np.array(request.goal)
    steps = np.linalg.norm(np.diff(platform_path[:, :2], axis=0), axis=1)
    swept = steps + reach * np.abs(
        np.remainder(np.diff(platform_path[:, 2]) + math.pi, 2 * math.pi) - math.pi
    )
    s = np.concatenate([[0.0], np.cumsum(swept)])
    share = s / s[-1] if s[-1] > 0 else np.linspace(0, 1, len(s))
    height_end = max(s[-1] - approach_m, 1e-9)
    height_share = np.clip(s / height_end, 0.0, 1.0) if s[-1] > 0 else share
    # only the obstacles that can come near the path (thousands may be in the scene)
    ahead = platform_path[:, :2] + reach * np.column_stack(
        [np.cos(platform_path[:, 2]), np.sin(platform_path[:, 2])]
    )
    arm = []
    if request.arm:
        centres = np.array([o.center[:2] for o in request.arm], dtype=float)
        extent = np.array(
            [
                o.zone_radius_m + clearance + (np.hypot(*o.half_sizes_m[:2]) if o.half_sizes_m else 0.0)
                for o in request.arm
            ]
        )
        from scipy.spatial import cKDTree

        nearest, _ = cKDTree(ahead).query(centres)
        arm = [o for o, d, e in zip(request.arm, nearest, extent) if d < e + 0.1]
    goal_row = goal[None, :]
    grow = [
        APPROACH_CLEARANCE_M
        if obstacle.surface_distance(goal_row)[0] < obstacle.thickness_m + clearance
        else obstacle.thickness_m + clearance
        for obstacle in arm
    ]
    points = []
    for (x, y, heading), t in zip(platform_path, height_share):
        point = np.array(
            [
                x + reach * math.cos(heading),
                y + reach * math.sin(heading),
                start[2] + t * (goal[2] - start[2]),
            ]
        )
        for obstacle, g in zip(arm, grow):
            blocked = obstacle.blocked_heights(point[0], point[1], g)
            if blocked is not None and blocked[0] < point[2] < blocked[1]:
                options = [z for z in blocked if z_lo <= z <= z_hi]
                if options:
                    point[2] = min(options, key=lambda z: abs(z - point[2]))
        points.append(point)
    points = np.array(points)
    # blend from the actual end-effector over the first 20 % of the way (it starts wherever it is)
    weight = np.clip(share / 0.2, 0.0, 1.0)[:, None]
    points = (1 - weight) * start + weight * points
    points[-1] = goal
    return points


# --- the route's clearances, and requests ---------------------------------------------------
def route_clearances(request, path: np.ndarray) -> np.ndarray:
    """Per floor item (N,): the least distance of the platform along ``path`` (K, 3) to the
    item's surface (the box's, the column's for overhead items); only the items near the path
    are measured, the others are inf."""
    out = np.full(len(request.floor), np.inf)
    if not request.floor or len(path) == 0:
        return out
    rows = cores(request.floor)
    lo, hi = path[:, :2].min(axis=0), path[:, :2].max(axis=0)
    reach = circumradius_m(request.footprint) + np.hypot(rows[:, 2], rows[:, 3]) + 1.0
    inside = (rows[:, :2] > lo - reach[:, None]) & (rows[:, :2] < hi + reach[:, None])
    near = np.nonzero(np.all(inside, axis=1))[0]
    if len(near):
        items = [request.floor[i] for i in near]
        hard = np.array([item.radius_m for item in items])
        out[near] = platform_core_distances(request.footprint, path, items).min(axis=0) - hard
    return out


def route_zone_m(route, size_m, zone_m, margin_m: float = 0.05, min_thickness_m: float = 0.05):
    """Safety-zone radii (N,) along a route (the route rule, module text): obstacle j's zone
    thickness t_j = zone_j - size_j becomes max(min(t_j, c_j - margin), t_min), c_j the route's
    ``clearance_m`` to it, never grown; what ``ObstacleSet(obstacles, route_zone_m(...))``
    takes (the zones as is without a route or for another obstacle count)."""
    size, zone = np.asarray(size_m, dtype=float), np.asarray(zone_m, dtype=float)
    if route.kind != RouteKind.ROUTE or len(route.clearance_m) != len(size):
        return zone
    thickness = zone - size
    shrunk = np.maximum(np.minimum(thickness, np.asarray(route.clearance_m) - margin_m), min_thickness_m)
    return size + np.minimum(shrunk, thickness)


def _zones(safety_zone_m, count: int) -> list[float]:
    if np.ndim(safety_zone_m) == 0:
        return [float(safety_zone_m)] * count
    zones = [float(z) for z in safety_zone_m]
    if len(zones) != count:
        raise ValueError(f"safety_zone_m has {len(zones)} values for {count} obstacles")
    return zones


def request_for(
    footprint,
    q,
    end_effector,
    goal,
    obstacles,
    safety_zone_m,
    settings,
    allow_direct: bool = True,
):
    """The route request of a robot at configuration ``q`` (x, y, heading first) among
    ``obstacles`` (shapes or scenario obstacles: ``floor_footprint(platform_top_m)`` or
    ``floor_rectangle(platform_top_m)``, ``reference_point``, ``characteristic_radius_m``);
    ``safety_zone_m``: one zone radius, or one per obstacle."""
    floor, zones, arm = [], [], []
    top = footprint.platform_top_m
    obstacles = list(obstacles)
    for obstacle, zone in zip(obstacles, _zones(safety_zone_m, len(obstacles))):
        obstacle = getattr(obstacle, "shape", obstacle)  # a scenario's obstacle -> its shape
        z_range = tuple(float(v) for v in getattr(obstacle, "axis_z_range_m", (-math.inf, math.inf)))
        radius = float(obstacle.characteristic_radius_m)
        disc = obstacle.floor_footprint(top)
        rectangle_of = getattr(obstacle, "floor_rectangle", None)
        rectangle = rectangle_of(top) if rectangle_of is not None and disc is not None else None
        if rectangle is not None and 4.0 * rectangle[2] * rectangle[3] < math.pi * disc[2] ** 2:
            # the tighter footprint: a box's own rectangle, a round shape's disc (not its square)
            floor.append(Rect(*(float(v) for v in rectangle), z_range_m=z_range))
            zones.append(max(zone - radius, 0.0))
            continue
        if disc is not None:  # the platform can touch it
            floor.append(Disc(*(float(v) for v in disc), z_range_m=z_range))
            zones.append(max(zone, float(disc[2])))
            continue
        center = tuple(float(v) for v in obstacle.reference_point)
        halves = getattr(obstacle, "half_sizes_m", None)
        yaw = float(getattr(obstacle, "yaw_rad", 0.0))
        arm.append(ArmObstacle(center, zone, radius, halves and tuple(float(v) for v in halves), yaw))
        # above the platform (the overhead rule, module text): the arm's column rises from the
        # platform's top through the arm's heights, so the column keeps out from under the item
        # (its zone, if it can); the box may pass under it. An item right above the goal (a
        # shelf's upper board) keeps the whole box out: the links rise above the end-effector
        if halves is not None:
            item = Rect(center[0], center[1], float(halves[0]), float(halves[1]), yaw, z_range)
            zones.append(max(zone - radius, 0.0))
        else:
            item = Disc(center[0], center[1], radius, z_range)
            zones.append(float(zone))
        above_goal = z_range[0] > float(goal[2]) and point_items_distance([goal], [item], True)[0, 0] < 0
        floor.append(replace(item, overhead=not above_goal))

    heading = math.remainder(float(q[2]), 2 * math.pi)  # OMPL's SE(2) yaw is in [-pi, pi]
    return RouteRequest(
        platform_pose=(float(q[0]), float(q[1]), heading),
        end_effector=tuple(float(v) for v in end_effector),
        goal=tuple(float(v) for v in goal),
        floor=tuple(floor),
        floor_zone_m=tuple(zones),
        arm=tuple(arm),
        footprint=footprint,
        settings=settings,
        allow_direct=allow_direct,
    )
