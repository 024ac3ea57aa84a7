"""Scenario files (YAML) -> validated core types.

The minimal schema of ``shared/CONTRACT.md`` is always accepted; the keys this package adds
are listed in ``SCENARIO_KEYS`` / ``CASE_KEYS`` and documented in ``msg_docs/scenario.md``.
Unknown keys and bad values raise :class:`ScenarioError` with a message naming them.

The parts: the strict bounded YAML reading is ``yaml_reading``, a case (gains, switches, sections)
``case`` and ``case_sections``, the error and its one-line messages ``scenario_error``; this module
reads the scenario itself (goal, start, robot, obstacles, safety zone) into :class:`Scenario`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

from ..base.paths import config_dir
from ..model.robots import home_configuration
from ..obstacles.obstacle_set import ObstacleSet
from ..obstacles.shapes import SHAPE_TYPES, shape_from_spec
from ..planning.feasibility import MAX_COORDINATE_M
from ..world.world import World
from .case import BUILTIN_CASES, Case, parse_case
from .case_sections import number, refuse_unknown_keys, vector
from .scenario_error import ScenarioError, one_line, short
from .scenario_events import ObstacleEvent, parse_events
from .yaml_reading import load_yaml_text, read_text_file


# --- limits of a scenario (msg_docs/limits.md; the file's size and YAML: yaml_reading, a case's: case) ---
MAX_OBSTACLES = 10_000  #: obstacles in one scenario (the law sees only those near the robot)
# MAX_COORDINATE_M (1000 m): |goal|, |obstacle centre|, |start x, y| at most, shared with the feasibility
# checks
MAX_SAFETY_ZONE_M = 100.0  #: safety_zone at most (m)
MAX_DELTA_M = 1.0  #: delta at most (m)


def default_scenario_path() -> Path:
    return config_dir() / "paper_scenario.yaml"


@dataclass(frozen=True)
class ObstacleSpec:
    """An obstacle as written in a scenario: ``type`` plus its parameters (SI units).

    Its behaviour is that of its :attr:`shape` (``core/obstacles``: Sphere, Cylinder, Box,
    RevolutionSolid), built on first use; :meth:`floor_footprint` and :meth:`contains` are the
    shape's, so a spec serves wherever a shape does. A box has ``size`` (edge lengths in its
    own frame) and ``yaw`` (rad). ``id`` is the obstacle's name (scenario ``id``, optional;
    '' without one); it does not take part in comparisons (two specs of the same geometry are
    equal)."""

    type: str
    center: tuple[float, float, float]
    radius: float = 0.0
    height: float = 0.0
    profile: tuple[tuple[float, float], ...] = ()
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw: float = 0.0
    id: str = field(default="", compare=False)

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


#: scenario keys of each obstacle type (the shapes' ``written_keys``, and ``id``)
OBSTACLE_KEYS = {name: {"type", "id", *cls.written_keys} for name, cls in SHAPE_TYPES.items()}
#: keys an entry may omit (``id``, and a shape's ``optional_keys``, e.g. a box's ``yaw``)
OPTIONAL_OBSTACLE_KEYS = {name: {"id", *cls.optional_keys} for name, cls in SHAPE_TYPES.items()}


@dataclass(frozen=True)
class Scenario:
    start_q: tuple[float, ...] | None  # None: the robot's home configuration
    goal: tuple[float, float, float]
    obstacles: tuple[ObstacleSpec, ...]
    safety_zone: float = 0.5
    delta: float = 0.005
    world_frame: str = "world"
    description: str = ""
    cases: dict[str, Case] = field(default_factory=dict)
    source: str = "<memory>"
    robot: str = "paper"  # "paper", "tiago" or the path of a robot file
    events: tuple[ObstacleEvent, ...] = ()  # timed obstacle changes (``scenario_events.py``)

    def case(self, name: str) -> Case:
        if not isinstance(name, str) or name not in self.cases:
            raise ScenarioError(
                f"{self.source}: no case {short(name)}; available: {', '.join(sorted(self.cases))}"
            )
        return self.cases[name]

    def with_goal(self, goal) -> "Scenario":
        return replace(self, goal=vector(goal, 3, "goal", self.source, bound=MAX_COORDINATE_M))

    def world(self, rho: float = 1.0, stamp_s: float = 0.0) -> World:
        """The scenario's obstacles as the world model (``core/world``): keyed by their ``id``, or
        ``obstacles[i]`` without one, each with the scenario's safety zone."""
        keys = [spec.id or f"obstacles[{i}]" for i, spec in enumerate(self.obstacles)]
        return World.of_shapes(
            [spec.shape for spec in self.obstacles],
            self.safety_zone,
            self.delta,
            rho,
            keys,
            frame_id=self.world_frame,
            stamp_s=stamp_s,
        )

    def start_configuration(self, model) -> tuple[float, ...]:
        """``start_q``, or without it the robot's home configuration at the world origin
        (``core.model.robots.home_configuration``)."""
        if self.start_q is not None:
            return self.start_q
        return tuple(float(v) for v in home_configuration(model))


