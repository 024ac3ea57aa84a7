"""Plan the way before moving: is the direct motion of law (26) free, and if not, a route.

The paper leaves the global layer out of scope (end of Sec. 3.2, ref. [28]); this module is
this package's version of it, run once when a goal arrives (and again after a stall or a
divergence), never inside the control step (``route_worker.py`` runs it beside it).

* **Direct motion.** Under (14) with equal gains the end-effector moves on the straight
  segment from where it is to the goal, and the platform ends ``reach`` short of the goal,
  facing it. The direct motion is taken as free when that segment stays outside every safety
  zone and the platform's box, swept along the straight line to its final pose (turning in
  place first), keeps ``footprint_margin_m`` and ``DIRECT_ZONE_SHARE`` of the rest of the
  zone from every obstacle it can meet (the law's platform does not drive that line exactly).
* **Route.** Otherwise OMPL plans the platform's box in SE(2) (``route_ompl.py``) to a pose from
  which the arm reaches the goal. Validity: the box clear of the floor items (discs and boxes'
  oriented rectangles, ``route_geometry.py``) grown by a margin, along the whole swept motion.
  The margin is tried from the whole safety zone down to ``footprint_margin_m``: the first
  that admits a route wins, so routes keep as far from obstacles as the scene allows.
* **The platform's kinematics** (issue 16): a differential drive turns in place and reverses.
  A search runs in ``STAGES``, each a state space of OMPL with a turning radius, the next only
  when the last found nothing at the required clearance: forward Dubins curves of 0.3 m, then
  forward Dubins curves of 5 mm (in the limit r -> 0 a Dubins path is turn in place - straight -
  turn in place: a turn by pi moves the axle by 1.6 cm), then Reeds-Shepp curves of 5 mm (the
  same with straight stretches backwards). ``Route.directions`` marks each pose +1 (forward),
  -1 (reverse) or 0 (turning in place). Measured with ``python -m mobmanip_planner.bench_route
  --compare --seeds 10`` (RRT-Connect with shortcuts, best of 3 starts, unless said; the
  validity check of ``route_geometry.py`` for all; ms p50/p95 on a shared 2-core machine, the
  median length ratio to BIT* with Dubins 0.3 m on the same scenes, and routes found of 10):

  (each cell: ms p50/p95, length ratio, found of 10)
  option                       paper scene    wall ahead    doorway       clutter       corridor
  ----------------------------------------------------------------------------------------------------
  Dubins 0.3, BIT* (before)    36/49 1.00 10  106/125 - 0   59/324 1.00 9 38/120 1.00 10 206/273 1 5
  Dubins 0.3                   22/40 0.98 10  22/24 - 0     30/54 1.01 9  83/146 .85 10 86/223 1.03 10
  Dubins 5 mm (turn in place)  20/33 0.75 10  4/5 - 10      29/59 0.90 9  67/117 .79 10 170/409 1.01 8
  Reeds-Shepp 0.3              18/29 0.76 10  4/5 - 10      27/120 .92 9  116/143 .73 10 149/488 1.03 10
  Reeds-Shepp 5 mm             21/43 0.72 10  5/5 - 10      37/106 .88 9  115/160 .79 10 176/351 1.57 10
  **kept: the three stages**   22/40 0.98 10  26/27 - 10    29/52 1.01 9  80/148 .85 10 84/195 1.03 10

  (doorway: one scene of the ten has no route for any option.) Why these: only the stages find
  routes in every family (the wall ahead needs a turn in place); the first stage keeps the
  forward, curvature-bounded routes of before where they exist, because the law's control
  ripple in the paper scene stays within 1 % with them (with Dubins 0.15 m it was 2.1 %, and
  the tiny radii spin in place at the path's speed), while the shorter routes of the small radii
  wait for the law to follow spins and reversals (``Route.directions``). The code before this
  change took 409-632 / 522-817 ms in the paper scene (its validity check was 5x slower, and
  BIT* spends its whole budget); its routes were 5.67 m (median of 10 seeds). The table's
  searches shortcut once; with the kept ``route_ompl.SHORTCUT_ROUNDS`` = 6 the paper scene's
  routes are 5.97 m (x 1.053, 20 seeds) in 31 / 41 ms (BIT* with this module's check of the
  whole swept box reaches 5.6 m only with ten times the budget, 2.5 s).
* **Near the goal** (issue 16, item 2). The rule: a goal whose distance to every obstacle
  surface is at least ``APPROACH_CLEARANCE_M`` is reached even inside safety zones. When the
  goal lies in a zone (``goal_in_zones``) the route ends with an *approach*: the search's goals
  are the poses ``APPROACH_M`` behind the final poses, and the platform drives straight into a
  final pose whose box keeps ``footprint_margin_m`` from the real floor geometry, so that the
  end-effector moves on the straight horizontal segment from A = goal - ``APPROACH_M`` along the
  final heading to the goal, and that segment keeps ``APPROACH_CLEARANCE_M`` from every obstacle
  *surface* (balls, boxes, and the floor items as vertical prisms over their height). Along the
  approach the end-effector path keeps only that clearance (not the zones) from the obstacles
  whose zone contains the goal. A goal closer to a surface than ``APPROACH_CLEARANCE_M`` gets no
  route, with the reason (the planner rejects it).
* **Above the platform** (the overhead rule). An obstacle whose bottom is above the platform's
  top (a table top, a shelf board, a ball at arm height) cannot touch the box, so the box may
  pass under it; the arm's column rises from the platform's top through the arm's heights, so
  the *column* (``Footprint.column_xy_m``, a point of the platform frame; the paper robot's
  x_r) keeps the item's floor rectangle (or disc) grown by the level's margin clear. A goal
  above a table top can then be reached from up to reach - x_r - margin = 0.285 m in from its
  edge (before: ~0.1 m, the whole box kept out). Exceptions, where the whole box keeps out as
  before: an item right above the goal (its bottom above the goal, its footprint over it: a
  shelf's upper board; the links rise above the end-effector), and robots that do not say
  where their column stands (``column_xy_m`` None). The links and the end-effector are the
  law's and the end-effector path's (below), as before.
* **Budget.** The search at the required clearance gets ``planning_checks`` times one per
  ``ITEMS_PER_BUDGET`` floor items within ``WAY_STRIP_M`` of the straight way (1 to
  ``MAX_BUDGET_SCALE``); the zone levels keep their share. Open scenes keep their budget.
* **Along the route** (for the law). ``Route.clearance_m`` gives, per obstacle, the least
  distance of the route's box (column) to its surface; :func:`route_zone_m` shrinks each zone
  to what the route keeps, as ``ObstacleSet.for_goal`` does for the goal: thickness
  max(min(t_j, c_j - 0.05), 0.05). Shrinking zones only lowers every kappa_i, so switching
  to them when a route starts never raises V of (23), and the argument (23)-(25) holds for the
  new zones from then on. (The planner has to apply it; measured with a patch, 6 scenes each:
  doorways 6, corridors 5, tables and shelves 3 instead of 1, 0 and 0 of 6, whose platforms
  are otherwise held in the zones.)
* **End-effector path.** Along the route the end-effector target is at the platform's position
  + reach * heading (it leads when the platform drives forward, trails when it backs up, sweeps
  a circle of radius reach when it turns in place), at heights blended from the start to the
  goal and lifted over (or dropped under) the safety zone of any obstacle at arm level.
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from .route_geometry import (
    ArmObstacle,
    Disc,
    FloorIndex,
    Rect,
    PlatformIndex,
    box_clearance,
    cores,
    overhead_mask,
    platform_clearance,
    point_items_distance,
    segment_points,
)
from .route_final import (
    APPROACH_CLEARANCE_M,
    arm_surface_distances,
    APPROACH_M,
    FINAL_POSE_CANDIDATES,
    SAMPLE_SPACING_M,
    _approach_start,
    _drive_in_is_valid,
    _final_candidates,
    approach_clearances,
    end_effector_path,
    final_poses,
    request_for,
    route_clearances,
    route_zone_m,
    sample_straight,
    segment_clearance,
    surface_clearance,
)
from .route_ompl import Budget, directions, ompl_modules, search_se2
from .route_types import Footprint, Route, RouteKind, RouteRequest

__all__ = [
    "APPROACH_CLEARANCE_M",
    "APPROACH_M",
    "ArmObstacle",
    "Disc",
    "Footprint",
    "Rect",
    "Route",
    "RouteRequest",
    "SearchOptions",
    "box_clearance",
    "direct_is_free",
    "end_effector_path",
    "final_poses",
    "path_length_m",
    "plan_route",
    "request_for",
    "route_clearances",
    "route_zone_m",
    "sample_straight",
    "segment_clearance",
]

_ompl = ompl_modules  # the worker's warm-up imports OMPL through this name

#: the stages of a search, each a state space and its turning radius (m), tried in turn at the
#: required clearance (the safety-zone levels try the first only): forward Dubins curves of
#: 0.3 m (smooth: the law's control ripple stays within 1 % in the paper scene; 0.15 m gave
#: 2.1 %), then forward with turns in place, then Reeds-Shepp, reversing, with turns in place
STAGES = (("dubins", 0.3), ("dubins", 0.005), ("reeds_shepp", 0.005))
#: the OMPL planner, with path simplification (shortcuts) after each solution, and how many
#: times it starts afresh (within the budget) for a shorter way round
PLANNER = "RRTConnect"
RESTARTS = 3
#: the share of ``planning_checks`` a search keeping (part of) the safety zones gets
ZONE_LEVEL_BUDGET_SHARE = 0.3
#: the direct motion's swept box keeps this share of the safety zones beyond the footprint
#: margin (a dense scene's direct motion with the margin alone passed 0.063 m from a cylinder,
#: its push asking for 1.9 x a control limit; with 0.5 that scene gets a route and is reached)
DIRECT_ZONE_SHARE = 0.5
#: the search budget at the required clearance grows with the scene: ``planning_checks`` per
#: this many floor items within ``WAY_STRIP_M`` of the straight way (at least once, at most
#: ``MAX_BUDGET_SCALE`` times): a corridor of 47 posts found no route with 5000 checks, one
#: with 20000; the paper scene keeps 5000, and so do scattered obstacles of constant density
ITEMS_PER_BUDGET = 10
MAX_BUDGET_SCALE = 6.0
WAY_STRIP_M = 1.5
#: final poses handed to one search as its goals
SEARCH_GOALS = 8
#: the search area: start and goal's bounding box grown by this and half their distance (m),
#: capped at ``MAX_AREA_SIDE_M``
AREA_BORDER_M = 2.0
MAX_AREA_SIDE_M = 100.0
#: indexed scenes kept across requests (the static scene is indexed once)
INDEX_CACHE = 8


@dataclass(frozen=True)
class SearchOptions:
    """How a route is searched (the measured alternatives of the module text)."""

    stages: tuple[tuple[str, float], ...] = STAGES
    planner: str = PLANNER
    simplify: bool = True
    restarts: int = RESTARTS


# --- geometry ---------------------------------------------------------------------------------
def _index(request: RouteRequest, radii, _cache=OrderedDict()) -> FloorIndex | PlatformIndex:
    """The floor items grown to ``radii``, indexed (overhead items against the column); kept
    across requests of the same scene."""
    rows = cores(request.floor)
    radii = np.asarray(radii, dtype=float)
    above = overhead_mask(request.footprint, request.floor)
    key = (request.footprint, rows.tobytes(), radii.tobytes(), above.tobytes())
    index = _cache.get(key)
    if index is None:
        if above.any():
            index = PlatformIndex(request.footprint, rows, radii, above)
        else:
            index = FloorIndex(request.footprint, rows, radii)
        _cache[key] = index
        while len(_cache) > INDEX_CACHE:
            _cache.popitem(last=False)
    _cache.move_to_end(key)
    return index


def direct_is_free(request: RouteRequest) -> bool:
    """The direct motion of law (26) is free: the end-effector's segment outside every safety zone,
    the platform's box clear of every obstacle it can meet (see the module text)."""
    points = segment_points(request.end_effector, request.goal, 0.02)
    if request.arm:
        thickness = np.array([o.thickness_m for o in request.arm])
        if np.any(arm_surface_distances(request.arm, points).min(axis=0) <= thickness):
            return False
    if request.floor:
        hard = np.array([d.radius_m for d in request.floor])
        rows, zones = cores(request.floor), np.array(request.floor_zone_m)
        lo, hi = points[:, :2].min(axis=0), points[:, :2].max(axis=0)
        extent = np.hypot(rows[:, 2], rows[:, 3]) + np.maximum(zones, hard)
        near = np.nonzero(
            np.all((rows[:, :2] > lo - extent[:, None]) & (rows[:, :2] < hi + extent[:, None]), 1)
        )[0]
        items = [request.floor[i] for i in near]
        surface = point_items_distance(points, items, horizontal=True).min(axis=0) if items else np.inf
        if np.any(surface <= zones[near] - hard[near]):  # inside a zone
            return False
    required = np.array([d.radius_m for d in request.floor]) + request.settings.footprint_margin_m
    # the law's platform does not drive the straight line exactly: keep a share of the zones
    required = required + DIRECT_ZONE_SHARE * np.maximum(np.array(request.floor_zone_m) - required, 0.0)
    finals = final_poses(request, required)
    if not finals:
        return False
    index = _index(request, required)
    return all(index.clearance(*pose) > 0 for pose in sample_straight(request.platform_pose, finals[0]))


