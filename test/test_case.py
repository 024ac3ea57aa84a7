"""A case of a scenario: typed fields, ranges, caps on the steps of a run, the plant section, the
paper's built-in cases."""

import re

import pytest

from mobmanip_planner.core.io.case import (
    BUILTIN_CASES,
    CASE_KEYS,
    CASE_RANGES,
    MAX_CONTROL_STEPS,
    Case,
    ControllerKind,
    parse_case,
)
from mobmanip_planner.core.io.scenario_error import ScenarioError


def test_the_builtin_cases_are_valid_cases():
    cases = {name: Case(name=name, **values) for name, values in BUILTIN_CASES.items()}
    assert cases["sim2"].lambda_v == 1.62 and cases["galicki"].controller == "galicki"
    assert cases["sim1"].steps_cap == 12_000  # 120 s at 100 Hz


def test_flat_global_layer_and_route_enabled_agree():
    from mobmanip_planner.core.planning.settings import RouteSettings

    assert not BUILTIN_CASES["sim1_no_avoidance"]["global_layer"]
    assert not Case(name="x", global_layer=False).route.enabled
    assert Case(name="y").route.enabled and Case(name="y").global_layer
    off = Case(name="z", route=RouteSettings(enabled=False))
    assert not off.global_layer and not off.route.enabled  # one switch: off under either key


def test_the_controller_is_an_enum_read_from_its_name():
    case = Case(name="g", controller="galicki")
    assert case.controller is ControllerKind.GALICKI and case.controller == "galicki"
    assert Case(name="p").controller is ControllerKind.PAJAK


@pytest.mark.parametrize(
    "values, message",
    [
        ({"lambda_v": -1.0}, "case 'c': lambda_v must be positive, got -1.0"),
        ({"alpha": 0.2}, "case 'c': alpha = 0.2 is outside the range [0.5, 1]"),
        ({"rho": "big"}, "case 'c': rho must be a finite number, got 'big'"),
        ({"noise": 1}, "case 'c': noise must be true or false, got 1"),
        ({"controller": "pid"}, "controller must be 'pajak' or 'galicki'"),
        ({"plant_step_s": 0.02}, "must not exceed the control period"),
        (
            {"time_limit_s": 3600.0, "control_rate_hz": 1000.0, "plant_step_s": 0.001},
            "control steps exceeds the cap",
        ),
    ],
)
def test_bad_case_values_are_errors_that_name_the_key(values, message):
    with pytest.raises(ScenarioError, match=re.escape(message)):
        Case(name="c", **values)


def test_every_ranged_key_is_a_case_key_and_the_step_cap_is_checked():
    assert set(CASE_RANGES) <= set(CASE_KEYS) and "plant" in CASE_KEYS
    at_the_cap = Case(name="c", time_limit_s=1000.0, control_rate_hz=1000.0, plant_step_s=0.001)
    assert at_the_cap.steps_cap == MAX_CONTROL_STEPS


@pytest.mark.parametrize(
    "raw, message",
    [
        ([1], "t.yaml: case 'c' must be a mapping of case keys"),
        ({"lambda_x": 1}, "t.yaml: case 'c': unknown key(s) lambda_x"),
        ({"plant": {"step": 0.001}}, "plant: unknown key(s) step"),
        ({"plant": 3}, "plant must be a mapping of step_s, disturbance, noise"),
        (
            {"plant": {"disturbance": True}, "disturbance": False},
            "plant.disturbance and disturbance disagree",
        ),
        ({"mu": -1.0}, "t.yaml: case 'c': mu = -1.0 is outside the range"),
    ],
)
def test_parse_case_names_the_source_and_the_case(raw, message):
    with pytest.raises(ScenarioError, match=re.escape(message)):
        parse_case("c", raw, "t.yaml")


def test_parse_case_maps_the_plant_section_onto_the_flat_keys():
    c = parse_case("c", {"plant": {"step_s": 0.001, "disturbance": True}}, "t.yaml")
    assert c.plant_step_s == 0.001 and c.disturbance and parse_case("d", None, "t.yaml") == Case(name="d")
