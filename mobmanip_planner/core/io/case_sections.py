"""Checks of single values of a scenario (finite numbers, vectors, ranges) and the reading of a
case's sections (``stop:``, ``tracking:``, ``route:``, ``plant:``) into their frozen settings
dataclasses, field by field (msg_docs/scenario.md)."""

from __future__ import annotations

import math
import typing
from dataclasses import fields

from ..planning.settings import RouteSettings, StopCriterion, TrackingGains
from .scenario_error import ScenarioError, one_line, short


def finite(value) -> bool:
    """Whether ``value`` converts to a finite float."""
    try:
        return math.isfinite(float(value))
    except (OverflowError, ValueError, TypeError):
        return False


def number(value, where: str) -> float:
    """``value`` as a float; an error naming ``where`` unless it is a finite number (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not finite(value):
        raise ScenarioError(f"{where} must be a finite number, got {short(value)}")
    return float(value)


def vector(value, size: int, key: str, source: str, bound: float | None = None) -> tuple[float, ...]:
    """``value`` as ``size`` finite numbers, each within ``bound`` m of the origin when given."""
    if not isinstance(value, (list, tuple)) or len(value) != size:
        raise ScenarioError(f"{source}: {key} must be a list of {size} numbers, got {short(value)}")
    out = tuple(number(v, f"{source}: {key}[{i}]") for i, v in enumerate(value))
    if bound is not None and max(abs(v) for v in out) > bound:
        raise ScenarioError(
            f"{source}: {key} = {short(list(out))} lies beyond {bound:g} m of the world origin"
        )
    return out


def refuse_unknown_keys(raw: dict, allowed, where: str) -> None:
    """An error naming the keys of ``raw`` that are not in ``allowed`` (and listing those allowed)."""
    unknown = [str(k) for k in raw if k not in allowed]
    if unknown:
        raise ScenarioError(
            f"{where}: unknown key(s) {one_line(', '.join(sorted(unknown)), 120)}; "
            f"allowed: {', '.join(allowed)}"
        )


#: nested sections of a case: key -> the frozen settings class its keys are the fields of
SECTIONS: dict[str, type] = {"stop": StopCriterion, "tracking": TrackingGains, "route": RouteSettings}
#: keys of a case's ``plant:`` section -> the flat case key they set
PLANT_SECTION_KEYS: dict[str, str] = {
    "step_s": "plant_step_s",
    "disturbance": "disturbance",
    "noise": "noise",
    "engine": "plant_engine",
}
#: values of ``plant.engine`` (``mobmanip-run --engine``, the plant node's ``engine``): the
#: hand-written RK4 plant of (8) (the default and the reference) or MuJoCo (``core/sim/mujoco_plant.py``)
PLANT_ENGINES = ("builtin", "mujoco")


def check_plant_engine(value, where: str) -> str:
    """``value`` if it names a plant engine, else an error naming the choices."""
    if value not in PLANT_ENGINES:
        raise ScenarioError(
            f"{where}: plant engine must be one of {', '.join(PLANT_ENGINES)}, got {short(value)}"
        )
    return value


#: (low, high) of section fields by name (fields not listed: finite, >= 0, <= 1e6; ints 0..2^32)
SECTION_RANGES: dict[str, tuple[float, float]] = {
    "position_tolerance_m": (1e-6, 1.0),
    "speed_tolerance": (1e-6, 10.0),
    "tracking_tolerance_m": (1e-6, 1.0),
    "dwell_s": (0.0, 60.0),
    "kp": (0.0, 1e5),
    "kd": (0.0, 1e4),
    "planning_time_s": (1e-3, 60.0),
    "max_routes": (0, 100),
    "planning_checks": (1, 10_000_000),
    "control_headroom": (0.05, 1.0),
    "max_path_speed_m_s": (1e-3, 10.0),
    "path_accel_m_s2": (1e-3, 10.0),
    "seed": (0, 2**32 - 1),
    "max_replans": (0, 100),
    "replan_window_s": (1e-3, 60.0),
}


def read_section(cls: type, raw, where: str):
    """A frozen settings dataclass from a mapping whose keys are its fields (types from the class)."""
    if raw is None:
        return cls()
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where} must be a mapping of {cls.__name__} fields, got {short(raw)}")
    hints = typing.get_type_hints(cls)
    refuse_unknown_keys(raw, [f.name for f in fields(cls) if f.init], where)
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
            value = number(value, f"{where}.{key}")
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