def _search_area(request: RouteRequest) -> tuple[np.ndarray, np.ndarray]:
    """The box around the start and the goal, grown by ``AREA_BORDER_M`` and half their distance
    (not the whole scene: among thousands of obstacles the samples stay where the way is)."""
    points = np.array([request.platform_pose[:2], request.goal[:2]], dtype=float)
    border = AREA_BORDER_M + 0.5 * float(np.linalg.norm(points[1] - points[0]))
    lo, hi = points.min(axis=0) - border, points.max(axis=0) + border
    centre = 0.5 * (lo + hi)
    half = np.minimum(0.5 * (hi - lo), MAX_AREA_SIDE_M / 2)
    return centre - half, centre + half


def budget_scale(request: RouteRequest) -> float:
    """How many times ``planning_checks`` the search at the required clearance gets: one per
    ``ITEMS_PER_BUDGET`` floor items within ``WAY_STRIP_M`` of the straight way (module text)."""
    if not request.floor:
        return 1.0
    rows = cores(request.floor)
    a, b = np.asarray(request.platform_pose[:2], float), np.asarray(request.goal[:2], float)
    ab = b - a
    t = np.clip((rows[:, :2] - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    off = np.linalg.norm(rows[:, :2] - (a + t[:, None] * ab), axis=1) - np.hypot(rows[:, 2], rows[:, 3])
    near = np.count_nonzero(off <= WAY_STRIP_M)
    return float(np.clip(near / ITEMS_PER_BUDGET, 1.0, MAX_BUDGET_SCALE))


def _never() -> bool:
    return False


def path_length_m(poses: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1))) if len(poses) > 1 else 0.0