SCENARIO_KEYS = {
    "start_q",
    "goal",
    "obstacles",
    "safety_zone",
    "delta",
    "world_frame",
    "description",
    "cases",
    "robot",
    "events",
}
#: robot names that need no file (another robot: the path of its robot file)
ROBOT_NAMES = ("paper", "tiago")


def _robot_names() -> tuple[str, ...]:
    """``paper``, ``tiago`` and every robot file shipped in ``config/robots/``."""
    try:
        from ..model.robots import robot_names

        return tuple(sorted({*ROBOT_NAMES, *robot_names()}))
    except ImportError:  # pragma: no cover
        return ROBOT_NAMES


def _robot(value, source: str) -> str:
    if not isinstance(value, str) or not value:
        raise ScenarioError(
            f"{source}: robot must be 'paper', 'tiago' or the path of a robot file, got {short(value)}"
        )
    if value in _robot_names():
        return value
    path = Path(value).expanduser()
    candidates = [path] if path.is_absolute() else [Path(source).parent / path, Path.cwd() / path]
    for candidate in candidates:
        if candidate.is_file():
            return str(candidate.resolve())
    raise ScenarioError(
        f"{source}: robot {short(value)} is neither 'paper' nor 'tiago' nor an existing robot file"
    )


def _obstacle(raw, i: int, source: str) -> ObstacleSpec:
    where = f"{source}: obstacles[{i}]"
    if not isinstance(raw, dict) or "type" not in raw:
        raise ScenarioError(
            f"{where} must be a mapping with a 'type' ({', '.join(OBSTACLE_KEYS)}), got {short(raw)}"
        )
    kind = raw["type"]
    if kind not in OBSTACLE_KEYS:
        raise ScenarioError(f"{where}: unknown type {kind!r}; use one of {', '.join(OBSTACLE_KEYS)}")
    unknown = set(raw) - OBSTACLE_KEYS[kind]
    missing = OBSTACLE_KEYS[kind] - OPTIONAL_OBSTACLE_KEYS[kind] - set(raw)
    if unknown:
        raise ScenarioError(f"{where}: unknown key(s) {', '.join(sorted(unknown))} for a {kind}")
    if missing:
        raise ScenarioError(f"{where}: missing key(s) {', '.join(sorted(missing))} for a {kind}")
    values = {
        key: _OBSTACLE_FIELDS[key](raw[key], i, source)
        for key in SHAPE_TYPES[kind].written_keys
        if key in raw
    }
    if "id" in raw:
        values["id"] = _obstacle_id(raw["id"], i, source)
    return ObstacleSpec(type=kind, **values)


def _obstacle_id(value, i: int, source: str) -> str:
    """An obstacle's ``id``: a non-empty name (a number is taken as its text)."""
    if isinstance(value, bool) or not isinstance(value, (str, int)) or not str(value).strip():
        raise ScenarioError(f"{source}: obstacles[{i}].id must be a non-empty name, got {short(value)}")
    if len(str(value)) > 256:
        raise ScenarioError(f"{source}: obstacles[{i}].id is longer than 256 characters")
    return str(value)


def _obstacle_size(value, i: int, source: str) -> tuple[float, ...]:
    size = vector(value, 3, f"obstacles[{i}].size", source)
    if min(size) <= 0:
        raise ScenarioError(
            f"{source}: obstacles[{i}]: size must be three positive edge lengths, got {list(size)}"
        )
    return size


