"""Scenario files: the contract's minimal schema, the shipped files, cases, clear errors (strict YAML:
test_yaml_reading.py; a case and its sections: test_case.py, test_case_sections.py)."""

import dataclasses

import pytest
import yaml
from scenario_text import PAPER_SCENE_HEAD

from mobmanip_planner.core.io.case_sections import PLANT_SECTION_KEYS, SECTIONS
from mobmanip_planner.core.io.scenario import BUILTIN_CASES, ScenarioError, load_scenario, parse_scenario

MINIMAL = PAPER_SCENE_HEAD + (
    "  sim1: {lambda_v: 3.6, lambda_l: 3.0, lambda_ll: 1.0, control_limits: false, disturbance: false}\n"
)


def test_contract_minimal_schema_is_accepted():
    s = parse_scenario(yaml.safe_load(MINIMAL))
    assert s.goal == (3.5, 2.0, 1.0) and len(s.obstacles) == 2
    assert s.obstacles[0].type == "cylinder" and s.obstacles[0].height == 0.2
    c = s.case("sim1")
    assert (c.lambda_v, c.lambda_l, c.lambda_ll, c.control_limits, c.disturbance) == (
        3.6,
        3.0,
        1.0,
        False,
        False,
    )
    assert c.collision_avoidance and c.controller == "pajak"


def test_scenario_without_cases_gets_the_papers_cases():
    data = yaml.safe_load(MINIMAL)
    del data["cases"]
    s = parse_scenario(data)
    assert set(s.cases) == set(BUILTIN_CASES)
    assert s.case("sim2").lambda_v == 1.62 and s.case("sim2").lambda_l == 0.6075