def goal_in_zones(request: RouteRequest) -> bool:
    """The goal lies within a safety zone (plus the arm's clearance) of an obstacle at arm level,
    or within the zone of a floor item: the route then ends with the arm's approach."""
    goal = np.array([request.goal])
    clearance = request.settings.arm_clearance_m
    if any(o.surface_distance(goal)[0] < o.thickness_m + clearance for o in request.arm):
        return True
    if not request.floor:
        return False
    distance = point_items_distance(goal, request.floor)[0]
    hard = np.array([item.radius_m for item in request.floor])
    return bool(np.any(distance < np.array(request.floor_zone_m) - hard))


def _route_at(request, radii, options: SearchOptions, budget: Budget, seed: int, approach, stages):
    """Platform poses and directions of a route valid for ``radii``; with ``approach_m`` > 0 the
    route ends with the arm's approach (a straight drive of that length into the final pose)."""
    index = _index(request, radii)
    approach_m = APPROACH_M if goal_in_zones(request) else 0.0
    finals = [
        pose
        for pose, clear in _final_candidates(request, radii, approach)
        if not approach_m or (clear and _drive_in_is_valid(request, pose, index))
    ]
    if not finals:
        return None
    finals = finals[:SEARCH_GOALS]
    goals = [_approach_start(request, pose, approach_m) for pose in finals]
    lo, hi = _search_area(request)
    found = None
    for space_kind, radius_m in stages:
        if found is not None:
            break
        found = search_se2(
            index,
            lo,
            hi,
            request.platform_pose,
            goals,
            space_kind=space_kind,
            turning_radius_m=radius_m,
            planner=options.planner,
            budget=budget.renewed(),
            seed=seed,
            simplify=options.simplify,
            restarts=options.restarts,
        )
    if found is None:
        return None
    poses, _ = found
    if approach_m:
        end = poses[-1]
        final = finals[int(np.argmin([np.hypot(g[0] - end[0], g[1] - end[1]) for g in goals]))]
        steps = max(int(math.ceil(approach_m / SAMPLE_SPACING_M)), 1)
        tail = [
            (end[0] + t * (final[0] - end[0]), end[1] + t * (final[1] - end[1]), final[2])
            for t in np.linspace(0.0, 1.0, steps + 1)[1:]
        ]
        poses = np.vstack([poses, tail])
    return poses, directions(poses), approach_m


