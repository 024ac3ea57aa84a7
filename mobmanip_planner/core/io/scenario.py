"""Scenario files (YAML) -> validated core types.

The minimal schema of ``shared/CONTRACT.md`` is always accepted; the keys this package adds
are listed in ``SCENARIO_KEYS`` / ``CASE_KEYS`` and documented in ``msg_docs/scenario.md``.
Unknown keys and bad values raise :class:`ScenarioError` with a message naming them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import yaml

from ..base.errors import InputError
from ..base.paths import config_dir
from ..obstacles.shapes import Cylinder, ObstacleSet, RevolutionSolid, Sphere


class ScenarioError(InputError):
    """A scenario file or value that cannot be used; the message says which key and why."""


def default_scenario_path() -> Path:
    return config_dir() / "paper_scenario.yaml"


@dataclass(frozen=True)
class Case:
    """One named way of running a scenario (gains and switches)."""

    name: str
    lambda_v: float = 2.2
    lambda_l: float = 1.1
    lambda_ll: float = 1.0
    control_limits: bool = True          # saturate controls at u_min/u_max (False: record violations)
    disturbance: bool = False            # sim 3 disturbance D(q_dot, t) in the plant
    noise: bool = False                  # measurement noise on the plant's published state
    collision_avoidance: bool = True     # perturbation (21) on/off
    controller: str = "pajak"            # "pajak" (law (26)) or "galicki" (controller (32))
    online_scaling: bool = False         # choose gains from (31) at every control step
    global_layer: bool = True            # escape local minima with intermediate targets
    rho: float = 3000.0                  # strength of the obstacle penalty (22)
    sigma: float = 0.23                  # Galicki (32)
    mu: float = 10.0                     # Galicki (32)
    alpha: float = 1.0                   # Galicki (32)
    time_limit_s: float = 120.0
    control_rate_hz: float = 100.0
    plant_step_s: float = 0.002

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type in ("float", float):
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                    raise ScenarioError(f"case '{self.name}': {f.name} must be a finite number, got {value!r}")
            if f.type in ("bool", bool) and not isinstance(value, bool):
                raise ScenarioError(f"case '{self.name}': {f.name} must be true or false, got {value!r}")
        for key in ("lambda_v", "lambda_l", "lambda_ll", "rho", "sigma", "time_limit_s", "control_rate_hz", "plant_step_s"):
            if getattr(self, key) <= 0:
                raise ScenarioError(f"case '{self.name}': {key} must be positive, got {getattr(self, key)!r}")
        if self.mu < 0:
            raise ScenarioError(f"case '{self.name}': mu must be non-negative, got {self.mu!r}")
        if not 0.5 <= self.alpha <= 1.0:
            raise ScenarioError(f"case '{self.name}': alpha must lie in [0.5, 1] (paper, (32)), got {self.alpha!r}")
        if self.controller not in ("pajak", "galicki"):
            raise ScenarioError(f"case '{self.name}': controller must be 'pajak' or 'galicki', got {self.controller!r}")
        if self.plant_step_s > 1.0 / self.control_rate_hz:
            raise ScenarioError(f"case '{self.name}': plant_step_s must not exceed the control period")


CASE_KEYS = tuple(f.name for f in fields(Case) if f.name != "name")

#: the paper's cases (Sec. 4), used when a scenario has no ``cases``
BUILTIN_CASES: dict[str, dict[str, Any]] = {
    "sim1": dict(lambda_v=3.6, lambda_l=3.0, lambda_ll=1.0, control_limits=False),
    "sim2": dict(lambda_v=1.62, lambda_l=0.6075, lambda_ll=1.0, control_limits=True),
    "sim3": dict(lambda_v=1.62, lambda_l=0.6075, lambda_ll=1.0, control_limits=True, disturbance=True, noise=True),
    "sim1_no_avoidance": dict(lambda_v=3.6, lambda_l=3.0, lambda_ll=1.0, control_limits=False,
                              collision_avoidance=False, global_layer=False),
    "galicki": dict(controller="galicki", sigma=0.23, mu=10.0, alpha=1.0, control_limits=False),
    "online_scaling": dict(lambda_v=3.6, lambda_l=3.0, lambda_ll=1.0, control_limits=True, online_scaling=True),
}


@dataclass(frozen=True)
class ObstacleSpec:
    """An obstacle as written in a scenario: ``type`` plus its parameters (SI units)."""

    type: str
    center: tuple[float, float, float]
    radius: float = 0.0
    height: float = 0.0
    profile: tuple[tuple[float, float], ...] = ()


OBSTACLE_KEYS = {
    "sphere": {"type", "center", "radius"},
    "cylinder": {"type", "center", "radius", "height"},
    "revolution": {"type", "center", "profile"},
}


@dataclass(frozen=True)
class Scenario:
    start_q: tuple[float, ...]
    goal: tuple[float, float, float]
    obstacles: tuple[ObstacleSpec, ...]
    safety_zone: float = 0.5
    delta: float = 0.005
    world_frame: str = "world"
    description: str = ""
    cases: dict[str, Case] = field(default_factory=dict)
    source: str = "<memory>"

    def case(self, name: str) -> Case:
        if name not in self.cases:
            raise ScenarioError(f"{self.source}: no case '{name}'; available: {', '.join(sorted(self.cases))}")
        return self.cases[name]

    def with_goal(self, goal) -> "Scenario":
        return replace(self, goal=_vector(goal, 3, "goal", self.source))


SCENARIO_KEYS = {"start_q", "goal", "obstacles", "safety_zone", "delta", "world_frame", "description", "cases"}


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
        raise ScenarioError(f"{where} must be a finite number, got {value!r}")
    return float(value)


def _vector(value, size: int, key: str, source: str) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != size:
        raise ScenarioError(f"{source}: {key} must be a list of {size} numbers, got {value!r}")
    return tuple(_number(v, f"{source}: {key}[{i}]") for i, v in enumerate(value))


def _obstacle(raw, i: int, source: str) -> ObstacleSpec:
    where = f"{source}: obstacles[{i}]"
    if not isinstance(raw, dict) or "type" not in raw:
        raise ScenarioError(f"{where} must be a mapping with a 'type' (sphere, cylinder, revolution), got {raw!r}")
    kind = raw["type"]
    if kind not in OBSTACLE_KEYS:
        raise ScenarioError(f"{where}: unknown type {kind!r}; use one of {', '.join(OBSTACLE_KEYS)}")
    unknown = set(raw) - OBSTACLE_KEYS[kind]
    missing = OBSTACLE_KEYS[kind] - set(raw)
    if unknown:
        raise ScenarioError(f"{where}: unknown key(s) {', '.join(sorted(unknown))} for a {kind}")
    if missing:
        raise ScenarioError(f"{where}: missing key(s) {', '.join(sorted(missing))} for a {kind}")
    center = _vector(raw["center"], 3, f"obstacles[{i}].center", source)
    if kind == "revolution":
        profile = raw["profile"]
        if not isinstance(profile, list) or len(profile) < 2:
            raise ScenarioError(f"{where}: profile must be a list of at least two [height, radius] pairs")
        pairs = tuple(_vector(p, 2, f"obstacles[{i}].profile[{j}]", source) for j, p in enumerate(profile))
        if any(r < 0 for _, r in pairs) or any(b[0] <= a[0] for a, b in zip(pairs, pairs[1:])):
            raise ScenarioError(f"{where}: profile heights must increase and radii be non-negative")
        return ObstacleSpec(type=kind, center=center, profile=pairs)
    radius = _number(raw["radius"], f"{where}.radius")
    if radius <= 0:
        raise ScenarioError(f"{where}: radius must be positive, got {radius}")
    height = 0.0
    if kind == "cylinder":
        height = _number(raw["height"], f"{where}.height")
        if height <= 0:
            raise ScenarioError(f"{where}: height must be positive, got {height}")
    return ObstacleSpec(type=kind, center=center, radius=radius, height=height)


def _case(name: str, raw, source: str) -> Case:
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ScenarioError(f"{source}: case '{name}' must be a mapping of case keys, got {raw!r}")
    unknown = set(raw) - set(CASE_KEYS)
    if unknown:
        raise ScenarioError(f"{source}: case '{name}': unknown key(s) {', '.join(sorted(unknown))}; "
                            f"allowed: {', '.join(CASE_KEYS)}")
    values = dict(raw)
    for key in ("lambda_v", "lambda_l", "lambda_ll"):
        if key in values and isinstance(values[key], (int, float)) and not isinstance(values[key], bool):
            values[key] = float(values[key])
    return Case(name=name, **values)


def parse_scenario(data, source: str = "<memory>") -> Scenario:
    """Validate a scenario mapping (as loaded from YAML)."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: a scenario must be a YAML mapping")
    unknown = set(data) - SCENARIO_KEYS
    if unknown:
        raise ScenarioError(f"{source}: unknown key(s) {', '.join(sorted(unknown))}; allowed: {', '.join(sorted(SCENARIO_KEYS))}")
    for key in ("start_q", "goal"):
        if key not in data:
            raise ScenarioError(f"{source}: missing required key '{key}'")
    start_q = _vector(data["start_q"], 8, "start_q", source)
    goal = _vector(data["goal"], 3, "goal", source)
    obstacles_raw = data.get("obstacles") or []
    if not isinstance(obstacles_raw, list):
        raise ScenarioError(f"{source}: obstacles must be a list (may be empty)")
    obstacles = tuple(_obstacle(o, i, source) for i, o in enumerate(obstacles_raw))
    safety_zone = _number(data.get("safety_zone", 0.5), f"{source}: safety_zone")
    delta = _number(data.get("delta", 0.005), f"{source}: delta")
    if delta < 0 or safety_zone <= 0:
        raise ScenarioError(f"{source}: safety_zone must be positive and delta non-negative")
    for i, o in enumerate(obstacles):
        size = o.radius if o.type != "revolution" else max(r for _, r in o.profile)
        if safety_zone <= size + delta:
            raise ScenarioError(f"{source}: safety_zone {safety_zone} m does not exceed the size of obstacles[{i}] "
                                f"({size} m) plus delta: the zone must surround the obstacle")
    cases_raw = data.get("cases")
    if cases_raw is None:
        cases = {name: Case(name=name, **values) for name, values in BUILTIN_CASES.items()}
    elif not isinstance(cases_raw, dict) or not cases_raw:
        raise ScenarioError(f"{source}: cases must be a non-empty mapping of name -> case keys")
    else:
        cases = {str(name): _case(str(name), raw, source) for name, raw in cases_raw.items()}
    world_frame = data.get("world_frame", "world")
    if not isinstance(world_frame, str) or not world_frame:
        raise ScenarioError(f"{source}: world_frame must be a non-empty string")
    return Scenario(start_q=start_q, goal=goal, obstacles=obstacles, safety_zone=safety_zone, delta=delta,
                    world_frame=world_frame, description=str(data.get("description", "")), cases=cases, source=source)


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Read and validate a scenario file (default: the paper's scenario in config/)."""
    path = Path(path) if path else default_scenario_path()
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{path}: not valid YAML: {exc}") from None
    return parse_scenario(data, source=str(path))


def obstacle_from_spec(spec: ObstacleSpec):
    """The core obstacle object of a scenario / marker obstacle."""
    if spec.type == "sphere":
        return Sphere(center=spec.center, radius_m=spec.radius)
    if spec.type == "cylinder":
        return Cylinder(center=spec.center, radius_m=spec.radius, height_m=spec.height)
    if spec.type == "revolution":
        return RevolutionSolid(base=spec.center, profile=spec.profile)
    raise ValueError(f"unknown obstacle type {spec.type!r}")


def obstacle_set(specs, safety_zone_m: float, delta_m: float, rho: float) -> ObstacleSet:
    return ObstacleSet([obstacle_from_spec(s) for s in specs], safety_zone_m=safety_zone_m, delta_m=delta_m, rho=rho)