def test_shipped_paper_scenario_has_the_contract_cases(config_dir):
    s = load_scenario(config_dir / "paper_scenario.yaml")
    assert {"sim1", "sim2", "sim3", "sim1_no_avoidance", "galicki", "online_scaling"} <= set(s.cases)
    assert len(s.obstacles) == 6 and s.safety_zone == 0.5 and s.delta == 0.005
    assert s.case("galicki").controller == "galicki" and s.case("galicki").sigma == 0.23
    assert not s.case("sim1_no_avoidance").collision_avoidance


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: d.update(colour="red"), "unknown key(s) colour"),
        (lambda d: d["cases"]["sim1"].update(lambda_x=1), "unknown key(s) lambda_x"),
        (lambda d: d.update(goal=[1, 2]), "goal must be a list of 3"),
        (lambda d: d.update(goal=[1, 2, float("nan")]), "finite number"),
        (lambda d: d["cases"]["sim1"].update(lambda_v=-1.0), "lambda_v must be positive"),
        (lambda d: d["cases"]["sim1"].update(control_limits="yes"), "control_limits must be true or false"),
        (lambda d: d["cases"]["sim1"].update(controller="pid"), "controller must be"),
        (lambda d: d["obstacles"].append({"type": "cube", "center": [0, 0, 0]}), "unknown type 'cube'"),
        (lambda d: d["obstacles"].append({"type": "sphere", "center": [0, 0, 0]}), "missing key(s) radius"),
        (
            lambda d: d["obstacles"].append({"type": "sphere", "center": [0, 0, 0], "radius": -1}),
            "radius must be positive",
        ),
        (lambda d: d.update(safety_zone=0.2), "does not exceed the size"),
        (lambda d: d.pop("goal"), "missing required key 'goal'"),
        (lambda d: d["cases"]["sim1"].update(stop={"dwell": 1.0}), "stop: unknown key(s) dwell"),
        (lambda d: d["cases"]["sim1"].update(tracking={"kp": "high"}), "tracking.kp must be a finite number"),
        (lambda d: d["cases"]["sim1"].update(route={"enabled": 1}), "route.enabled must be true or false"),
        (
            lambda d: d["cases"]["sim1"].update(route={"max_routes": 2.5}),
            "route.max_routes must be an integer",
        ),
        (lambda d: d["cases"]["sim1"].update(stop=[1, 2]), "stop must be a mapping of StopCriterion fields"),
        (lambda d: d["cases"]["sim1"].update(plant={"step": 0.001}), "plant: unknown key(s) step"),
        (
            lambda d: d["cases"]["sim1"].update(plant={"disturbance": True}),
            "plant.disturbance and disturbance disagree",
        ),
        (lambda d: d.update(robot="ur5"), "robot 'ur5' is neither"),
    ],
)
def test_bad_scenarios_are_rejected_with_a_clear_message(mutate, message):
    data = yaml.safe_load(MINIMAL)
    mutate(data)
    with pytest.raises(ScenarioError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_scenario(data, source="test.yaml")


def test_unknown_case_and_missing_file(tmp_path):
    s = parse_scenario(yaml.safe_load(MINIMAL))
    with pytest.raises(ScenarioError, match="no case 'sim9'"):
        s.case("sim9")
    with pytest.raises(ScenarioError, match="cannot read scenario"):
        load_scenario(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("goal: [1, 2\n")
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(bad)


def test_start_q_may_be_omitted_and_robot_defaults_to_paper(law):
    data = yaml.safe_load(MINIMAL)
    del data["start_q"]
    s = parse_scenario(data)
    assert s.start_q is None and s.robot == "paper"
    home = s.start_configuration(law.model)
    assert len(home) == 8
    assert all(lo <= v <= hi for v, lo, hi in zip(home, law.model.q_min, law.model.q_max))
    assert parse_scenario(yaml.safe_load(MINIMAL)).start_configuration(law.model)[6] == 0.5


def test_robot_is_paper_tiago_or_an_existing_file(tmp_path):
    data = yaml.safe_load(MINIMAL)
    assert parse_scenario({**data, "robot": "tiago"}).robot == "tiago"
    robot_file = tmp_path / "my_robot.yaml"
    robot_file.write_text("urdf: x.urdf\n")
    scenario_file = tmp_path / "scene.yaml"
    scenario_file.write_text(yaml.safe_dump({**data, "robot": "my_robot.yaml"}))
    assert load_scenario(scenario_file).robot == str(robot_file.resolve())  # relative to the scenario


def test_flat_global_layer_and_route_enabled_agree():
    assert not BUILTIN_CASES["sim1_no_avoidance"]["global_layer"]
    s = parse_scenario({"start_q": None, "goal": [3.5, 2.0, 1.0]})
    assert not s.case("sim1_no_avoidance").route.enabled and s.case("sim2").route.enabled


def test_a_case_gain_written_1e_minus_3_style_is_a_number(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text(MINIMAL.replace("lambda_ll: 1.0", "lambda_ll: 5e-1"))
    assert load_scenario(f).case("sim1").lambda_ll == 0.5


def test_msg_docs_name_every_key_and_every_section_field():
    from pathlib import Path

    from mobmanip_planner.core.io.case import CASE_KEYS
    from mobmanip_planner.core.io.scenario import SCENARIO_KEYS

    text = (Path(__file__).resolve().parents[1] / "msg_docs" / "scenario.md").read_text()
    names = set(SCENARIO_KEYS) | set(CASE_KEYS) | set(PLANT_SECTION_KEYS)
    names |= {f.name for cls in SECTIONS.values() for f in dataclasses.fields(cls)}
    missing = sorted(n for n in names if f"`{n}`" not in text)
    assert not missing, f"msg_docs/scenario.md does not document {missing}"


def test_boxes_and_obstacle_ids_are_read():
    data = yaml.safe_load(MINIMAL)
    data["obstacles"] += [
        {"type": "box", "center": [1.0, 2.0, 0.4], "size": [1.2, 0.8, 0.04], "yaw": 0.5, "id": "table"},
        {"type": "box", "center": [3.0, 0.0, 1.0], "size": [0.1, 4.0, 2.0]},
        {"type": "sphere", "center": [4.0, 0.0, 1.0], "radius": 0.1, "id": 7},
    ]
    s = parse_scenario(data)
    table, wall, ball = s.obstacles[2:]
    assert (table.type, table.size, table.yaw, table.id) == ("box", (1.2, 0.8, 0.04), 0.5, "table")
    assert wall.yaw == 0.0 and wall.id == "" and ball.id == "7"
    assert table.shape.yaw_rad == 0.5 and table.shape.size == (1.2, 0.8, 0.04)
    assert table.contains((1.0, 2.0, 0.41)) and not table.contains((1.0, 2.0, 0.45))


@pytest.mark.parametrize(
    "obstacle, message",
    [
        ({"type": "box", "center": [0, 0, 0], "yaw": 0.1}, "missing key(s) size for a box"),
        ({"type": "box", "center": [0, 0, 0], "size": [1, 0, 1]}, "size must be three positive edge lengths"),
        ({"type": "box", "center": [0, 0, 0], "size": [1, 1]}, "size must be a list of 3"),
        (
            {"type": "box", "center": [0, 0, 0], "size": [1, 1, 1], "yaw": "north"},
            "yaw must be a finite number",
        ),
        ({"type": "box", "center": [0, 0, 0], "size": [1, 1, 1], "radius": 1}, "unknown key(s) radius"),
        ({"type": "sphere", "center": [0, 0, 0], "radius": 0.1, "id": ""}, "id must be a non-empty name"),
        ({"type": "box", "center": [0, 0, 1], "size": [2.0, 2.0, 2.0]}, "does not exceed the size"),
    ],
)
def test_bad_boxes_are_rejected_with_a_clear_message(obstacle, message):
    data = yaml.safe_load(MINIMAL)
    data["obstacles"].append(obstacle)
    with pytest.raises(ScenarioError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_scenario(data, source="test.yaml")


def test_five_thousand_obstacles_are_accepted():
    from mobmanip_planner.core.io.scenario import MAX_OBSTACLES
    from mobmanip_planner.core.io.yaml_reading import load_yaml_text

    rows = "\n".join(
        f"  - {{type: sphere, center: [{5 + (i % 100) * 0.5}, {5 + (i // 100) * 0.5}, 1.0], radius: 0.1}}"
        for i in range(5000)
    )
    text = MINIMAL.replace("obstacles:\n", "obstacles:\n" + rows + "\n")
    assert len(text) < 1_000_000
    s = parse_scenario(load_yaml_text(text, "many.yaml"), source="many.yaml")
    assert len(s.obstacles) == 5002 and MAX_OBSTACLES >= 5000
