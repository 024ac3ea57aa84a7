"""core/planning/step_io.py: the step's input checked apart, the output's status and diagnostics."""

import math

import numpy as np
import pytest
from conftest import Q0
from contract import command_of

from mobmanip_planner.core.planning.command import State
from mobmanip_planner.core.planning.step_io import Measured, Status, StepInput, StepOutput, input_problem


@pytest.mark.parametrize(
    "inp, words",
    [
        (StepInput.of(0.0, Q0, np.zeros(8)), ""),
        (StepInput(0.0, None), ""),  # no measurement yet is the supervision's business
        (StepInput(math.nan, None), "step time must be finite"),
        (StepInput.of(0.0, Q0[:7], np.zeros(8)), "2 x 8 values"),
        (StepInput.of(0.0, np.full(8, np.inf), np.zeros(8)), "not a finite vector"),
    ],
)
def test_an_input_is_checked_before_the_step_with_a_reason(inp, words):
    problem = input_problem(inp, 8)
    assert (words in problem) if words else problem == ""


def test_a_fresh_measurement_has_no_age():
    inp = StepInput.of(1.5, Q0, np.zeros(8))
    assert isinstance(inp.measured, Measured) and inp.measured.age_s == 0.0 and inp.t_s == 1.5
    assert inp.goal is None and inp.obstacles is None and inp.refused == ""


def test_the_status_level_follows_the_state():
    assert Status(State.MOVING).level == 0 and Status(State.STUCK, "x").level == 1
    assert Status(State.FAULT, "stale").level == 2


def test_the_output_carries_the_contract_status_values():
    command = command_of(State.FAULT, "stale", q_ref=Q0, error_norm=0.25)
    out = StepOutput(command, Status(State.FAULT, "stale"), goal=np.array([1.0, 2.0, 3.0]), replans=2)
    values = out.diagnostics
    for key in ("state", "goal_x", "goal_y", "goal_z", "error_norm", "min_clearance", "manipulability"):
        assert key in values
    assert values["reason"] == "stale" and values["goal_z"] == "3.000000" and values["replans"] == "2"
    assert values["measurement_age_s"] == "inf"
    assert out.state is State.FAULT and out.reason == "stale" and out.u is command.u
