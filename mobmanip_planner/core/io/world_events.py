"""A scenario's timed obstacle changes (``events``) played in simulated time, for offline runs
(``core/runner.py``).

:class:`WorldPlayer` holds the true obstacles of the run: it applies each event when its time has
come (add, remove, a velocity from then on) and advances every moving obstacle's centre each control
period. The planner is told as perception would tell it: an ``ObstacleUpdate`` (keyed by obstacle
id) at once when the set itself changes (an add, a remove, a new velocity), and while obstacles move
at most every :data:`PERCEPTION_PERIOD_S` (10 Hz). The referee measures clearances against the true
obstacles every period, in a fixed order: every obstacle that ever existed, +inf while absent.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..obstacles.avoidance import Avoidance
from ..planning.step_io import ObstacleUpdate
from .scenario import Scenario, obstacle_set

#: moving obstacles reach the planner at most this often (s): 10 Hz, as perception would
PERCEPTION_PERIOD_S = 0.1


class WorldPlayer:
    """The true obstacles of an offline run (module docstring)."""

    def __init__(self, scenario: Scenario, rho: float):
        self.scenario, self.rho = scenario, rho
        self.specs = {spec.id or f"obstacles[{i}]": spec for i, spec in enumerate(scenario.obstacles)}
        self.all_keys = list(self.specs) + [e.id for e in scenario.events if e.kind == "add"]
        self.velocity: dict = {}
        self._next = 0  # the next event
        self._t = 0.0
        self._pending = False  # a change the planner has not been told of
        self._sent_t = -np.inf
        self._referee = None  # (keys, Avoidance) of the current set
        self.updates = 0  # ObstacleUpdates given to the planner

    @property
    def active(self) -> bool:
        """There are events to play or obstacles in motion."""
        return self._next < len(self.scenario.events) or bool(self.velocity)

    def advance(self, t_s: float) -> None:
        """Move the obstacles on to ``t_s``, applying the events due by then."""
        events = self.scenario.events
        while self._next < len(events) and events[self._next].t_s <= t_s + 1e-9:
            event = events[self._next]
            self._move_to(event.t_s)
            self._apply(event)
            self._next += 1
        self._move_to(t_s)

    def _move_to(self, t_s: float) -> None:
        dt = t_s - self._t
        if dt > 0 and self.velocity:
            for key, v in self.velocity.items():
                spec = self.specs[key]
                self.specs[key] = replace(spec, center=tuple((np.array(spec.center) + v * dt).tolist()))
            self._referee = None
        self._t = max(self._t, t_s)

    def _apply(self, event) -> None:
        if event.kind == "add":
            self.specs[event.id] = event.obstacle
        elif event.kind == "remove":
            self.specs.pop(event.id, None)
            self.velocity.pop(event.id, None)
        else:
            v = np.array(event.velocity, dtype=float)
            if np.any(v != 0):
                self.velocity[event.id] = v
            else:
                self.velocity.pop(event.id, None)
        self._pending, self._referee = True, None

    def update_for_planner(self, t_s: float) -> ObstacleUpdate | None:
        """The update perception would send now (module docstring), or None."""
        due = bool(self.velocity) and t_s - self._sent_t >= PERCEPTION_PERIOD_S - 1e-9
        if not (self._pending or due):
            return None
        self._pending, self._sent_t = False, t_s
        self.updates += 1
        return self.update()

    def update(self) -> ObstacleUpdate:
        """The current obstacles as the planner takes them."""
        s = self.scenario
        specs = tuple(self.specs.values())
        the_set = obstacle_set(specs, s.safety_zone, s.delta, self.rho) if specs else None
        return ObstacleUpdate(specs, the_set, s.safety_zone, keys=tuple(self.specs))

    def clearance_per_obstacle(self, law, q) -> np.ndarray | None:
        """The contract's clearance (to the surface) of the true obstacles at ``q``, one per key
        of :attr:`all_keys` (+inf while absent); None without any obstacle."""
        if not self.all_keys:
            return None
        out = np.full(len(self.all_keys), np.inf)
        if not self.specs:
            return out
        if self._referee is None:
            s = self.scenario
            keys = list(self.specs)
            the_set = obstacle_set(tuple(self.specs.values()), s.safety_zone, s.delta, self.rho)
            self._referee = ([self.all_keys.index(k) for k in keys], Avoidance(law, the_set))
        index, referee = self._referee
        out[index] = referee.clearance_per_obstacle(q) + self.scenario.delta
        return out
