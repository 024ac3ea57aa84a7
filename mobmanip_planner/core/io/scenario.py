"""Scenario files (YAML) -> validated core types.

The minimal schema of ``shared/CONTRACT.md`` is always accepted; the keys this package adds
are listed in ``SCENARIO_KEYS`` / ``CASE_KEYS`` and documented in ``msg_docs/scenario.md``.
Unknown keys and bad values raise :class:`ScenarioError` with a message naming them.
"""
from __future__ import annotations

import math
import re
import typing
from dataclasses import dataclass, field, fields, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import yaml

from ..base.errors import InputError
from ..base.paths import config_dir
from ..obstacles.obstacle_set import ObstacleSet
from ..obstacles.shapes import SHAPE_TYPES, shape_from_spec
from ..planning.feasibility import MAX_COORDINATE_M
from ..planning.settings import RouteSettings, StopCriterion, TrackingGains


class ScenarioError(InputError):
    """A scenario file or value that cannot be used; the message says which key and why."""


# --- limits of a scenario (msg_docs/limits.md) -------------------------------------------
MAX_FILE_BYTES = 1_000_000          #: a scenario file is at most 1 MB
MAX_OBSTACLES = 256                 #: obstacles in one scenario
MAX_CONTROL_STEPS = 1_000_000       #: time_limit_s * control_rate_hz of one run
MAX_PLANT_STEPS = 20_000_000        #: time_limit_s / plant_step_s of one run
# MAX_COORDINATE_M (1000 m): |goal|, |obstacle centre|, |start x, y| at most, shared with the feasibility checks
MAX_SAFETY_ZONE_M = 100.0           #: safety_zone at most (m)
MAX_DELTA_M = 1.0                   #: delta at most (m)
MAX_MESSAGE_VALUE_CHARS = 60        #: a bad value is quoted in a message up to this length
MAX_MESSAGE_CHARS = 400             #: one error line is at most this long

#: (low, high) of each numeric case key; a value outside is an error naming the range
CASE_RANGES: dict[str, tuple[float, float]] = {
    "lambda_v": (1e-3, 100.0), "lambda_l": (1e-3, 100.0), "lambda_ll": (1e-3, 100.0),
    "rho": (1e-3, 1e7), "sigma": (1e-6, 100.0), "mu": (0.0, 1e4), "alpha": (0.5, 1.0),
    "time_limit_s": (1e-3, 3600.0), "control_rate_hz": (1.0, 1000.0), "plant_step_s": (1e-5, 0.1),
}


def short(value, limit: int = MAX_MESSAGE_VALUE_CHARS) -> str:
    """``repr(value)`` cut to ``limit`` characters (a bad value is never printed whole)."""
    try:
        text = repr(value)
    except Exception:  # noqa: BLE001 - e.g. an int too long for str()
        text = f"<{type(value).__name__}>"
    text = text.replace("\n", " ")
    return text if len(text) <= limit else text[:limit - 3] + "..."


