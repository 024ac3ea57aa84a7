"""Plan the way before moving: is the direct motion of law (26) free, and if not, a route.

The paper leaves the global layer out of scope (end of Sec. 3.2, ref. [28]); this module is
this package's version of it, run once when a goal arrives (and again after a stall or a
divergence), never inside the control step (``route_worker.py`` runs it beside it).

* **Direct motion.** Under (14) with equal gains the end-effector moves on the straight
  segment from where it is to the goal, and the platform ends ``reach`` short of the goal,
  facing it. The direct motion is taken as free when that segment stays outside every safety
  zone and the platform's box, swept along the straight line to its final pose (turning in
  place first), keeps ``footprint_margin_m`` from every obstacle it can meet (inside a safety
  zone the push of (21) acts smoothly; only routes keep out of the zones where they can).
* **Route.** Otherwise OMPL plans the platform's box in SE(2) with Dubins curves of a small
  turning radius (a differential drive turns in place; forward motion keeps the end-effector
  ahead), to one of the final poses from which the arm reaches the goal, preferring poses
  outside every safety zone. Validity: the box, inflated by a margin, clear of the floor
  footprint of every obstacle low enough to touch the platform. The margin is tried from the
  whole safety zone down to ``footprint_margin_m``: the first that admits a route wins, so
  routes keep as far from obstacles as the scene allows.
* **End-effector path.** Along the route the end-effector target leads the platform by the
  reach the index prefers, at heights blended from the start to the goal and lifted over (or
  dropped under) the safety zone of any obstacle at arm level that the path would enter.

Why OMPL and not the grid A* this package had: on the paper's scene one Dubins route query
(RRT-Connect + simplification) takes a few milliseconds, reasons about the box and its
heading (a grid over positions cannot), and its memory does not grow with the scene's size;
the A* grid was 61 ms per query, planar, and allocated in proportion to the scene's area.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .settings import RouteSettings

#: the Dubins turning radius of routes (m): a differential drive could turn in place, but the
#: end-effector leads the platform by its reach and sweeps wide in tight turns
TURNING_RADIUS_M = 0.3
#: spacing of the poses at which a route's validity and end-effector path are sampled (m)
SAMPLE_SPACING_M = 0.05
#: final poses tried around the goal (headings, evenly spaced)
FINAL_POSE_CANDIDATES = 48
#: how far a final pose should keep outside the safety zones, where it can (m)
FINAL_ZONE_MARGIN_M = 0.1
#: the OMPL planner: asymptotically optimal (RRT-Connect's routes were 30-170 % longer and
#: varied as much between runs; PRM* deadlocks with a Python validity checker, its roadmap
#: thread needs the GIL)
PLANNER = "BITstar"
#: the search area: the scene's bounding box grown by this (m), capped at ``MAX_AREA_SIDE_M``
AREA_BORDER_M = 2.0
MAX_AREA_SIDE_M = 100.0


@dataclass(frozen=True)
class Footprint:
    """What route planning needs to know of a robot (from its ``RobotModel``)."""

    box_x_m: tuple[float, float]  # platform box in its frame, x forward
    box_y_m: tuple[float, float]
    platform_top_m: float  # obstacles whose bottom is above meet only the arm
    reach_m: float  # platform centre -> end-effector, horizontally, at rest
    end_effector_z_m: tuple[float, float] = (-math.inf, math.inf)  # reachable height band

    @classmethod
    def of(cls, model) -> "Footprint":
        band = model.end_effector_height_range() if hasattr(model, "end_effector_height_range") else None
        (x0, x1), (y0, y1) = model.platform_box_m()
        return cls(
            (x0, x1),
            (y0, y1),
            float(model.platform_top_m()),
            float(model.nominal_reach_m()),
            tuple(float(v) for v in band) if band is not None else (-math.inf, math.inf),
        )


@dataclass(frozen=True)
class Disc:
    """An obstacle's footprint on the floor: centre (x, y) and radius (m)."""

    x: float
    y: float
    radius_m: float


