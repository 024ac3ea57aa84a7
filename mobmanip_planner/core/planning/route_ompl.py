"""One OMPL search of the platform's box in SE(2) (the state space and planner measured in
``route_search.py``'s docstring), with a continuous motion check.

**Motion check.** OMPL's default checks states at a fixed share of the state space's extent,
measured in its own distance; for a Reeds-Shepp space of small turning radius r a turn in place
by pi is a path of length r pi (16 mm for r = 0.005 m) while the box's corner sweeps 1.35 m, so
fixed-resolution checks would step through walls. :class:`SweptMotionValidator` advances along
a motion by conservative advancement instead: per unit of path length the heading turns by at
most 1/r, so no point of the box moves faster than k = 1 + R/r (R the box's circumradius). At a
state with clearance d the next d/k of path cannot bring the box into contact, so it steps
max(d, ``MIN_STEP_M``)/k: the whole swept box keeps the required clearance where it exceeds
``MIN_STEP_M``, and within ``MIN_STEP_M`` of it elsewhere (every level's clearance includes
the footprint margin, 0.1 m by default, more than ``MIN_STEP_M``). In free space steps are long
(the index caps the clearance at ``FREE_M``).

Searches are bounded by a number of clearance evaluations, not by time, so that a request's
route does not depend on the machine's load; OMPL is re-seeded before each.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .route_geometry import FloorIndex

#: below this clearance the motion check steps a fixed sweep of this length (m)
MIN_STEP_M = 0.02
#: rounds of partial shortcuts and vertex reduction after each solution: in the paper scene the
#: median route is 1.068 / 1.059 / 1.049 x the length before this change (5.67 m, BIT*) with
#: 1 / 3 / 6 rounds, the search 22 / 25 / 29 ms (p50; 10 seeds); over 20 seeds 4 / 6 rounds
#: gave 1.059 / 1.053 in 28 / 31 ms
SHORTCUT_ROUNDS = 6
#: relative shortfall of a chord below its path's length that still counts as straight: an arc
#: of radius r and angle a falls short by about r a^3 / 24, so this admits turns of at most
#: (24e-9 / r)^(1/3) per metre, 1.7 mrad for r = 5 mm: the box's corner moves < 1 mm more
STRAIGHT_TOLERANCE = 1e-9
#: spacing of the route's poses, in the swept length of the box (|dp| + R |dheading|) (m)
SAMPLE_SPACING_M = 0.05
#: a pose moves "in place" when its axle moves less than this per sample (m)
IN_PLACE_M = 1e-3


def ompl_modules():
    """OMPL's modules, quiet."""
    from ompl import base as ob, geometric as og, util as ou

    ou.setLogLevel(ou.LOG_ERROR)
    return ob, og


def seed_ompl(seed: int) -> None:
    """Re-seed OMPL's seed generator, so that the random number generators of the next search
    (its planner's and samplers', created after this call) draw the same numbers whatever the
    process searched before. (OMPL logs an error for a re-seed after the first numbers were
    drawn; here that is the intent.)"""
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)  # 0 is not a valid seed
    ou.setLogLevel(ou.LOG_ERROR)


class Budget:
    """Counts clearance evaluations; ``exhausted`` when over ``checks``, past the time cap, or
    superseded."""

    def __init__(self, checks: int, time_s: float, superseded):
        self.calls, self.checks = 0, int(checks)
        self.time_s = float(time_s)
        self.deadline = time.perf_counter() + self.time_s
        self.superseded = superseded

    def restart(self) -> None:
        """Count and time afresh."""
        self.calls, self.deadline = 0, time.perf_counter() + self.time_s

    def renewed(self) -> "Budget":
        """A fresh budget of the same size."""
        return Budget(self.checks, self.time_s, self.superseded)

    def exhausted(self) -> bool:
        return self.calls >= self.checks or time.perf_counter() > self.deadline or self.superseded()


def _make_validator(ob, info, space, index: FloorIndex, rate: float, budget: Budget):
    class SweptMotionValidator(ob.MotionValidator):
        """Conservative advancement along a motion (module text)."""

        def __init__(self):
            super().__init__(info)
            self._here, self._ahead = space.allocState(), space.allocState()

        def checkMotion(self, s1, s2, *last_valid):  # noqa: N802 - OMPL's name
            length = space.distance(s1, s2)
            u, here, ahead = 0.0, self._here, self._ahead
            space.copyState(here, s1)
            while True:
                x, y, yaw = here.getX(), here.getY(), here.getYaw()
                budget.calls += 1
                d = index.clearance(x, y, yaw)
                if d <= 0.0:
                    return False
                if u >= length:
                    return True
                step = max(d, MIN_STEP_M)
                # a straight stretch (its chord as long as its path: no arc, no cusp) sweeps
                # the box no farther than its length; anywhere else the rate k applies
                if u + step < length:
                    space.interpolate(s1, s2, (u + step) / length, ahead)
                    chord = math.hypot(ahead.getX() - x, ahead.getY() - y)
                    if chord < step * (1.0 - STRAIGHT_TOLERANCE) or ahead.getYaw() != yaw:
                        step /= rate
                        space.interpolate(s1, s2, (u + step) / length, ahead)
                elif _bends(space, here, s2, length - u):
                    step /= rate
                    space.interpolate(s1, s2, min((u + step) / length, 1.0), ahead)
                else:
                    space.copyState(ahead, s2)
                u += step
                here, ahead = ahead, here

    return SweptMotionValidator()


