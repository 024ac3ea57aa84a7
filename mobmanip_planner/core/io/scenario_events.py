"""Timed obstacle changes of a scenario (top-level ``events``, msg_docs/scenario.md).

``events`` is a list of ``{t: S, add: OBSTACLE}`` (the obstacle with its ``id``),
``{t: S, remove: ID}`` and ``{t: S, move: ID, velocity: [vx, vy, vz]}`` (from ``t`` the obstacle
moves at that velocity until its next ``move`` or its removal). They are validated here, in time
order (an event names an obstacle that exists at its time: an unknown id is an error), and applied
in simulated time by the offline runner (``core/runner.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .case_sections import number, vector
from .scenario_error import ScenarioError, short

#: events in one scenario at most
MAX_EVENTS = 10_000
#: |velocity| of a moving obstacle at most (m/s)
MAX_EVENT_SPEED_M_S = 10.0
#: the keys of each kind of event
EVENT_KEYS = {"add": {"t", "add"}, "remove": {"t", "remove"}, "move": {"t", "move", "velocity"}}


@dataclass(frozen=True)
class ObstacleEvent:
    """One timed change: ``kind`` add / remove / move of the obstacle ``id`` at ``t_s``."""

    t_s: float
    kind: str
    id: str
    obstacle: object = None  # the added ObstacleSpec
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)


def parse_events(raw, obstacles, parse_obstacle, check_obstacle, source: str) -> tuple[ObstacleEvent, ...]:
    """The scenario's ``events`` (module docstring), sorted by time (stable). ``obstacles``: the
    scenario's own; ``parse_obstacle(raw, where)`` reads an added one, ``check_obstacle(spec, where)``
    checks it as the scenario's own are checked (zone, extent)."""
    if raw is None:
        return ()
    if not isinstance(raw, list):
        raise ScenarioError(f"{source}: events must be a list of timed changes, got {short(raw)}")
    if len(raw) > MAX_EVENTS:
        raise ScenarioError(f"{source}: {len(raw)} events; the limit is {MAX_EVENTS}")
    parsed = [_event(entry, j, parse_obstacle, check_obstacle, source) for j, entry in enumerate(raw)]
    order = sorted(range(len(parsed)), key=lambda j: parsed[j].t_s)
    present = {o.id for o in obstacles if o.id}
    for j in order:
        event, where = parsed[j], f"{source}: events[{j}] ({parsed[j].kind} at t = {parsed[j].t_s:g} s)"
        if event.kind == "add":
            if event.id in present:
                raise ScenarioError(f"{where}: obstacle id {short(event.id)} is already present")
            present.add(event.id)
        elif event.id not in present:
            known = ", ".join(sorted(present)) or "none"
            raise ScenarioError(f"{where}: unknown obstacle id {short(event.id)} (present then: {known})")
        elif event.kind == "remove":
            present.discard(event.id)
    return tuple(parsed[j] for j in order)


def _event(entry, j: int, parse_obstacle, check_obstacle, source: str) -> ObstacleEvent:
    where = f"{source}: events[{j}]"
    if not isinstance(entry, dict):
        raise ScenarioError(f"{where} must be a mapping {{t, add | remove | move}}, got {short(entry)}")
    kinds = [k for k in EVENT_KEYS if k in entry]
    if len(kinds) != 1:
        raise ScenarioError(f"{where} must have exactly one of add, remove, move; got keys {sorted(entry)}")
    kind = kinds[0]
    unknown, missing = set(entry) - EVENT_KEYS[kind], EVENT_KEYS[kind] - set(entry)
    if unknown:
        raise ScenarioError(
            f"{where}: unknown key(s) {', '.join(sorted(map(str, unknown)))} for a {kind} event"
        )
    if missing:
        raise ScenarioError(f"{where}: missing key(s) {', '.join(sorted(missing))} for a {kind} event")
    t = number(entry["t"], f"{where}.t")
    if t < 0 or t > 1e6:
        raise ScenarioError(f"{where}.t must be a time in [0, 1e6] s, got {t:g}")
    if kind == "add":
        spec = parse_obstacle(entry["add"], f"{where}.add")
        if not spec.id:
            raise ScenarioError(f"{where}.add: an added obstacle needs an 'id' (remove and move name it)")
        check_obstacle(spec, f"{where}.add")
        return ObstacleEvent(t, kind, spec.id, obstacle=spec)
    name = entry[kind]
    if isinstance(name, bool) or not isinstance(name, (str, int)) or not str(name).strip():
        raise ScenarioError(f"{where}.{kind} must be an obstacle id, got {short(name)}")
    if kind == "remove":
        return ObstacleEvent(t, kind, str(name))
    velocity = vector(entry["velocity"], 3, f"events[{j}].velocity", source)
    speed = math.sqrt(sum(v * v for v in velocity))
    if speed > MAX_EVENT_SPEED_M_S:
        raise ScenarioError(f"{where}.velocity: {speed:g} m/s exceeds {MAX_EVENT_SPEED_M_S:g} m/s")
    return ObstacleEvent(t, kind, str(name), velocity=velocity)