def _obstacle_yaw(value, i: int, source: str) -> float:
    yaw = number(value, f"{source}: obstacles[{i}].yaw")
    if abs(yaw) > 1000.0:
        raise ScenarioError(f"{source}: obstacles[{i}]: yaw {yaw:g} rad is not an angle (|yaw| <= 1000)")
    return yaw


def _obstacle_center(value, i: int, source: str) -> tuple[float, ...]:
    return vector(value, 3, f"obstacles[{i}].center", source)


def _obstacle_length(key: str):
    def parse(value, i: int, source: str) -> float:
        where = f"{source}: obstacles[{i}]"
        length = number(value, f"{where}.{key}")
        if length <= 0:
            raise ScenarioError(f"{where}: {key} must be positive, got {length}")
        return length

    return parse


def _obstacle_profile(profile, i: int, source: str) -> tuple[tuple[float, ...], ...]:
    where = f"{source}: obstacles[{i}]"
    if not isinstance(profile, list) or len(profile) < 2:
        raise ScenarioError(f"{where}: profile must be a list of at least two [height, radius] pairs")
    pairs = tuple(vector(p, 2, f"obstacles[{i}].profile[{j}]", source) for j, p in enumerate(profile))
    if any(r < 0 for _, r in pairs) or any(b[0] <= a[0] for a, b in zip(pairs, pairs[1:])):
        raise ScenarioError(f"{where}: profile heights must increase and radii be non-negative")
    return pairs


#: how each obstacle key of a scenario is read (the keys of a type: ``written_keys`` of its shape)
_OBSTACLE_FIELDS = {
    "center": _obstacle_center,
    "radius": _obstacle_length("radius"),
    "height": _obstacle_length("height"),
    "profile": _obstacle_profile,
    "size": _obstacle_size,
    "yaw": _obstacle_yaw,
}


