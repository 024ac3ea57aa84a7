"""Value checks (finite numbers, vectors, ranges) and a case's sections read field by field."""

import dataclasses
import math
import re
from pathlib import Path

import pytest

from mobmanip_planner.core.io.case import parse_case
from mobmanip_planner.core.io.case_sections import (
    SECTION_RANGES,
    SECTIONS,
    finite,
    number,
    read_section,
    refuse_unknown_keys,
    vector,
)
from mobmanip_planner.core.io.scenario_error import ScenarioError
from mobmanip_planner.core.planning.settings import RouteSettings, StopCriterion, TrackingGains


def test_numbers_must_be_finite_and_not_bools():
    assert finite(1) and finite("2.5") and not finite(math.nan) and not finite(10**400) and not finite(None)
    assert number(3, "k") == 3.0 and isinstance(number(3, "k"), float)
    for bad in (True, "1", math.inf, None):
        with pytest.raises(ScenarioError, match="k must be a finite number"):
            number(bad, "k")


def test_vectors_have_their_size_and_stay_within_the_bound():
    assert vector([1, 2, 3], 3, "goal", "s.yaml") == (1.0, 2.0, 3.0)
    with pytest.raises(ScenarioError, match=r"s.yaml: goal must be a list of 3 numbers"):
        vector([1, 2], 3, "goal", "s.yaml")
    with pytest.raises(ScenarioError, match=r"s.yaml: goal\[1\] must be a finite number"):
        vector([1, "x", 3], 3, "goal", "s.yaml")
    with pytest.raises(ScenarioError, match="lies beyond 10 m of the world origin"):
        vector([1, 20, 3], 3, "goal", "s.yaml", bound=10.0)


def test_a_section_checks_each_field_by_its_type_and_range():
    assert read_section(StopCriterion, None, "stop") == StopCriterion()
    assert read_section(TrackingGains, {"kd": 20}, "tracking").kd == 20
    high = SECTION_RANGES["dwell_s"][1]
    for raw, message in (
        ({"dwell_s": high + 1}, "stop.dwell_s = 61.0 is outside the range [0, 60]"),
        ({"dwell": 1.0}, "stop: unknown key(s) dwell"),
        ([1, 2], "stop must be a mapping of StopCriterion fields"),
    ):
        with pytest.raises(ScenarioError, match=re.escape(message)):
            read_section(StopCriterion, raw, "stop")
    with pytest.raises(ScenarioError, match="route.max_routes must be an integer"):
        read_section(RouteSettings, {"max_routes": 2.5}, "route")
    with pytest.raises(ScenarioError, match="route.enabled must be true or false"):
        read_section(RouteSettings, {"enabled": 1}, "route")


def test_case_sections_fill_the_settings_classes_field_by_field():
    c = parse_case(
        "sim1",
        {
            "stop": {"position_tolerance_m": 0.002, "dwell_s": 0.5},
            "tracking": {"kp": 100.0, "kd": 20},
            "route": {"enabled": False, "max_routes": 5},
            "plant": {"step_s": 0.001, "noise": True},
        },
        "t.yaml",
    )
    assert isinstance(c.stop, StopCriterion) and isinstance(c.tracking, TrackingGains)
    assert isinstance(c.route, RouteSettings)
    assert c.stop == dataclasses.replace(StopCriterion(), position_tolerance_m=0.002, dwell_s=0.5)
    assert c.tracking == dataclasses.replace(TrackingGains(), kp=100.0, kd=20)
    assert c.route.max_routes == 5 and not c.route.enabled and not c.global_layer
    assert c.plant_step_s == 0.001 and c.noise and not c.disturbance
    # absent sections: the classes' defaults; every field of every section is a key
    plain = parse_case("sim1", {}, "t.yaml")
    assert (plain.stop, plain.tracking, plain.route) == (StopCriterion(), TrackingGains(), RouteSettings())
    for key, cls in SECTIONS.items():
        for f in dataclasses.fields(cls):
            value = getattr(cls(), f.name)
            assert (
                getattr(getattr(parse_case("sim1", {key: {f.name: value}}, "t.yaml"), key), f.name) == value
            )


def test_msg_docs_give_each_section_fields_default():
    text = (Path(__file__).resolve().parents[1] / "msg_docs" / "scenario.md").read_text()
    for cls in SECTIONS.values():
        for f in dataclasses.fields(cls):
            match = re.search(rf"^\| `{f.name}` \| ([^|]+) \|", text, re.M)
            assert match, f"no table row for {cls.__name__}.{f.name}"
            written = match.group(1).strip()
            value = {"true": True, "false": False}.get(written, None)
            value = value if value is not None else float(written)
            assert value == f.default, (
                f"{cls.__name__}.{f.name}: the docs say {written}, the class {f.default}"
            )


def test_unknown_keys_are_named_and_the_allowed_ones_listed():
    refuse_unknown_keys({"a": 1}, ("a", "b"), "here")
    with pytest.raises(ScenarioError, match=re.escape("here: unknown key(s) c, d; allowed: a, b")):
        refuse_unknown_keys({"d": 1, "a": 2, "c": 3}, ("a", "b"), "here")


def test_the_plant_engine_is_checked():
    from mobmanip_planner.core.io.case_sections import PLANT_ENGINES, check_plant_engine

    assert PLANT_ENGINES == ("builtin", "mujoco")
    assert check_plant_engine("mujoco", "w") == "mujoco"
    with pytest.raises(ScenarioError, match=r"w: plant engine must be one of builtin, mujoco, got 'ode'"):
        check_plant_engine("ode", "w")


def test_the_plant_section_picks_the_engine():
    assert parse_case("sim2", {}, "t.yaml").plant_engine == "builtin"
    assert parse_case("sim2", {"plant": {"engine": "mujoco"}}, "t.yaml").plant_engine == "mujoco"
    with pytest.raises(ScenarioError, match="plant engine must be one of builtin, mujoco"):
        parse_case("sim2", {"plant": {"engine": "bullet"}}, "t.yaml")
