"""Scenario files: the contract's minimal schema, the shipped files, clear errors."""
import pytest
import yaml

from mobmanip_planner.core.io.scenario import BUILTIN_CASES, ScenarioError, load_scenario, parse_scenario

MINIMAL = """
start_q: [0.0, 0.0, 1.5707963267948966, 0.0, 0.0, 0.0, 0.5, 0.3]
goal: [3.5, 2.0, 1.0]
obstacles:
  - {type: cylinder, center: [0.7, 0.4, 0.1], radius: 0.25, height: 0.2}
  - {type: sphere,   center: [0.5, 1.3, 0.7], radius: 0.25}
safety_zone: 0.5
cases:
  sim1: {lambda_v: 3.6, lambda_l: 3.0, lambda_ll: 1.0, control_limits: false, disturbance: false}
"""


def test_contract_minimal_schema_is_accepted():
    s = parse_scenario(yaml.safe_load(MINIMAL))
    assert s.goal == (3.5, 2.0, 1.0) and len(s.obstacles) == 2
    assert s.obstacles[0].type == "cylinder" and s.obstacles[0].height == 0.2
    c = s.case("sim1")
    assert (c.lambda_v, c.lambda_l, c.lambda_ll, c.control_limits, c.disturbance) == (3.6, 3.0, 1.0, False, False)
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


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.update(colour="red"), "unknown key(s) colour"),
    (lambda d: d["cases"]["sim1"].update(lambda_x=1), "unknown key(s) lambda_x"),
    (lambda d: d.update(goal=[1, 2]), "goal must be a list of 3"),
    (lambda d: d.update(goal=[1, 2, float("nan")]), "finite number"),
    (lambda d: d["cases"]["sim1"].update(lambda_v=-1.0), "lambda_v must be positive"),
    (lambda d: d["cases"]["sim1"].update(control_limits="yes"), "control_limits must be true or false"),
    (lambda d: d["cases"]["sim1"].update(controller="pid"), "controller must be"),
    (lambda d: d["obstacles"].append({"type": "cube", "center": [0, 0, 0]}), "unknown type 'cube'"),
    (lambda d: d["obstacles"].append({"type": "sphere", "center": [0, 0, 0]}), "missing key(s) radius"),
    (lambda d: d["obstacles"].append({"type": "sphere", "center": [0, 0, 0], "radius": -1}), "radius must be positive"),
    (lambda d: d.update(safety_zone=0.2), "does not exceed the size"),
    (lambda d: d.pop("start_q"), "missing required key 'start_q'"),
])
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