def one_line(message: str, limit: int = MAX_MESSAGE_CHARS) -> str:
    """A message on one line of at most ``limit`` characters."""
    text = " ".join(str(message).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


# --- strict YAML -----------------------------------------------------------------------
MAX_YAML_NODES = 50_000             #: YAML events (scalars, collections) in one file


class StrictResolver(yaml.resolver.Resolver):
    """The YAML 1.2 core schema: ``1e-3`` is a float, ``010`` is ten, ``yes``/``no``/``on``/
    ``off`` and ``1:20`` are strings, no timestamps, merge keys (``<<``) are plain keys."""

    yaml_implicit_resolvers: dict = {}


class StrictConstructor(yaml.constructor.SafeConstructor):
    """SafeConstructor where a key given twice in one mapping is an error (YAML 1.1 kept the
    last one silently) and numbers are read as YAML 1.2 writes them."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:
                continue  # unhashable: SafeConstructor reports it
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {short(key)}", key_node.start_mark)
        return super().construct_mapping(node, deep)

    def construct_yaml12_int(self, node):
        text = self.construct_scalar(node).replace("_", "")
        try:
            return int(text, 0) if text.lstrip("+-")[:2] in ("0x", "0o") else int(text, 10)
        except ValueError:
            raise yaml.constructor.ConstructorError(
                None, None, f"integer {short(text)} cannot be read", node.start_mark) from None

    def construct_yaml12_float(self, node):
        text = self.construct_scalar(node).lower()
        if text.lstrip("+-") == ".inf":
            return -math.inf if text.startswith("-") else math.inf
        if text == ".nan":
            return math.nan
        return float(text)


StrictResolver.add_implicit_resolver("tag:yaml.org,2002:null", re.compile(r"^(?:~|null|Null|NULL|)$"),
                                     ["~", "n", "N", ""])
StrictResolver.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                                     list("tTfF"))
StrictResolver.add_implicit_resolver("tag:yaml.org,2002:int",
                                     re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"), list("-+0123456789"))
StrictResolver.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"),
    list("-+.0123456789"))
StrictConstructor.add_constructor("tag:yaml.org,2002:int", StrictConstructor.construct_yaml12_int)
StrictConstructor.add_constructor("tag:yaml.org,2002:float", StrictConstructor.construct_yaml12_float)


class StrictLoader(yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser, yaml.composer.Composer,
                   StrictConstructor, StrictResolver):
    """The pure-Python strict loader (YAML 1.2 core schema, duplicate keys are errors, anchors
    and aliases refused, so no "billion laughs")."""

    def __init__(self, stream):
        yaml.reader.Reader.__init__(self, stream)
        yaml.scanner.Scanner.__init__(self)
        yaml.parser.Parser.__init__(self)
        yaml.composer.Composer.__init__(self)
        StrictConstructor.__init__(self)
        StrictResolver.__init__(self)

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
            raise yaml.constructor.ConstructorError(
                None, None, f"anchors and aliases (&{event.anchor}, *{event.anchor}) are not allowed",
                event.start_mark)
        return super().compose_node(parent, index)


if getattr(yaml, "__with_libyaml__", False):
    class StrictCLoader(yaml.cyaml.CParser, StrictConstructor, StrictResolver):
        """:class:`StrictLoader` on libyaml's parser (10x faster; aliases refused by the event scan)."""

        def __init__(self, stream):
            yaml.cyaml.CParser.__init__(self, stream)
            StrictConstructor.__init__(self)
            StrictResolver.__init__(self)

    _EVENT_LOADER, _LOADER = yaml.CSafeLoader, StrictCLoader
else:  # pragma: no cover - PyYAML without libyaml
    _EVENT_LOADER, _LOADER = yaml.SafeLoader, StrictLoader


def _scan_events(text: str) -> None:
    """Refuse anchors, aliases and more than :data:`MAX_YAML_NODES` nodes before anything is built."""
    for count, event in enumerate(yaml.parse(text, Loader=_EVENT_LOADER)):
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
            raise yaml.constructor.ConstructorError(
                None, None, f"anchors and aliases (&{event.anchor}, *{event.anchor}) are not allowed",
                event.start_mark)
        if count > MAX_YAML_NODES:
            raise yaml.constructor.ConstructorError(
                None, None, f"more than {MAX_YAML_NODES} YAML nodes (a scenario needs far fewer)", event.start_mark)


def _yaml_message(exc: yaml.YAMLError) -> str:
    problem = getattr(exc, "problem", None) or getattr(exc, "context", None) or type(exc).__name__
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
    return f"{one_line(problem, 160)}{where}"


def load_yaml_text(text: str, source: str):
    """Parse YAML text with :class:`StrictLoader`; any problem is a one-line :class:`ScenarioError`."""
    try:
        _scan_events(text)
        return yaml.load(text, Loader=_LOADER)  # noqa: S506 - a SafeConstructor
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{source}: not valid YAML: {_yaml_message(exc)}") from None
    except RecursionError:
        raise ScenarioError(f"{source}: not valid YAML: nested too deeply") from None


def read_text_file(path: Path, what: str = "scenario", max_bytes: int = MAX_FILE_BYTES) -> str:
    """The text of a small UTF-8 file, or a one-line :class:`ScenarioError` (missing, too large, binary)."""
    try:
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as exc:
        raise ScenarioError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    if len(data) > max_bytes:
        raise ScenarioError(f"{what} {path} is larger than the limit of {max_bytes / 1e6:g} MB")
    if b"\x00" in data:
        raise ScenarioError(f"{what} {path} is not a text file (it holds NUL bytes)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{what} {path} is not UTF-8 text (byte {exc.start}: "
                            f"{data[exc.start:exc.start + 1]!r})") from None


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
    # sections (``stop:``, ``tracking:``, ``route:`` in a case; msg_docs/scenario.md)
    stop: StopCriterion = field(default_factory=StopCriterion)
    tracking: TrackingGains = field(default_factory=TrackingGains)
    route: RouteSettings = field(default_factory=RouteSettings)

    def __post_init__(self):
        where = f"case '{self.name}'"
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type in ("float", float):
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not _finite(value):
                    raise ScenarioError(f"{where}: {f.name} must be a finite number, got {short(value)}")
                object.__setattr__(self, f.name, float(value))
            if f.type in ("bool", bool) and not isinstance(value, bool):
                raise ScenarioError(f"{where}: {f.name} must be true or false, got {short(value)}")
            if f.type in ("str", str) and not isinstance(value, str):
                raise ScenarioError(f"{where}: {f.name} must be a string, got {short(value)}")
        for key, (low, high) in CASE_RANGES.items():
            value = getattr(self, key)
            if low > 0 and value <= 0:
                raise ScenarioError(f"{where}: {key} must be positive, got {value!r}")
            if not low <= value <= high:
                raise ScenarioError(f"{where}: {key} = {value!r} is outside the range [{low:g}, {high:g}]")
        if self.controller not in ("pajak", "galicki"):
            raise ScenarioError(f"{where}: controller must be 'pajak' or 'galicki', got {short(self.controller)}")
        if self.plant_step_s > 1.0 / self.control_rate_hz:
            raise ScenarioError(f"{where}: plant_step_s = {self.plant_step_s:g} s must not exceed the control period "
                                f"1/control_rate_hz = {1.0 / self.control_rate_hz:g} s")
        steps = self.time_limit_s * self.control_rate_hz
        if steps > MAX_CONTROL_STEPS:
            raise ScenarioError(f"{where}: time_limit_s * control_rate_hz = {steps:.3g} control steps exceeds the "
                                f"cap of {MAX_CONTROL_STEPS:.0e} steps per run")
        plant_steps = self.time_limit_s / self.plant_step_s
        if plant_steps > MAX_PLANT_STEPS:
            raise ScenarioError(f"{where}: time_limit_s / plant_step_s = {plant_steps:.3g} plant steps exceeds the "
                                f"cap of {MAX_PLANT_STEPS:.0e} per run")
        for name, cls in SECTIONS.items():
            if not isinstance(getattr(self, name), cls):
                raise ScenarioError(f"{where}: {name} must be a {cls.__name__}, got {short(getattr(self, name))}")
        # the flat switch global_layer and the section's route.enabled: both must allow it
        if hasattr(self.route, "enabled") and self.global_layer != self.route.enabled:
            if self.route.enabled:
                object.__setattr__(self, "route", replace(self.route, enabled=False))
            else:
                object.__setattr__(self, "global_layer", False)

    @property
    def steps_cap(self) -> int:
        """Control steps of a run that lasts the whole time limit."""
        return int(math.ceil(self.time_limit_s * self.control_rate_hz))


def _finite(value) -> bool:
    try:
        return math.isfinite(float(value))
    except (OverflowError, ValueError, TypeError):
        return False


#: nested sections of a case: key -> the frozen settings class its keys are the fields of
SECTIONS: dict[str, type] = {"stop": StopCriterion, "tracking": TrackingGains, "route": RouteSettings}
#: keys of a case's ``plant:`` section -> the flat case key they set
PLANT_SECTION_KEYS: dict[str, str] = {"step_s": "plant_step_s", "disturbance": "disturbance", "noise": "noise"}
#: (low, high) of section fields by name (fields not listed: finite, >= 0, <= 1e6; ints 0..2^32)
SECTION_RANGES: dict[str, tuple[float, float]] = {
    "position_tolerance_m": (1e-6, 1.0), "speed_tolerance": (1e-6, 10.0), "tracking_tolerance_m": (1e-6, 1.0),
    "dwell_s": (0.0, 60.0), "kp": (0.0, 1e5), "kd": (0.0, 1e4), "planning_time_s": (1e-3, 60.0),
    "max_routes": (0, 100), "planning_checks": (1, 10_000_000), "control_headroom": (0.05, 1.0), "max_path_speed_m_s": (1e-3, 10.0),
    "path_accel_m_s2": (1e-3, 10.0), "seed": (0, 2**32 - 1),
}

CASE_KEYS = tuple(f.name for f in fields(Case) if f.name != "name") + ("plant",)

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
    """An obstacle as written in a scenario: ``type`` plus its parameters (SI units).

    Its behaviour is that of its :attr:`shape` (``core/obstacles``: Sphere, Cylinder,
    RevolutionSolid), built on first use; :meth:`floor_footprint` and :meth:`contains` are the
    shape's, so a spec serves wherever a shape does."""

    type: str
    center: tuple[float, float, float]
    radius: float = 0.0
    height: float = 0.0
    profile: tuple[tuple[float, float], ...] = ()

    @cached_property
    def shape(self):
        """The obstacle object (raises ValueError for values the shape rejects)."""
        return shape_from_spec(self)

    def floor_footprint(self, platform_top_m: float):
        """``shape.floor_footprint``: (x, y, radius_m) on the floor, or None above the platform."""
        return self.shape.floor_footprint(platform_top_m)

    def contains(self, point_xyz, margin_m: float = 0.0) -> bool:
        """``shape.contains``: S(P) (19) < margin_m."""
        return self.shape.contains(point_xyz, margin_m)


#: scenario keys of each obstacle type (the shapes' ``written_keys``)
OBSTACLE_KEYS = {name: {"type", *cls.written_keys} for name, cls in SHAPE_TYPES.items()}


@dataclass(frozen=True)
class Scenario:
    start_q: tuple[float, ...] | None        # None: the robot's home configuration
    goal: tuple[float, float, float]
    obstacles: tuple[ObstacleSpec, ...]
    safety_zone: float = 0.5
    delta: float = 0.005
    world_frame: str = "world"
    description: str = ""
    cases: dict[str, Case] = field(default_factory=dict)
    source: str = "<memory>"
    robot: str = "paper"                     # "paper", "tiago" or the path of a robot file

    def case(self, name: str) -> Case:
        if not isinstance(name, str) or name not in self.cases:
            raise ScenarioError(f"{self.source}: no case {short(name)}; available: {', '.join(sorted(self.cases))}")
        return self.cases[name]

    def with_goal(self, goal) -> "Scenario":
        return replace(self, goal=_vector(goal, 3, "goal", self.source, bound=MAX_COORDINATE_M))

    def start_configuration(self, model) -> tuple[float, ...]:
        """``start_q``, or without it the model's home configuration (``home_configuration()``
        when the model has one, else every coordinate at 0 clipped into its joint limits)."""
        if self.start_q is not None:
            return self.start_q
        home = getattr(model, "home_configuration", None)
        if callable(home):
            return tuple(float(v) for v in home())
        lo, hi = (list(map(float, v)) for v in (model.q_min, model.q_max))
        return tuple(min(max(0.0, a), b) for a, b in zip(lo, hi))


SCENARIO_KEYS = {"start_q", "goal", "obstacles", "safety_zone", "delta", "world_frame", "description", "cases",
                 "robot"}
#: robot names that need no file (another robot: the path of its robot file)
ROBOT_NAMES = ("paper", "tiago")


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not _finite(value):
        raise ScenarioError(f"{where} must be a finite number, got {short(value)}")
    return float(value)


def _vector(value, size: int, key: str, source: str, bound: float | None = None) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != size:
        raise ScenarioError(f"{source}: {key} must be a list of {size} numbers, got {short(value)}")
    out = tuple(_number(v, f"{source}: {key}[{i}]") for i, v in enumerate(value))
    if bound is not None and max(abs(v) for v in out) > bound:
        raise ScenarioError(f"{source}: {key} = {short(list(out))} lies beyond {bound:g} m of the world origin")
    return out


def _section(cls: type, raw, where: str):
    """A frozen settings dataclass from a mapping whose keys are its fields (types from the class)."""
    if raw is None:
        return cls()
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where} must be a mapping of {cls.__name__} fields, got {short(raw)}")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in fields(cls) if f.init]
    unknown = [str(k) for k in raw if k not in names]
    if unknown:
        raise ScenarioError(f"{where}: unknown key(s) {one_line(', '.join(sorted(unknown)), 120)}; "
                            f"allowed: {', '.join(names)}")
    values = {}
    for key, value in raw.items():
        kind = hints.get(key)
        if kind is bool:
            if not isinstance(value, bool):
                raise ScenarioError(f"{where}.{key} must be true or false, got {short(value)}")
        elif kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise ScenarioError(f"{where}.{key} must be an integer, got {short(value)}")
            low, high = SECTION_RANGES.get(key, (0, 2**32))
            if not low <= value <= high:
                raise ScenarioError(f"{where}.{key} = {value} is outside the range [{low:g}, {high:g}]")
        elif kind is float:
            value = _number(value, f"{where}.{key}")
            low, high = SECTION_RANGES.get(key, (0.0, 1e6))
            if not low <= value <= high:
                raise ScenarioError(f"{where}.{key} = {value!r} is outside the range [{low:g}, {high:g}]")
        elif kind is str:
            if not isinstance(value, str):
                raise ScenarioError(f"{where}.{key} must be a string, got {short(value)}")
        values[key] = value
    try:
        return cls(**values)
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"{where}: {one_line(exc, 200)}") from None


