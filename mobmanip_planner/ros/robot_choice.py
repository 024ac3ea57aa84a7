"""Which robot a node runs, and where it starts: the one rule the plant and the planner share.

``-p robot:=tiago`` alone (with the default, paper-robot scenario) must give both nodes a complete
robot: its home configuration at the world origin, heading +x, not the scenario's 8-value start.
"""

from __future__ import annotations

import numpy as np

from ..core.model.robots import home_configuration, robot_model, robot_urdf, urdf_root_link


def start_configuration(scenario, robot: str, model) -> np.ndarray:
    """Where the plant starts: the scenario's start (its ``start_q`` or its robot's home) when the
    ``robot`` parameter is empty or names the scenario's robot; else, another robot chosen by the
    parameter alone, that robot's home configuration at the world origin (heading +x)."""
    if not robot or _same_robot(robot, scenario.robot):
        q = np.asarray(scenario.start_configuration(model), dtype=float)
    else:
        q = np.asarray(home_configuration(model), dtype=float)
    if q.size != model.n:
        raise ValueError(
            f"the scenario's start_q has {q.size} values, robot {robot or scenario.robot} has {model.n} "
            f"joints ({', '.join(model.joint_names)})"
        )
    return q


def _same_robot(a: str, b: str) -> bool:
    """Whether two robot names or robot-file paths name the same robot model."""
    if a == b:
        return True
    try:
        return robot_model(a) is robot_model(b)
    except Exception:  # noqa: BLE001 - an unknown robot is not the same robot
        return False


def base_frames(model) -> tuple[str, ...]:
    """The names of the robot's base frame a goal may be given in: ``base_link`` (the contract's
    platform frame) and the URDF's root link (``base_footprint`` for TIAGo), which ``/tf`` places
    at the measured base pose."""
    try:
        root = urdf_root_link(robot_urdf(model))
    except Exception:  # noqa: BLE001 - no URDF: the contract's name only
        root = "base_link"
    return tuple(dict.fromkeys(("base_link", root)))