@dataclass(frozen=True)
class ArmObstacle:
    """An obstacle above the platform, as the end-effector path sees it: a ball (centre,
    radius of its safety zone)."""

    center: tuple[float, float, float]
    zone_radius_m: float


@dataclass(frozen=True)
class RouteRequest:
    """Everything a route search needs; plain data, so it can be sent to a worker process."""

    platform_pose: tuple[float, float, float]  # (x, y, heading) now
    end_effector: tuple[float, float, float]  # f(q) now
    goal: tuple[float, float, float]
    floor: tuple[Disc, ...]  # obstacle footprints that can touch the platform
    floor_zone_m: tuple[float, ...]  # their safety-zone radii (from the axis)
    arm: tuple[ArmObstacle, ...]  # obstacles the end-effector path must pass
    footprint: Footprint
    settings: RouteSettings = field(default_factory=RouteSettings)
    allow_direct: bool = True  # False after the direct motion stalled


@dataclass(frozen=True)
class Route:
    """The decision of a search: ``direct`` (law (26) alone), ``route`` (follow the waypoints)
    or ``none`` (no way found; ``reason`` says why)."""

    kind: str
    platform_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (K, 3) poses
    end_effector_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (K, 3)
    margin_m: float = float("nan")
    reason: str = ""
    search_s: float = 0.0


# --- geometry ---------------------------------------------------------------------------------
def box_clearance(footprint: Footprint, pose, discs: tuple[Disc, ...], radii: np.ndarray) -> float:
    """Least distance from the platform's box at ``pose`` to the discs of ``radii`` (negative:
    overlap)."""
    if not discs:
        return math.inf
    x, y, heading = pose
    c, s = math.cos(heading), math.sin(heading)
    centres = np.array([(d.x, d.y) for d in discs])
    dx, dy = centres[:, 0] - x, centres[:, 1] - y
    local_x, local_y = c * dx + s * dy, -s * dx + c * dy  # disc centres in the box frame
    (x0, x1), (y0, y1) = footprint.box_x_m, footprint.box_y_m
    gap_x = np.maximum(np.maximum(x0 - local_x, local_x - x1), 0.0)
    gap_y = np.maximum(np.maximum(y0 - local_y, local_y - y1), 0.0)
    inside = (gap_x == 0) & (gap_y == 0)
    depth = np.minimum.reduce([local_x - x0, x1 - local_x, local_y - y0, y1 - local_y])
    distance = np.where(inside, -depth, np.hypot(gap_x, gap_y))
    return float(np.min(distance - radii))


