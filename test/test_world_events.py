"""Scenario events played in simulated time (core/io/world_events.py)."""

import numpy as np
import pytest
from event_scene import Q0, scenario

from mobmanip_planner.core.io.world_events import WorldPlayer


def test_the_player_moves_obstacles_and_tells_the_planner_at_10_hz(law):
    sphere = {"type": "sphere", "center": [5.0, 3.0, 1.0], "radius": 0.2, "id": "s"}
    sc = scenario([sphere], [{"t": 0.5, "move": "s", "velocity": [0.5, 0.0, 0.0]}, {"t": 1.5, "remove": "s"}])
    world = WorldPlayer(sc, 3000.0)
    sent = []
    for i in range(200):
        t = 0.01 * i
        world.advance(t)
        if (u := world.update_for_planner(t)) is not None:
            sent.append((t, [s.center for s in u.specs], u.keys))
    assert sent[0][0] == pytest.approx(0.5) and sent[0][1] == [(5.0, 3.0, 1.0)]
    moving = [s for s in sent if 0.5 < s[0] < 1.5]
    assert 9 <= len(moving) <= 10 and all(k == ("s",) for _, _, k in moving)
    assert moving[-1][1][0][0] == pytest.approx(5.0 + 0.5 * (moving[-1][0] - 0.5), abs=1e-9)
    assert sent[-1][0] == pytest.approx(1.5) and sent[-1][1] == []
    clearance = world.clearance_per_obstacle(law, Q0)
    assert clearance.tolist() == [np.inf]  # removed: not measured