def plan_route(request: RouteRequest, superseded=_never, options: SearchOptions | None = None) -> Route:
    """The decision for a goal: direct, a route, or none (with the reason). A search whose
    request ``superseded()`` says was replaced stops at once (its answer is then never used)."""
    options = options or SearchOptions()
    started = time.perf_counter()

    def no_way(reason: str) -> Route:
        return Route(RouteKind.NONE, reason=reason, search_s=time.perf_counter() - started)

    if request.allow_direct and direct_is_free(request):
        return Route(RouteKind.DIRECT, search_s=time.perf_counter() - started)
    goal_clearance = surface_clearance(request, np.array([request.goal]))
    if goal_clearance < APPROACH_CLEARANCE_M:
        return no_way(
            (
                f"the goal is {goal_clearance:.3f} m from an obstacle's surface, closer than the "
                f"approach clearance {APPROACH_CLEARANCE_M:.2f} m"
            )
        )
    hard = np.array([d.radius_m for d in request.floor])
    zones = np.array(request.floor_zone_m)
    settings = request.settings
    straight = math.atan2(
        request.goal[1] - request.platform_pose[1], request.goal[0] - request.platform_pose[0]
    )
    approach = approach_clearances(
        request, np.linspace(-math.pi, math.pi, FINAL_POSE_CANDIDATES, endpoint=False) + straight
    )
    required = hard + settings.footprint_margin_m
    start_clearance = platform_clearance(request.footprint, request.platform_pose, request.floor, hard)
    # from outside every safety zone down to the required clearance (or what the start has)
    radii_of = [required + level * np.maximum(zones - required, 0.0) for level in (1.0, 0.5, 0.0)]
    scale = budget_scale(request)
    if 0.0 < start_clearance < settings.footprint_margin_m:
        radii_of.append(hard + 0.8 * start_clearance)
    for level, radii in enumerate(radii_of):
        if superseded():
            return no_way("superseded by a newer request")
        # the zones are worth a share of the budget, the required clearance all of it, and only
        # there the later stages (turns in place, reversing)
        at_zone = level < 2
        share = ZONE_LEVEL_BUDGET_SHARE if at_zone else 1.0
        checks = share * settings.planning_checks * (1.0 if at_zone else scale)
        budget = Budget(int(checks), settings.planning_time_s, superseded)
        found = _route_at(
            request,
            radii,
            options,
            budget,
            settings.seed + level,
            approach,
            options.stages[: 1 if at_zone else None],
        )
        if found is None:
            continue
        path, heading_of, approach_m = found
        margin = float(np.min(radii - hard)) if len(hard) else math.inf
        return Route(
            RouteKind.ROUTE,
            platform_path=path,
            end_effector_path=end_effector_path(request, path, approach_m),
            margin_m=margin,
            search_s=time.perf_counter() - started,
            directions=heading_of,
            clearance_m=route_clearances(request, path),
        )
    x, y, _ = request.platform_pose
    return no_way(
        (
            f"no route for the platform's box from ({x:.2f}, {y:.2f}) m to a pose that reaches "
            f"the goal, with {settings.footprint_margin_m:.2f} m clearance to floor obstacles"
        )
    )
