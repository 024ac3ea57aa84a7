"""The plan being followed and the route it follows: two of the planner's parts
(``planner.py``), each with one job.

:class:`Plan`: the planned state (q, q_dot) that law (26) integrates, the target it tracks
(the goal, a point held at rest while a route is searched, or the moving target of a route's
path, ``target_path.py``) and the route's speed from the control limits.

:class:`RouteFollower`: the obstacles as the route search sees them, the worker where searches
run (``route_worker.py``; never inside the control step) and whether a decision is pending.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..law.planning_law import PlanningLaw
from ..obstacles.avoidance import Avoidance
from ..obstacles.obstacle_set import ObstacleSet

from .protocols import RouteWorker
from .route_final import route_zone_m
from .route_search import Footprint, request_for
from .settings import RouteSettings
from .target_path import PathTarget

_ZERO3 = np.zeros(3)


class Plan:
    """The planned motion (module docstring); ``q`` is None until the plan starts somewhere."""

    def __init__(self, n: int):
        self.n = n
        self.q: np.ndarray | None = None
        self.q_dot: np.ndarray | None = None
        self.target = None  # (P, P_dot, P_ddot) the law tracks
        self.path: PathTarget | None = None  # a route's end-effector path, when one is followed
        self.speed_cap = 0.0  # the route's speed from the control limits (m/s)
        self.stopping = None  # (point, speed, direction, deceleration) of a braking target

    @property
    def empty(self) -> bool:
        return self.q is None

    @property
    def on_route(self) -> bool:
        return self.path is not None and not self.path.finished

    def restart(self, q, q_dot=None) -> None:
        """Plan from (q, q_dot), at rest unless ``q_dot`` is given: the law's initial conditions
        (17) have E_dot = 0, and from an arbitrary measured velocity its solution can leave the
        index's maximum (seen live: a plan resumed at 0.57 rad/s of the last joint spun the arm
        and diverged)."""
        self.q = np.array(q, dtype=float)
        self.q_dot = np.zeros(self.n) if q_dot is None else np.array(q_dot, dtype=float)

    def wait_at(self, point) -> None:
        """Hold the target at rest at ``point`` (no path): until a route decision arrives."""
        self.path, self.stopping = None, None
        self.target = (np.asarray(point, dtype=float), _ZERO3, _ZERO3)

    def brake_along(self, point, velocity, deceleration_m_s2: float) -> None:
        """A target that starts at ``point`` with ``velocity`` and comes to rest on the line of
        its motion at ``deceleration_m_s2`` (no path): a planned stop along the plan, not a
        target pinned at once (which asked for several times the control limits)."""
        velocity = np.asarray(velocity, dtype=float)
        speed = float(np.linalg.norm(velocity))
        if speed < 1e-6:
            self.wait_at(point)
            return
        self.path = None
        self.stopping = (np.asarray(point, dtype=float), speed, velocity / speed, float(deceleration_m_s2))
        self.target = (self.stopping[0], velocity, -self.stopping[2] * deceleration_m_s2)

    def follow_path(self, path: PathTarget, end_effector_velocity=None) -> None:
        """Follow ``path``; with the planned ``end_effector_velocity`` (a re-plan while moving)
        its target starts at that speed along the path (at most the path's own limit), so the
        switch-over keeps the planned motion, and its controls, continuous."""
        speed = 0.0
        segment = getattr(path, "segment", None)
        if end_effector_velocity is not None and segment is not None and not segment.finished:
            tangent = np.asarray(segment.at(segment.s)[1], dtype=float)
            along = float(np.dot(np.asarray(end_effector_velocity, dtype=float), tangent))
            speed = float(np.clip(along, 0.0, segment.speed_limit(segment.s)))
            segment.s_dot = speed
        self.path, self.speed_cap, self.target, self.stopping = path, speed, path.target(), None

    def advance_target(self, period_s: float, lag_factor: float) -> None:
        """Move a route's target on by one period (the goal stays where it is)."""
        if self.path is not None:
            self.target = self.path.advance(period_s, self.speed_cap * lag_factor)
        elif self.stopping is not None:
            point, speed, direction, decel = self.stopping
            new_speed = max(speed - decel * period_s, 0.0)
            point = point + direction * 0.5 * (speed + new_speed) * period_s
            self.stopping = (point, new_speed, direction, decel) if new_speed > 0 else None
            accel = -direction * decel if new_speed > 0 else _ZERO3
            self.target = (point, direction * new_speed, accel)

    def update_speed_cap(self, u_planned, control_map, model, settings: RouteSettings, period_s) -> None:
        """The route's speed from the control limits: the share of each actuator's remaining
        range that the planned accelerations use; above ``control_headroom`` the route slows
        in proportion, below it speeds up at its acceleration bound (online form of (31)).
        Without control limits (``control_map`` None: simulation 1) only the path's own
        bounds apply."""
        usage = 0.0
        if control_map is not None:
            u_hold = control_map[1]  # (29) at q_ddot = 0
            du = u_planned - u_hold
            room = np.where(du >= 0, model.u_max - u_hold, u_hold - model.u_min)
            usage = float(np.max(np.abs(du) / np.maximum(room, 1e-9)))
        if usage > settings.control_headroom:
            self.speed_cap = self.path.s_dot * settings.control_headroom / usage
        else:
            self.speed_cap = min(
                self.speed_cap + settings.path_accel_m_s2 * period_s, settings.max_path_speed_m_s
            )


class RouteFollower:
    """Route searches for the plan (module docstring); ``worker`` None: no route planning."""

    def __init__(self, worker: RouteWorker | None, footprint: Footprint, settings: RouteSettings):
        self.worker, self.footprint, self.settings = worker, footprint, settings
        self.obstacles: tuple = ()  # shapes, as the route search sees them
        self.safety_zone_m = 0.5  # the obstacles' zone radius
        self.goal_zones = None  # one zone per obstacle for the active goal (``ObstacleSet.for_goal``)
        self.pending = False

    @property
    def enabled(self) -> bool:
        return self.worker is not None

    def request(self, q, end_effector, goal, allow_direct: bool) -> None:
        """Search a way from the planned state ``q`` (its end-effector at ``end_effector``)."""
        self.pending = True
        self.worker.submit(
            request_for(
                self.footprint,
                q,
                end_effector,
                goal,
                self.obstacles,
                self.safety_zone_m if self.goal_zones is None else self.goal_zones,
                self.settings,
                allow_direct=allow_direct,
            )
        )

    def poll(self):
        """The decision of the pending search once it is there (else None)."""
        if not self.pending:
            return None
        route = self.worker.poll()
        if route is not None:
            self.pending = False
        return route

    def cancel(self) -> None:
        self.pending = False
        if self.worker is not None:
            self.worker.cancel()

    def close(self) -> None:
        if self.worker is not None:
            self.worker.close()


@lru_cache(maxsize=None)
def actuated_rows(model) -> np.ndarray:
    """The coordinates an actuator drives directly (rows of B that are not zero)."""
    return np.flatnonzero(np.any(model.input_matrix() != 0, axis=1))


class Push:
    """The push of (21): the obstacles' ``ObstacleSet`` and the avoidance the law feels for the
    active goal (``ObstacleSet.for_goal``, where the set offers it: zones shrunk so that a goal
    near obstacles lies outside every zone)."""

    def __init__(self, law: PlanningLaw):
        self.law = law
        self.obstacle_set = None  # all obstacles (None: no avoidance)
        self.avoidance: Avoidance | None = None

    def use(self, obstacle_set) -> None:
        """New obstacles (None or empty: no avoidance); :meth:`aim` makes their avoidance."""
        self.obstacle_set = obstacle_set if obstacle_set is not None and len(obstacle_set) else None
        self.avoidance = None

    def aim(self, goal):
        """The avoidance for ``goal`` (None: no goal); returns the set in effect (or None)."""
        full = self.obstacle_set
        used = (
            full.for_goal(goal)
            if full is not None and goal is not None and hasattr(full, "for_goal")
            else full
        )
        if used is None:
            self.avoidance = None
        elif self.avoidance is None or self.avoidance.obstacles is not used:
            self.avoidance = Avoidance(self.law, used)
            zero = np.zeros(self.law.model.n)
            self.avoidance(zero, zero)  # its compiled kernel's first call (~10 ms), not in a step
        return used

    def follow(self, route) -> None:
        """Along a route, each zone shrunk to what the route keeps from its obstacle
        (``route_final.route_zone_m``: thickness max(min(t, c - 0.05), 0.05)): the route's box
        in a doorway or a corridor has points inside the paper's zones, whose push (21) then
        balances the target and stalls the motion. Shrinking zones only lowers every kappa, so
        the switch never raises V of (23); the next :meth:`aim` (new goal or obstacles) restores
        the goal's zones."""
        used = self.avoidance.obstacles if self.avoidance is not None else None
        if used is None or len(route.clearance_m) != used.n_obstacles:
            return
        sizes = np.array([ob.characteristic_radius_m for ob in used.obstacles])
        zones = route_zone_m(route, sizes, used.safety_zone_m)
        if not np.array_equal(zones, used.safety_zone_m):
            along = ObstacleSet(used.obstacles, zones, used.delta_m, used.rho, used.penalty_fn)
            self.avoidance = Avoidance(self.law, along)

    def __call__(self, q, q_dot):
        """(push, damping, clearance) of (21) at the planned state."""
        return self.avoidance(q, q_dot) if self.avoidance is not None else (0.0, 0.0, np.inf)
