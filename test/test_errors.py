"""core/base/errors.py: one root for every bad-input error, a ValueError, with one-line messages."""

import pytest

from mobmanip_planner.core.base.errors import InputError
from mobmanip_planner.core.io.scenario import ScenarioError, load_scenario, parse_scenario


def test_input_error_is_a_value_error():
    assert issubclass(InputError, ValueError)
    with pytest.raises(ValueError, match="lambda_v = -1"):
        raise InputError("lambda_v = -1 must be positive")


def test_scenario_error_is_an_input_error_and_a_value_error():
    assert issubclass(ScenarioError, InputError) and issubclass(ScenarioError, ValueError)
    # a caller that knows only the root (a node, the command line) catches a scenario problem
    with pytest.raises(InputError) as caught:
        parse_scenario({"goal": [1.0, 2.0]}, source="scene.yaml")
    assert type(caught.value) is ScenarioError


@pytest.mark.parametrize(
    "data, words",
    [
        ({"goal": [1.0, 2.0]}, ["scene.yaml", "goal", "3 numbers", "[1.0, 2.0]"]),
        ({"goal": [1.0, 2.0, 1.0], "colour": "red"}, ["unknown key", "colour"]),
        ({"goal": [1.0, 2.0, 1.0], "cases": {"c": {"lambda_v": -1.0}}}, ["case 'c'", "lambda_v", "-1.0"]),
        ({"goal": [1.0, 2.0, 1.0], "cases": {"c": {"control_limits": "yes"}}}, ["control_limits", "'yes'"]),
    ],
)
def test_a_bad_value_raises_an_input_error_naming_key_and_value_on_one_line(data, words):
    with pytest.raises(InputError) as caught:
        parse_scenario(data, source="scene.yaml")
    message = str(caught.value)
    assert "\n" not in message
    for word in words:
        assert word in message, f"{word!r} not in {message!r}"


def test_an_unreadable_file_is_an_input_error_not_an_os_error(tmp_path):
    with pytest.raises(InputError, match="cannot read scenario"):
        load_scenario(tmp_path / "missing.yaml")
