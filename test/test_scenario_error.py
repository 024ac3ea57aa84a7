"""The messages of a ScenarioError: one line, the bad value quoted but cut."""

from mobmanip_planner.core.base.errors import InputError
from mobmanip_planner.core.io.scenario_error import (
    MAX_MESSAGE_CHARS,
    MAX_MESSAGE_VALUE_CHARS,
    ScenarioError,
    one_line,
    short,
)


def test_a_scenario_error_is_an_input_error():
    assert issubclass(ScenarioError, InputError)


def test_short_quotes_a_value_on_one_line_and_cuts_it():
    assert short("ab") == "'ab'"
    assert short("a\nb") == "'a\\nb'"
    long = short("x" * 1000)
    assert len(long) == MAX_MESSAGE_VALUE_CHARS and long.endswith("...")
    assert short([1, 2, 3], limit=5) == "[1..."


def test_short_survives_a_value_whose_repr_fails():
    class Bad:
        def __repr__(self):
            raise RuntimeError("no")

    assert short(Bad()) == "<Bad>"


def test_one_line_folds_white_space_and_caps_the_length():
    assert one_line("a\n  b\tc") == "a b c"
    text = one_line("word " * 500)
    assert len(text) == MAX_MESSAGE_CHARS and text.endswith("...")
