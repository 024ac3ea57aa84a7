"""core/planning/settings.py: frozen sections with the documented defaults, filled from a case."""

import dataclasses

import pytest

from mobmanip_planner.core.io.scenario import ScenarioError, parse_scenario
from mobmanip_planner.core.planning.settings import RouteSettings, StopCriterion, TrackingGains

#: the defaults as msg_docs/scenario.md ("Sections") gives them; every field is listed
DOCUMENTED = {
    StopCriterion: dict(
        position_tolerance_m=1e-3, speed_tolerance=1e-2, tracking_tolerance_m=5e-3, dwell_s=0.3
    ),
    TrackingGains: dict(
        kp=400.0,
        kd=40.0,
        replan_end_effector_m=0.05,
        replan_base_m=0.05,
        replan_heading_rad=0.1,
        max_replans=10,
        replan_window_s=2.0,
    ),
    RouteSettings: dict(
        enabled=True,
        footprint_margin_m=0.10,
        arm_clearance_m=0.10,
        planning_checks=5000,
        planning_time_s=2.0,
        max_routes=3,
        stall_window_s=2.0,
        stall_progress_m=0.02,
        kick_accel=0.5,
        kick_duration_s=0.5,
        max_path_speed_m_s=1.1,
        path_accel_m_s2=0.8,
        control_headroom=0.85,
        seed=0,
    ),
}


@pytest.mark.parametrize("cls", list(DOCUMENTED))
def test_defaults_are_the_documented_values(cls):
    settings = cls()
    assert set(DOCUMENTED[cls]) == {f.name for f in dataclasses.fields(cls)}
    for name, value in DOCUMENTED[cls].items():
        got = getattr(settings, name)
        assert got == value and type(got) is type(value), (
            f"{cls.__name__}.{name} = {got!r}, documented {value!r}"
        )


@pytest.mark.parametrize("cls", list(DOCUMENTED))
def test_sections_are_frozen(cls):
    settings = cls()
    name = dataclasses.fields(cls)[0].name
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(settings, name, getattr(settings, name))
    assert hash(settings) == hash(cls())  # frozen, eq: usable as keys, equal by value
    changed = dataclasses.replace(settings, **{name: getattr(settings, name)})
    assert changed == settings and changed is not settings


def scene_with(case):
    return parse_scenario({"goal": [3.5, 2.0, 1.0], "cases": {"c": case}}, source="scene.yaml")


def test_sections_of_a_case_are_built_field_by_field_keeping_other_defaults():
    case = scene_with(
        {
            "lambda_v": 1.62,
            "lambda_l": 0.6075,
            "stop": {"position_tolerance_m": 0.002, "dwell_s": 0.5},
            "tracking": {"kp": 300.0, "kd": 35.0},
            "route": {"max_routes": 5, "planning_time_s": 1.0, "enabled": True},
        }
    ).case("c")
    assert case.stop == StopCriterion(position_tolerance_m=0.002, dwell_s=0.5)
    assert case.tracking == TrackingGains(kp=300.0, kd=35.0)
    assert case.route == RouteSettings(max_routes=5, planning_time_s=1.0)
    assert case.stop.speed_tolerance == 1e-2 and case.tracking.replan_base_m == 0.05 and case.route.seed == 0


def test_absent_or_empty_sections_are_the_defaults():
    case = scene_with({"stop": None}).case("c")
    assert (case.stop, case.tracking, case.route) == (StopCriterion(), TrackingGains(), RouteSettings())


def test_global_layer_false_disables_the_route_section():
    assert scene_with({"global_layer": False}).case("c").route.enabled is False
    assert scene_with({"route": {"enabled": False}}).case("c").global_layer is False


@pytest.mark.parametrize(
    "section, words",
    [
        ({"stop": {"dwell": 0.5}}, ["stop", "unknown key", "dwell", "dwell_s"]),
        ({"tracking": {"kp": "high"}}, ["tracking.kp", "'high'"]),
        ({"route": {"max_routes": 2.5}}, ["route.max_routes", "integer", "2.5"]),
        ({"route": {"enabled": 1}}, ["route.enabled", "true or false"]),
        ({"route": {"control_headroom": 2.0}}, ["route.control_headroom", "2.0", "[0.05, 1]"]),
    ],
)
def test_a_bad_section_field_is_a_scenario_error_naming_it(section, words):
    with pytest.raises(ScenarioError) as caught:
        scene_with(section)
    for word in words:
        assert word in str(caught.value), (word, str(caught.value))