def parse_scenario(data, source: str = "<memory>") -> Scenario:
    """Validate a scenario mapping (as loaded from YAML)."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: a scenario must be a YAML mapping, got {short(data)}")
    refuse_unknown_keys(data, sorted(SCENARIO_KEYS), source)
    if "goal" not in data:
        raise ScenarioError(f"{source}: missing required key 'goal'")
    robot = _robot(data.get("robot", "paper"), source)
    if "start_q" in data and data["start_q"] is not None:
        start_q = vector(
            data["start_q"],
            len(data["start_q"]) if robot != "paper" and isinstance(data["start_q"], list) else 8,
            "start_q",
            source,
        )
        if max(abs(start_q[0]), abs(start_q[1])) > MAX_COORDINATE_M:
            raise ScenarioError(
                f"{source}: start_q places the platform at ({start_q[0]:g}, {start_q[1]:g}), "
                f"beyond {MAX_COORDINATE_M:g} m of the world origin"
            )
    else:  # omitted or null: the robot's home configuration
        start_q = None
    goal = vector(data["goal"], 3, "goal", source, bound=MAX_COORDINATE_M)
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
            raise ScenarioError(
                f"{source}: obstacles[{i}] cannot be read: {short(o, 120)} ({type(exc).__name__})"
            ) from None
    obstacles = tuple(obstacles)
    ids = [o.id for o in obstacles if o.id]
    if len(set(ids)) != len(ids):
        twice = next(name for name in ids if ids.count(name) > 1)
        raise ScenarioError(f"{source}: obstacle id {short(twice)} is given to more than one obstacle")
    for i, o in enumerate(obstacles):
        _check_shape(o, f"{source}: obstacles[{i}]")
    safety_zone = number(data.get("safety_zone", 0.5), f"{source}: safety_zone")
    delta = number(data.get("delta", 0.005), f"{source}: delta")
    if delta < 0 or safety_zone <= 0:
        raise ScenarioError(f"{source}: safety_zone must be positive and delta non-negative")
    if safety_zone > MAX_SAFETY_ZONE_M or delta > MAX_DELTA_M:
        raise ScenarioError(
            f"{source}: safety_zone = {safety_zone:g} m and delta = {delta:g} m must not exceed "
            f"{MAX_SAFETY_ZONE_M:g} m and {MAX_DELTA_M:g} m"
        )
    for i, o in enumerate(obstacles):
        _check_zone(o, f"obstacles[{i}]", safety_zone, delta, source)
    events = parse_events(
        data.get("events"),
        obstacles,
        lambda raw, where: _event_obstacle(raw, where, source),
        lambda spec, where: (_check_shape(spec, where), _check_zone(spec, where, safety_zone, delta, source)),
        source,
    )
    cases_raw = data.get("cases")
    if cases_raw is None:
        cases = {name: Case(name=name, **values) for name, values in BUILTIN_CASES.items()}
    elif not isinstance(cases_raw, dict) or not cases_raw:
        raise ScenarioError(
            f"{source}: cases must be a non-empty mapping of name -> case keys, got {short(cases_raw)}"
        )
    else:
        for name in cases_raw:
            if not isinstance(name, (str, int)) or isinstance(name, bool) or not str(name).strip():
                raise ScenarioError(f"{source}: a case name must be a non-empty string, got {short(name)}")
        cases = {str(name): parse_case(str(name), raw, source) for name, raw in cases_raw.items()}
    world_frame = data.get("world_frame", "world")
    if not isinstance(world_frame, str) or not world_frame or len(world_frame) > 256:
        raise ScenarioError(
            f"{source}: world_frame must be a non-empty string (at most 256 characters), "
            f"got {short(world_frame)}"
        )
    description = data.get("description", "")
    if not isinstance(description, (str, int, float)) or isinstance(description, bool):
        raise ScenarioError(f"{source}: description must be text, got {short(description)}")
    return Scenario(
        start_q=start_q,
        goal=goal,
        obstacles=obstacles,
        safety_zone=safety_zone,
        delta=delta,
        world_frame=world_frame,
        description=str(description),
        cases=cases,
        source=source,
        robot=robot,
        events=events,
    )


def _check_shape(o: ObstacleSpec, where: str) -> None:
    if max(abs(v) for v in o.center) > MAX_COORDINATE_M:
        raise ScenarioError(
            f"{where}.center {short(list(o.center))} lies beyond {MAX_COORDINATE_M:g} m of the world origin"
        )
    try:  # the shape's own checks (e.g. a profile must start at height 0) as one line
        obstacle_from_spec(o)
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"{where} ({o.type}): {one_line(exc, 200)}") from None


def _check_zone(o: ObstacleSpec, name: str, safety_zone: float, delta: float, source: str) -> None:
    size = obstacle_from_spec(o).characteristic_radius_m  # the shape's radius (largest of a profile)
    if safety_zone <= size + delta:
        name = name.split(": ")[-1]
        raise ScenarioError(
            f"{source}: safety_zone {safety_zone} m does not exceed the size of {name} "
            f"({size} m) plus delta: the zone must surround the obstacle"
        )


def _event_obstacle(raw, where: str, source: str) -> ObstacleSpec:
    """An added obstacle of ``events`` (read as ``obstacles`` entries are; errors name the event)."""
    try:
        return _obstacle(raw, 0, source)
    except ScenarioError as exc:
        detail = str(exc).split("obstacles[0]", 1)[-1].lstrip(".: ")
        raise ScenarioError(f"{where}: {detail}") from None
    except (TypeError, ValueError, KeyError, AttributeError) as exc:
        raise ScenarioError(f"{where} cannot be read: {short(raw, 120)} ({type(exc).__name__})") from None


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
    except (
        TypeError,
        ValueError,
        KeyError,
        AttributeError,
        OverflowError,
    ) as exc:  # a check missed: still one line
        raise ScenarioError(one_line(f"{path}: invalid value ({type(exc).__name__}: {exc})")) from None


def obstacle_from_spec(spec: ObstacleSpec):
    """The core obstacle object of a scenario / marker obstacle (``spec.shape``)."""
    return spec.shape


def obstacle_set(specs, safety_zone_m: float, delta_m: float, rho: float) -> ObstacleSet:
    """The ObstacleSet (clearances (20), penalty (22), perturbation (21)) of obstacle specs (the
    same as ``Scenario.world(rho).obstacle_set`` for a scenario's own obstacles)."""
    return ObstacleSet([spec.shape for spec in specs], safety_zone_m=safety_zone_m, delta_m=delta_m, rho=rho)
