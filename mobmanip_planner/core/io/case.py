"""A case of a scenario: one named way of running it (gains, switches, time limits, sections),
its keys and ranges, the paper's built-in cases, and its reading from a scenario mapping."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from enum import StrEnum
from typing import Any

from ..planning.settings import RouteSettings, StopCriterion, TrackingGains
from .case_sections import (
    PLANT_SECTION_KEYS,
    SECTIONS,
    check_plant_engine,
    number,
    read_section,
    refuse_unknown_keys,
)
from .scenario_error import ScenarioError, short

MAX_CONTROL_STEPS = 1_000_000  #: time_limit_s * control_rate_hz of one run
MAX_PLANT_STEPS = 20_000_000  #: time_limit_s / plant_step_s of one run

#: (low, high) of each numeric case key; a value outside is an error naming the range
CASE_RANGES: dict[str, tuple[float, float]] = {
    "lambda_v": (1e-3, 100.0),
    "lambda_l": (1e-3, 100.0),
    "lambda_ll": (1e-3, 100.0),
    "rho": (1e-3, 1e7),
    "sigma": (1e-6, 100.0),
    "mu": (0.0, 1e4),
    "alpha": (0.5, 1.0),
    "time_limit_s": (1e-3, 3600.0),
    "control_rate_hz": (1.0, 1000.0),
    "plant_step_s": (1e-5, 0.1),
}


class ControllerKind(StrEnum):
    """The controller of a case (case key ``controller``)."""

    PAJAK = "pajak"  # law (26)
    GALICKI = "galicki"  # controller (32)


@dataclass(frozen=True)
class Case:
    """One named way of running a scenario (gains and switches)."""

    name: str
    lambda_v: float = 2.2
    lambda_l: float = 1.1
    lambda_ll: float = 1.0
    control_limits: bool = True  # saturate controls at u_min/u_max (False: record violations)
    disturbance: bool = False  # sim 3 disturbance D(q_dot, t) in the plant
    noise: bool = False  # measurement noise on the plant's published state
    collision_avoidance: bool = True  # perturbation (21) on/off
    controller: ControllerKind = ControllerKind.PAJAK  # a name of ControllerKind
    online_scaling: bool = False  # choose gains from (31) at every control step
    global_layer: bool = True  # escape local minima with intermediate targets
    rho: float = 3000.0  # strength of the obstacle penalty (22)
    sigma: float = 0.23  # Galicki (32)
    mu: float = 10.0  # Galicki (32)
    alpha: float = 1.0  # Galicki (32)
    time_limit_s: float = 120.0
    control_rate_hz: float = 100.0
    plant_step_s: float = 0.002
    plant_engine: str = "builtin"  # what integrates the plant: builtin (8) or mujoco
    # sections (``stop:``, ``tracking:``, ``route:`` in a case; msg_docs/scenario.md)
    stop: StopCriterion = field(default_factory=StopCriterion)
    tracking: TrackingGains = field(default_factory=TrackingGains)
    route: RouteSettings = field(default_factory=RouteSettings)

    def __post_init__(self):
        where = f"case '{self.name}'"
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type in ("float", float):
                object.__setattr__(self, f.name, number(value, f"{where}: {f.name}"))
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
        if self.controller not in tuple(ControllerKind):
            raise ScenarioError(
                f"{where}: controller must be 'pajak' or 'galicki', got {short(self.controller)}"
            )
        object.__setattr__(self, "controller", ControllerKind(self.controller))
        check_plant_engine(self.plant_engine, where)
        if self.plant_step_s > 1.0 / self.control_rate_hz:
            raise ScenarioError(
                f"{where}: plant_step_s = {self.plant_step_s:g} s must not exceed the control period "
                f"1/control_rate_hz = {1.0 / self.control_rate_hz:g} s"
            )
        steps = self.time_limit_s * self.control_rate_hz
        if steps > MAX_CONTROL_STEPS:
            raise ScenarioError(
                f"{where}: time_limit_s * control_rate_hz = {steps:.3g} control steps exceeds the "
                f"cap of {MAX_CONTROL_STEPS:.0e} steps per run"
            )
        plant_steps = self.time_limit_s / self.plant_step_s
        if plant_steps > MAX_PLANT_STEPS:
            raise ScenarioError(
                f"{where}: time_limit_s / plant_step_s = {plant_steps:.3g} plant steps exceeds the "
                f"cap of {MAX_PLANT_STEPS:.0e} per run"
            )
        for name, cls in SECTIONS.items():
            if not isinstance(getattr(self, name), cls):
                raise ScenarioError(
                    f"{where}: {name} must be a {cls.__name__}, got {short(getattr(self, name))}"
                )
        # one switch under two keys (the flat global_layer, the section's route.enabled): off
        # when either is off; the planner reads route.enabled alone
        if self.global_layer != self.route.enabled:
            object.__setattr__(self, "route", replace(self.route, enabled=False))
            object.__setattr__(self, "global_layer", False)

    @property
    def steps_cap(self) -> int:
        """Control steps of a run that lasts the whole time limit."""
        return int(math.ceil(self.time_limit_s * self.control_rate_hz))


CASE_KEYS = tuple(f.name for f in fields(Case) if f.name != "name") + ("plant",)

#: the paper's cases (Sec. 4), used when a scenario has no ``cases``
BUILTIN_CASES: dict[str, dict[str, Any]] = {
    "sim1": dict(lambda_v=3.6, lambda_l=3.0, lambda_ll=1.0, control_limits=False),
    "sim2": dict(lambda_v=1.62, lambda_l=0.6075, lambda_ll=1.0, control_limits=True),
    "sim3": dict(
        lambda_v=1.62, lambda_l=0.6075, lambda_ll=1.0, control_limits=True, disturbance=True, noise=True
    ),
    "sim1_no_avoidance": dict(
        lambda_v=3.6,
        lambda_l=3.0,
        lambda_ll=1.0,
        control_limits=False,
        collision_avoidance=False,
        global_layer=False,
    ),
    "galicki": dict(controller="galicki", sigma=0.23, mu=10.0, alpha=1.0, control_limits=False),
    "online_scaling": dict(
        lambda_v=3.6, lambda_l=3.0, lambda_ll=1.0, control_limits=True, online_scaling=True
    ),
}


def parse_case(name: str, raw, source: str) -> Case:
    """The case ``name`` of a scenario from its mapping of case keys (``None``: all defaults)."""
    if raw is None:
        raw = {}
    where = f"{source}: case '{name}'"
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where} must be a mapping of case keys, got {short(raw)}")
    refuse_unknown_keys(raw, CASE_KEYS, where)
    values = dict(raw)
    for key, cls in SECTIONS.items():
        if key in values:
            values[key] = read_section(cls, values[key], f"{where}: {key}")
    plant = values.pop("plant", None)
    if plant is not None:
        if not isinstance(plant, dict):
            raise ScenarioError(
                f"{where}: plant must be a mapping of {', '.join(PLANT_SECTION_KEYS)}, got {short(plant)}"
            )
        refuse_unknown_keys(plant, PLANT_SECTION_KEYS, f"{where}: plant")
        for key, flat in PLANT_SECTION_KEYS.items():
            if key in plant:
                if flat in values and values[flat] != plant[key]:
                    raise ScenarioError(
                        f"{where}: plant.{key} and {flat} disagree ({short(plant[key])} vs "
                        f"{short(values[flat])}); give one"
                    )
                values[flat] = plant[key]
    try:
        return Case(name=name, **values)
    except ScenarioError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
