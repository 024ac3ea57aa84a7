"""The small scene shared by the world-event tests (test_events, test_scenario_events, ...)."""

import numpy as np

from mobmanip_planner.core.io.scenario import ObstacleSpec, parse_scenario

Q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.3])  # heading +x
GOAL = (3.5, 0.5, 1.0)
CASES = {"lim": {"lambda_v": 2.2, "lambda_l": 1.1, "lambda_ll": 1.0, "control_limits": True}}
WALL = {"type": "box", "center": [1.5, 0.0, 1.0], "size": [0.2, 30.0, 2.0], "id": "wall"}


def scenario(obstacles=(), events=(), goal=GOAL):
    return parse_scenario(
        {
            "start_q": Q0.tolist(),
            "goal": list(goal),
            "obstacles": list(obstacles),
            "events": list(events),
            "safety_zone": 0.5,
            "cases": CASES,
        }
    )


def cyl(x, y, r=0.2, h=1.8, id=""):
    return ObstacleSpec("cylinder", (x, y, h / 2), radius=r, height=h, id=id)
