"""Which obstacle updates really change the plan (core/planning/world_change.py)."""

import numpy as np
from event_scene import GOAL, Q0, cyl

from mobmanip_planner.core.planning.world_change import WorldChange, keys_of, swept_path


# --- only real changes count (item 4) -------------------------------------------------------
def test_keys_are_ids_then_caller_keys_then_geometry():
    a, b = cyl(5.0, 3.0, id="a"), cyl(6.0, 3.0)
    assert keys_of([a, b])[0] == "a" and keys_of([b, a])[1] == "a"
    assert keys_of([b])[0] == keys_of([b])[0] and keys_of([b]) != keys_of([cyl(6.5, 3.0)])
    assert keys_of([a, b], keys=[("ns", 1), ("ns", 2)]) == [("ns", 1), ("ns", 2)]


def test_swept_path_of_the_direct_motion_runs_to_the_goal():
    swept = swept_path(Q0, (0.2, 0.0, 0.8), GOAL)
    assert np.allclose(swept.end_effector[-1], GOAL) and np.allclose(swept.platform_xy[0], (0, 0))
    change = WorldChange()
    change.update([], 0.0)
    from mobmanip_planner.core.planning.route_search import Footprint

    footprint = Footprint((-0.18, 0.38), (-0.2, 0.2), 0.3, 0.5)
    on = change.update([cyl(1.7, 0.2)], 0.1)
    assert change.touches(on, swept, 0.5, footprint)
    change.update([], 0.2)
    off = change.update([cyl(1.7, 4.0)], 0.3)
    assert not change.touches(off, swept, 0.5, footprint)