def _robot_names() -> tuple[str, ...]:
    """``paper``, ``tiago`` and every robot file shipped in ``config/robots/``."""
    try:
        from ..model.robots import robot_names

        return tuple(sorted({*ROBOT_NAMES, *robot_names()}))
    except ImportError:  # pragma: no cover
        return ROBOT_NAMES


def _robot(value, source: str) -> str:
    if not isinstance(value, str) or not value:
        raise ScenarioError(f"{source}: robot must be 'paper', 'tiago' or the path of a robot file, got {short(value)}")
    if value in _robot_names():
        return value
    path = Path(value).expanduser()
    candidates = [path] if path.is_absolute() else [Path(source).parent / path, Path.cwd() / path]
    for candidate in candidates:
        if candidate.is_file():
            return str(candidate.resolve())
    raise ScenarioError(f"{source}: robot {short(value)} is neither 'paper' nor 'tiago' nor an existing robot file")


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
    values = {key: _OBSTACLE_FIELDS[key](raw[key], i, source) for key in SHAPE_TYPES[kind].written_keys}
    return ObstacleSpec(type=kind, **values)


def _obstacle_center(value, i: int, source: str) -> tuple[float, ...]:
    return _vector(value, 3, f"obstacles[{i}].center", source)


def _obstacle_length(key: str):
    def parse(value, i: int, source: str) -> float:
        where = f"{source}: obstacles[{i}]"
        length = _number(value, f"{where}.{key}")
        if length <= 0:
            raise ScenarioError(f"{where}: {key} must be positive, got {length}")
        return length
    return parse