def segment_clearance(a, b, center, radius_m: float) -> float:
    """Distance from the segment a-b to a ball's surface (negative: the segment enters it)."""
    a, b, center = (np.asarray(v, dtype=float) for v in (a, b, center))
    ab = b - a
    t = float(np.clip(np.dot(center - a, ab) / max(np.dot(ab, ab), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(a + t * ab - center) - radius_m)


def final_poses(request: RouteRequest, radii: np.ndarray) -> list[tuple[float, float, float]]:
    """Platform poses from which the arm reaches the goal (the goal ``reach`` ahead), valid
    for the disc ``radii``, best first: clear of the safety zones by ``FINAL_ZONE_MARGIN_M``
    (the law settles the platform a few centimetres from where the route leaves it), then
    outside them, then the heading closest to the straight way from the platform to the goal."""
    gx, gy, _ = request.goal
    px, py, _ = request.platform_pose
    straight = math.atan2(gy - py, gx - px)
    reach = request.footprint.reach_m
    zones = np.array(request.floor_zone_m)
    candidates = []
    for heading in np.linspace(-math.pi, math.pi, FINAL_POSE_CANDIDATES, endpoint=False) + straight:
        pose = (
            gx - reach * math.cos(heading),
            gy - reach * math.sin(heading),
            math.remainder(heading, 2 * math.pi),
        )
        if box_clearance(request.footprint, pose, request.floor, radii) <= 0:
            continue
        zone_clearance = box_clearance(request.footprint, pose, request.floor, zones)
        turn = abs(math.remainder(heading - straight, 2 * math.pi))
        candidates.append((zone_clearance <= FINAL_ZONE_MARGIN_M, zone_clearance <= 0, turn, pose))
    return [pose for *_, pose in sorted(candidates, key=lambda c: c[:3])]


def sample_straight(start, end, spacing_m: float = SAMPLE_SPACING_M) -> np.ndarray:
    """Poses of a differential drive going from ``start`` to ``end`` position: turn in place to
    the line, drive along it, turn in place to the final heading. (K, 3)."""
    (x0, y0, h0), (x1, y1, h1) = start, end
    length = math.hypot(x1 - x0, y1 - y0)
    line = math.atan2(y1 - y0, x1 - x0) if length > 1e-9 else h0
    poses = []
    for h_from, h_to in ((h0, line),):
        turn = math.remainder(h_to - h_from, 2 * math.pi)
        for t in np.linspace(0, 1, max(int(abs(turn) / 0.1), 1) + 1):
            poses.append((x0, y0, h_from + t * turn))
    for t in np.linspace(0, 1, max(int(length / spacing_m), 1) + 1):
        poses.append((x0 + t * (x1 - x0), y0 + t * (y1 - y0), line))
    turn = math.remainder(h1 - line, 2 * math.pi)
    for t in np.linspace(0, 1, max(int(abs(turn) / 0.1), 1) + 1):
        poses.append((x1, y1, line + t * turn))
    return np.array(poses)


def direct_is_free(request: RouteRequest) -> bool:
    """The direct motion of law (26) is free: the end-effector's segment outside every safety zone,
    the platform's box clear of every obstacle it can meet (see the module text)."""
    for obstacle in request.arm:
        if (
            segment_clearance(request.end_effector, request.goal, obstacle.center, obstacle.zone_radius_m)
            <= 0
        ):
            return False
    zones = np.array(request.floor_zone_m)
    for disc, zone in zip(request.floor, zones):
        if (
            segment_clearance(
                (*request.end_effector[:2], 0.0), (*request.goal[:2], 0.0), (disc.x, disc.y, 0.0), zone
            )
            <= 0
        ):
            return False
    # the platform: its box clear of the obstacles by the required margin (inside a zone the
    # push of (21) acts smoothly, which is the paper's method; only a route needs the zones kept)
    required = np.array([d.radius_m for d in request.floor]) + request.settings.footprint_margin_m
    finals = final_poses(request, required)
    if not finals:
        return False
    poses = sample_straight(request.platform_pose, finals[0])
    return all(box_clearance(request.footprint, pose, request.floor, required) > 0 for pose in poses)


# --- the search -------------------------------------------------------------------------------
def _ompl():
    """OMPL's modules, quiet."""
    from ompl import base as ob, geometric as og, util as ou

    ou.setLogLevel(ou.LOG_ERROR)
    return ob, og


def _seed_ompl(seed: int) -> None:
    """Re-seed OMPL's seed generator, so that the random number generators of the next search
    (its planner's and samplers', created after this call) draw the same numbers whatever the
    process searched before: a request's route depends on the request alone. (OMPL logs an
    error for a re-seed after the first numbers were drawn; here that is the intent.)"""
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)  # 0 is not a valid seed
    ou.setLogLevel(ou.LOG_ERROR)


def _search_area(request: RouteRequest) -> tuple[np.ndarray, np.ndarray]:
    points = [request.platform_pose[:2], request.goal[:2]] + [(d.x, d.y) for d in request.floor]
    points = np.array(points, dtype=float)
    lo, hi = points.min(axis=0) - AREA_BORDER_M, points.max(axis=0) + AREA_BORDER_M
    centre = 0.5 * (lo + hi)
    half = np.minimum(0.5 * (hi - lo), MAX_AREA_SIDE_M / 2)
    return centre - half, centre + half


def _never() -> bool:
    return False


def _dubins_route(
    request: RouteRequest,
    radii: np.ndarray,
    planner: str,
    checks: int,
    time_s: float,
    seed: int,
    superseded=_never,
) -> np.ndarray | None:
    """A Dubins route (K, 3) of the box, valid for the disc ``radii``, by OMPL's ``planner``
    within ``checks`` validity checks (so that a search does not depend on the machine's
    load) and at most ``time_s``, its random numbers seeded with ``seed``, or None; it stops
    as soon as ``superseded()`` is true."""
    finals = final_poses(request, radii)
    if not finals:
        return None
    ob, og = _ompl()
    _seed_ompl(seed)
    space = ob.DubinsStateSpace(TURNING_RADIUS_M)
    lo, hi = _search_area(request)
    bounds = ob.RealVectorBounds(2)
    for axis in range(2):
        bounds.setLow(axis, float(lo[axis]))
        bounds.setHigh(axis, float(hi[axis]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    footprint, floor = request.footprint, request.floor

    calls = [0]

    def valid(state) -> bool:
        calls[0] += 1
        return box_clearance(footprint, (state.getX(), state.getY(), state.getYaw()), floor, radii) > 0

    setup.setStateValidityChecker(valid)
    info = setup.getSpaceInformation()
    info.setStateValidityCheckingResolution(SAMPLE_SPACING_M / space.getMaximumExtent())
    start = space.allocState()
    start.setX(request.platform_pose[0])
    start.setY(request.platform_pose[1])
    start.setYaw(request.platform_pose[2])
    if not valid(start):
        return None
    goals = ob.GoalStates(info)
    for pose in finals[:8]:
        state = space.allocState()
        state.setX(pose[0])
        state.setY(pose[1])
        state.setYaw(pose[2])
        goals.addState(state)
    setup.setStartState(start)
    setup.setGoal(goals)
    setup.setPlanner(getattr(og, planner)(info))
    deadline = time.perf_counter() + time_s
    done = ob.PlannerTerminationCondition(
        lambda: calls[0] >= checks or time.perf_counter() > deadline or superseded()
    )
    if not setup.solve(done) or not setup.haveExactSolutionPath():
        return None
    setup.simplifySolution()
    path = setup.getSolutionPath()
    path.interpolate(max(int(path.length() / SAMPLE_SPACING_M), 2))
    poses = np.array(
        [(s.getX(), s.getY(), s.getYaw()) for s in (path.getState(i) for i in range(path.getStateCount()))]
    )
    if any(box_clearance(footprint, pose, floor, radii) <= 0 for pose in poses):
        return None
    return poses


def path_length_m(poses: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1))) if len(poses) > 1 else 0.0


def end_effector_path(request: RouteRequest, platform_path: np.ndarray) -> np.ndarray:
    """End-effector points (K, 3) leading the platform's poses by the reach, at heights blended
    from the start to the goal, moved out of the safety zone of any obstacle at arm level.
    Starts at the end-effector's position now and ends at the goal."""
    reach = request.footprint.reach_m
    z_lo, z_hi = request.footprint.end_effector_z_m
    clearance = request.settings.arm_clearance_m
    start, goal = np.array(request.end_effector), np.array(request.goal)
    steps = np.linalg.norm(np.diff(platform_path[:, :2], axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(steps)])
    share = s / s[-1] if s[-1] > 0 else np.linspace(0, 1, len(s))
    points = []
    for (x, y, heading), t in zip(platform_path, share):
        point = np.array(
            [
                x + reach * math.cos(heading),
                y + reach * math.sin(heading),
                start[2] + t * (goal[2] - start[2]),
            ]
        )
        for obstacle in request.arm:
            c = np.array(obstacle.center)
            horizontal = math.hypot(point[0] - c[0], point[1] - c[1])
            zone = obstacle.zone_radius_m + clearance
            if horizontal < zone and abs(point[2] - c[2]) < math.sqrt(zone**2 - horizontal**2):
                rise = math.sqrt(zone**2 - horizontal**2)
                above, below = c[2] + rise, c[2] - rise
                options = [z for z in (above, below) if z_lo <= z <= z_hi]
                if options:
                    point[2] = min(options, key=lambda z: abs(z - point[2]))
        points.append(point)
    points = np.array(points)
    # blend from the actual end-effector over the first 20 % of the way (it starts wherever it is)
    weight = np.clip(share / 0.2, 0.0, 1.0)[:, None]
    points = (1 - weight) * start + weight * points
    points[-1] = goal
    return points


def plan_route(request: RouteRequest, superseded=_never) -> Route:
    """The decision for a goal: direct, a route, or none (with the reason). A search whose
    request ``superseded()`` says was replaced stops at once (its answer is then never used)."""
    started = time.perf_counter()
    if request.allow_direct and direct_is_free(request):
        return Route("direct", search_s=time.perf_counter() - started)
    hard = np.array([d.radius_m for d in request.floor])
    zones = np.array(request.floor_zone_m)
    settings = request.settings
    required = hard + settings.footprint_margin_m
    start_clearance = box_clearance(request.footprint, request.platform_pose, request.floor, hard)
    # from outside every safety zone down to the required clearance (or what the start has)
    radii_of = [required + level * np.maximum(zones - required, 0.0) for level in (1.0, 0.5, 0.0)]
    if 0.0 < start_clearance < settings.footprint_margin_m:
        radii_of.append(hard + 0.8 * start_clearance)
    for level, radii in enumerate(radii_of):
        if superseded():
            return Route(
                "none", reason="superseded by a newer request", search_s=time.perf_counter() - started
            )
        path = _dubins_route(
            request,
            radii,
            PLANNER,
            settings.planning_checks,
            settings.planning_time_s,
            seed=settings.seed + level,
            superseded=superseded,
        )
        if path is None:
            continue
        margin = float(np.min(radii - hard)) if len(hard) else math.inf
        return Route(
            "route",
            platform_path=path,
            end_effector_path=end_effector_path(request, path),
            margin_m=margin,
            search_s=time.perf_counter() - started,
        )
    x, y, _ = request.platform_pose
    return Route(
        "none",
        reason=(
            f"no route for the platform's box from ({x:.2f}, {y:.2f}) m to a pose that reaches "
            f"the goal, with {settings.footprint_margin_m:.2f} m clearance to floor obstacles"
        ),
        search_s=time.perf_counter() - started,
    )


def request_for(
    footprint: Footprint,
    q,
    end_effector,
    goal,
    obstacles,
    safety_zone_m: float,
    settings: RouteSettings,
    allow_direct: bool = True,
) -> RouteRequest:
    """The route request of a robot at configuration ``q`` (x, y, heading first) among
    ``obstacles`` (shapes or scenario obstacles: ``floor_footprint(platform_top_m)``,
    ``reference_point``, ``characteristic_radius_m``)."""
    floor, zones, arm = [], [], []
    top = footprint.platform_top_m
    for obstacle in obstacles:
        obstacle = getattr(obstacle, "shape", obstacle)  # a scenario's obstacle -> its shape
        disc = obstacle.floor_footprint(top)
        if disc is not None:  # the platform can touch it
            floor.append(Disc(*(float(v) for v in disc)))
            zones.append(max(safety_zone_m, float(disc[2])))
            continue
        center = tuple(float(v) for v in obstacle.reference_point)
        arm.append(ArmObstacle(center, float(safety_zone_m)))
        # above the platform: the arm's column rises from the platform's top through the arm's
        # heights, so the platform keeps the column out from under it (its zone, if it can)
        floor.append(Disc(center[0], center[1], float(obstacle.characteristic_radius_m)))
        zones.append(float(safety_zone_m))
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
