"""core/planning/command.py: the states of the contract, their diagnostic levels, and the status
values every ``/planner/status`` carries."""

from contract import CONTRACT_VALUES, command_of

from mobmanip_planner.core.planning.command import FINAL_STATES, STATE_LEVEL, State, status_values

CONTRACT_STATES = {"idle", "moving", "reached", "stuck", "waiting", "rejected", "fault"}  # waiting: issue 17


def test_the_states_are_the_contracts_and_each_has_a_level():
    assert {s.value for s in State} == CONTRACT_STATES
    assert set(STATE_LEVEL) == set(State) and STATE_LEVEL[State.FAULT] == 2 and STATE_LEVEL[State.MOVING] == 0
    assert State.IDLE not in FINAL_STATES and State.MOVING not in FINAL_STATES


def test_status_values_carry_the_contract_keys_as_strings():
    command = command_of(State.STUCK, "no route", error_norm=0.25)
    values = status_values(command, (3.5, 2.0, 1.0))
    assert CONTRACT_VALUES <= set(values) and all(isinstance(v, str) for v in values.values())
    assert values["state"] == "stuck" and values["reason"] == "no route" and float(values["goal_x"]) == 3.5
    assert float(values["error_norm"]) == 0.25
    assert status_values(command, None)["goal_x"] == "nan"  # no goal