def _bends(space, a, b, length: float) -> bool:
    """The motion from ``a`` to ``b`` of path ``length`` is not one straight stretch."""
    chord = math.hypot(b.getX() - a.getX(), b.getY() - a.getY())
    return chord < length * (1.0 - STRAIGHT_TOLERANCE) or b.getYaw() != a.getYaw()


def search_se2(
    index: FloorIndex,
    bounds_lo,
    bounds_hi,
    start,
    goals,
    *,
    space_kind: str,
    turning_radius_m: float,
    planner: str,
    budget: Budget,
    seed: int,
    simplify: bool = True,
    restarts: int = 1,
):
    """A route (K, 3) of the box from ``start`` to one of ``goals`` (poses), valid in ``index``
    along the whole motion, and each pose's direction (K,) (+1 forward, -1 reverse, 0 turning in
    place), or None. ``space_kind``: "reeds_shepp" or "dubins". With ``simplify``, each solution
    is shortcut, and the search restarts up to ``restarts`` times (fresh tree, next seed) within
    the budget, keeping the shortest route."""
    ob, og = ompl_modules()
    seed_ompl(seed)
    if space_kind == "reeds_shepp":
        space = ob.ReedsSheppStateSpace(turning_radius_m)
    else:
        space = ob.DubinsStateSpace(turning_radius_m)
    bounds = ob.RealVectorBounds(2)
    for axis in range(2):
        bounds.setLow(axis, float(bounds_lo[axis]))
        bounds.setHigh(axis, float(bounds_hi[axis]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    rate = 1.0 + index.reach / turning_radius_m

    def valid(state) -> bool:
        budget.calls += 1
        return index.clearance(state.getX(), state.getY(), state.getYaw()) > 0.0

    setup.setStateValidityChecker(valid)
    info = setup.getSpaceInformation()
    validator = _make_validator(ob, info, space, index, rate, budget)
    info.setMotionValidator(validator)

    def state_of(pose):
        state = space.allocState()
        state.setX(float(pose[0]))
        state.setY(float(pose[1]))
        state.setYaw(float(pose[2]))
        return state

    def attempts():
        """Up to ``restarts`` searches from ``start``, the shortest route of them."""
        start_state = state_of(start)
        if not valid(start_state):
            return None
        goal = ob.GoalStates(info)
        for pose in goals:
            goal.addState(state_of(pose))
        setup.setStartState(start_state)
        setup.setGoal(goal)
        best = None
        for attempt in range(restarts if simplify else 1):
            if attempt:  # a fresh tree, its own seed and budget: another way round, perhaps
                if best is None or budget.superseded():
                    break
                seed_ompl(seed + 7919 * attempt)
                budget.restart()
            done = ob.PlannerTerminationCondition(budget.exhausted)
            setup.clear()
            setup.setPlanner(getattr(og, planner)(info))
            if not setup.solve(done) or not setup.haveExactSolutionPath():
                continue
            path = setup.getSolutionPath()
            if simplify:
                simplifier = og.PathSimplifier(info)
                simplifier.reduceVertices(path)
                simplifier.ropeShortcutPath(path)
                simplifier.reduceVertices(path)
                for _ in range(SHORTCUT_ROUNDS):
                    simplifier.partialShortcutPath(path, 0, 0, 0.5)
                    simplifier.reduceVertices(path, 0, 0, 0.66)
            poses = _sample(path, space, index.reach, turning_radius_m)
            length = float(np.sum(np.hypot(*np.diff(poses[:, :2], axis=0).T)))
            if best is None or length < best[0]:
                best = (length, poses)
        if best is None:
            return None
        return best[1], directions(best[1])

    try:
        return attempts()
    finally:  # the Python validator and its space form a cycle through C++: break it
        stock = ob.ReedsSheppMotionValidator if space_kind == "reeds_shepp" else ob.DubinsMotionValidator
        info.setMotionValidator(stock(info))
        del validator


def _sample(path, space, reach_m: float, radius_m: float) -> np.ndarray:
    """The path's poses, at most ``SAMPLE_SPACING_M`` of swept length (|dp| + R |dheading|)
    apart: straight stretches in long steps, bends in steps shorter by k."""
    rate = 1.0 + reach_m / radius_m
    states = [path.getState(i) for i in range(path.getStateCount())]
    poses = [(states[0].getX(), states[0].getY(), states[0].getYaw())]
    ahead = space.allocState()
    for a, b in zip(states[:-1], states[1:]):
        length = space.distance(a, b)
        u = 0.0
        while u < length:
            step = SAMPLE_SPACING_M
            if u + step < length:
                space.interpolate(a, b, (u + step) / length, ahead)
                x, y, yaw = poses[-1]
                chord = math.hypot(ahead.getX() - x, ahead.getY() - y)
                if chord < step * (1.0 - STRAIGHT_TOLERANCE) or ahead.getYaw() != yaw:
                    step /= rate
            u = min(u + step, length)
            space.interpolate(a, b, u / length, ahead)
            poses.append((ahead.getX(), ahead.getY(), ahead.getYaw()))
    return np.array(poses)


def directions(poses: np.ndarray) -> np.ndarray:
    """Per pose (K,): +1 when the platform drives forward from it to the next pose, -1 when it
    reverses, 0 when it turns in place (the last pose repeats the one before it)."""
    poses = np.asarray(poses, dtype=float)
    if len(poses) < 2:
        return np.zeros(len(poses), dtype=int)
    step = np.diff(poses[:, :2], axis=0)
    along = step[:, 0] * np.cos(poses[:-1, 2]) + step[:, 1] * np.sin(poses[:-1, 2])
    out = np.where(np.abs(along) < IN_PLACE_M, 0, np.sign(along)).astype(int)
    return np.concatenate([out, out[-1:]])
