"""Scenario ``events`` read and validated (core/io/scenario_events.py)."""

import pytest
from event_scene import GOAL, WALL, scenario

from mobmanip_planner.core.io.scenario import parse_scenario
from mobmanip_planner.core.io.scenario_error import ScenarioError


# --- scenario events (item 3) --------------------------------------------------------------
def test_events_are_read_in_time_order():
    sc = scenario(
        [{"type": "sphere", "center": [5.0, 3.0, 1.0], "radius": 0.2, "id": "a"}],
        [
            {"t": 4.0, "remove": "p"},
            {"t": 1.0, "move": "a", "velocity": [0.5, 0.0, 0.0]},
            {"t": 2.0, "add": {"type": "cylinder", "center": [2, 1, 0.9], "radius": 0.25, "height": 1.8,
                               "id": "p"}},
        ],
    )  # fmt: skip
    assert [(e.t_s, e.kind, e.id) for e in sc.events] == [
        (1.0, "move", "a"),
        (2.0, "add", "p"),
        (4.0, "remove", "p"),
    ]
    assert sc.events[0].velocity == (0.5, 0.0, 0.0) and sc.events[1].obstacle.radius == 0.25


@pytest.mark.parametrize(
    "events, words",
    [
        ([{"t": 1.0, "remove": "ghost"}], "events[0] (remove at t = 1 s): unknown obstacle id 'ghost'"),
        ([{"t": 1.0, "add": {"type": "sphere", "center": [1, 1, 1], "radius": 0.2}}], "needs an 'id'"),
        (
            [{"t": 1.0, "add": {"type": "sphere", "center": [1, 1, 1], "radius": 0.2, "id": "wall"}}],
            "already",
        ),
        ([{"t": 1.0, "move": "wall"}], "events[0]: missing key(s) velocity for a move event"),
        ([{"t": 1.0, "remove": "wall", "velocity": [0, 0, 0]}], "unknown key(s) velocity"),
        ([{"t": -1.0, "remove": "wall"}], "events[0].t must be a time"),
        ([{"t": 1.0}], "exactly one of add, remove, move"),
        (
            [{"t": 2.0, "remove": "wall"}, {"t": 3.0, "move": "wall", "velocity": [1, 0, 0]}],
            "events[1] (move",
        ),
        ([{"t": 1.0, "move": "wall", "velocity": [100, 0, 0]}], "exceeds"),
        ({"t": 1.0}, "events must be a list"),
    ],
)
def test_bad_events_are_clear_errors_naming_the_event(events, words):
    with pytest.raises(ScenarioError) as info:
        scenario([WALL], events) if isinstance(events, list) else parse_scenario(
            {"goal": list(GOAL), "obstacles": [WALL], "events": events}
        )
    assert words in str(info.value)