def _obstacle_profile(profile, i: int, source: str) -> tuple[tuple[float, ...], ...]:
    where = f"{source}: obstacles[{i}]"
    if not isinstance(profile, list) or len(profile) < 2:
        raise ScenarioError(f"{where}: profile must be a list of at least two [height, radius] pairs")
    pairs = tuple(_vector(p, 2, f"obstacles[{i}].profile[{j}]", source) for j, p in enumerate(profile))
    if any(r < 0 for _, r in pairs) or any(b[0] <= a[0] for a, b in zip(pairs, pairs[1:])):
        raise ScenarioError(f"{where}: profile heights must increase and radii be non-negative")
    return pairs


#: how each obstacle key of a scenario is read (the keys of a type: ``written_keys`` of its shape)
_OBSTACLE_FIELDS = {"center": _obstacle_center, "radius": _obstacle_length("radius"),
                    "height": _obstacle_length("height"), "profile": _obstacle_profile}


def _case(name: str, raw, source: str) -> Case:
    if raw is None:
        raw = {}
    where = f"{source}: case '{name}'"
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where} must be a mapping of case keys, got {short(raw)}")
    unknown = [str(k) for k in raw if k not in CASE_KEYS]
    if unknown:
        raise ScenarioError(f"{where}: unknown key(s) {one_line(', '.join(sorted(unknown)), 120)}; "
                            f"allowed: {', '.join(CASE_KEYS)}")
    values = dict(raw)
    for key, cls in SECTIONS.items():
        if key in values:
            values[key] = _section(cls, values[key], f"{where}: {key}")
    plant = values.pop("plant", None)
    if plant is not None:
        if not isinstance(plant, dict):
            raise ScenarioError(f"{where}: plant must be a mapping of {', '.join(PLANT_SECTION_KEYS)}, "
                                f"got {short(plant)}")
        bad = [str(k) for k in plant if k not in PLANT_SECTION_KEYS]
        if bad:
            raise ScenarioError(f"{where}: plant: unknown key(s) {one_line(', '.join(sorted(bad)), 120)}; "
                                f"allowed: {', '.join(PLANT_SECTION_KEYS)}")
        for key, flat in PLANT_SECTION_KEYS.items():
            if key in plant:
                if flat in values and values[flat] != plant[key]:
                    raise ScenarioError(f"{where}: plant.{key} and {flat} disagree ({short(plant[key])} vs "
                                        f"{short(values[flat])}); give one")
                values[flat] = plant[key]
    try:
        return Case(name=name, **values)
    except ScenarioError as exc:
        raise ScenarioError(f"{source}: {exc}") from None


def parse_scenario(data, source: str = "<memory>") -> Scenario:
    """Validate a scenario mapping (as loaded from YAML)."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: a scenario must be a YAML mapping, got {short(data)}")
    unknown = [str(k) for k in data if k not in SCENARIO_KEYS]
    if unknown:
        raise ScenarioError(f"{source}: unknown key(s) {one_line(', '.join(sorted(unknown)), 120)}; "
                            f"allowed: {', '.join(sorted(SCENARIO_KEYS))}")
    if "goal" not in data:
        raise ScenarioError(f"{source}: missing required key 'goal'")
    robot = _robot(data.get("robot", "paper"), source)
    if "start_q" in data and data["start_q"] is not None:
        start_q = _vector(data["start_q"], len(data["start_q"]) if robot != "paper" and isinstance(
            data["start_q"], list) else 8, "start_q", source)
        if max(abs(start_q[0]), abs(start_q[1])) > MAX_COORDINATE_M:
            raise ScenarioError(f"{source}: start_q places the platform at ({start_q[0]:g}, {start_q[1]:g}), "
                                f"beyond {MAX_COORDINATE_M:g} m of the world origin")
    else:  # omitted or null: the robot's home configuration
        start_q = None
    goal = _vector(data["goal"], 3, "goal", source, bound=MAX_COORDINATE_M)
    obstacles_raw = data.get("obstacles") or []
    if not isinstance(obstacles_raw, list):
        raise ScenarioError(f"{source}: obstacles must be a list (may be empty), got {short(obstacles_raw)}")
    if len(obstacles_raw) > MAX_OBSTACLES:
        raise ScenarioError(f"{source}: {len(obstacles_raw)} obstacles; the limit is {MAX_OBSTACLES}")
    obstacles = []
    for i, o in enumerate(obstacles_raw):
        try:
            obstacles.append(_obstacle(o, i, source))
        except (TypeError, ValueError, KeyError, AttributeError) as exc:
            if isinstance(exc, ScenarioError):
                raise
            raise ScenarioError(f"{source}: obstacles[{i}] cannot be read: {short(o, 120)} "
                                f"({type(exc).__name__})") from None
    obstacles = tuple(obstacles)
    for i, o in enumerate(obstacles):
        if max(abs(v) for v in o.center) > MAX_COORDINATE_M:
            raise ScenarioError(f"{source}: obstacles[{i}].center {short(list(o.center))} lies beyond "
                                f"{MAX_COORDINATE_M:g} m of the world origin")
        try:  # the shape's own checks (e.g. a profile must start at height 0) as one line
            obstacle_from_spec(o)
        except (TypeError, ValueError) as exc:
            raise ScenarioError(f"{source}: obstacles[{i}] ({o.type}): {one_line(exc, 200)}") from None
    safety_zone = _number(data.get("safety_zone", 0.5), f"{source}: safety_zone")
    delta = _number(data.get("delta", 0.005), f"{source}: delta")
    if delta < 0 or safety_zone <= 0:
        raise ScenarioError(f"{source}: safety_zone must be positive and delta non-negative")
    if safety_zone > MAX_SAFETY_ZONE_M or delta > MAX_DELTA_M:
        raise ScenarioError(f"{source}: safety_zone = {safety_zone:g} m and delta = {delta:g} m must not exceed "
                            f"{MAX_SAFETY_ZONE_M:g} m and {MAX_DELTA_M:g} m")
    for i, o in enumerate(obstacles):
        size = obstacle_from_spec(o).characteristic_radius_m     # the shape's radius (largest of a profile)
        if safety_zone <= size + delta:
            raise ScenarioError(f"{source}: safety_zone {safety_zone} m does not exceed the size of obstacles[{i}] "
                                f"({size} m) plus delta: the zone must surround the obstacle")
    cases_raw = data.get("cases")
    if cases_raw is None:
        cases = {name: Case(name=name, **values) for name, values in BUILTIN_CASES.items()}
    elif not isinstance(cases_raw, dict) or not cases_raw:
        raise ScenarioError(f"{source}: cases must be a non-empty mapping of name -> case keys, got {short(cases_raw)}")
    else:
        for name in cases_raw:
            if not isinstance(name, (str, int)) or isinstance(name, bool) or not str(name).strip():
                raise ScenarioError(f"{source}: a case name must be a non-empty string, got {short(name)}")
        cases = {str(name): _case(str(name), raw, source) for name, raw in cases_raw.items()}
    world_frame = data.get("world_frame", "world")
    if not isinstance(world_frame, str) or not world_frame or len(world_frame) > 256:
        raise ScenarioError(f"{source}: world_frame must be a non-empty string (at most 256 characters), "
                            f"got {short(world_frame)}")
    description = data.get("description", "")
    if not isinstance(description, (str, int, float)) or isinstance(description, bool):
        raise ScenarioError(f"{source}: description must be text, got {short(description)}")
    return Scenario(start_q=start_q, goal=goal, obstacles=obstacles, safety_zone=safety_zone, delta=delta,
                    world_frame=world_frame, description=str(description), cases=cases, source=source,
                    robot=robot)


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Read and validate a scenario file (default: the paper's scenario in config/).

    The file is read bounded (:data:`MAX_FILE_BYTES`) and parsed with :class:`StrictLoader`;
    every problem is one :class:`ScenarioError` line that names the key and the value.
    """
    path = Path(path) if path else default_scenario_path()
    data = load_yaml_text(read_text_file(path), str(path))
    try:
        return parse_scenario(data, source=str(path))
    except ScenarioError as exc:
        raise ScenarioError(one_line(exc)) from None
    except (TypeError, ValueError, KeyError, AttributeError, OverflowError) as exc:  # a check missed: still one line
        raise ScenarioError(one_line(f"{path}: invalid value ({type(exc).__name__}: {exc})")) from None


def obstacle_from_spec(spec: ObstacleSpec):
    """The core obstacle object of a scenario / marker obstacle (``spec.shape``)."""
    return spec.shape


def obstacle_set(specs, safety_zone_m: float, delta_m: float, rho: float) -> ObstacleSet:
    """The ObstacleSet (clearances (20), penalty (22), perturbation (21)) of obstacle specs."""
    return ObstacleSet([spec.shape for spec in specs], safety_zone_m=safety_zone_m, delta_m=delta_m, rho=rho)
