"""The planner node's parameters (``msg_docs/nodes.md``, declared with descriptors, read once), the
status fields before a first command, and the warm-up of the compiled law's first calls."""

from __future__ import annotations

import copy
import dataclasses
from types import SimpleNamespace

import numpy as np

from ..core.assemble import build_planner
from .params import declare_bool, declare_int, declare_number, declare_string


#: the planner's number parameters: (name, default, low, high, unit, description)
NUMBER_PARAMETERS = (
    ("control_rate_hz", 100.0, 1.0, 1000.0, "Hz", "rate of the control loop (planner step, command)"),
    (
        "state_timeout_s",
        0.25,
        0.001,
        10.0,
        "s",
        "age of the latest valid measurement beyond which the planner "
        "faults and holds (at least 5 periods of the measured stream)",
    ),
    (
        "resume_after_s",
        0.3,
        0.0,
        10.0,
        "s",
        "good measurements needed for this long after an implausible one before the planner resumes",
    ),
    (
        "status_rate_hz",
        10.0,
        0.1,
        100.0,
        "Hz",
        "rate of planner/status and diagnostics (also on every change)",
    ),
    ("markers_rate_hz", 10.0, 0.0, 100.0, "Hz", "rate of planner/robot_markers; 0 disables them"),
    (
        "limit_margin",
        0.1,
        0.0,
        10.0,
        "m or rad",
        "a measured position beyond a joint limit by more than this is implausible",
    ),
    ("max_speed", 200.0, 0.1, 1e4, "m/s or rad/s", "a measured speed above this is implausible"),
    (
        "obstacle_range_m",
        6.0,
        0.1,
        1e4,
        "m",
        "obstacles farther than this from the way from the platform to the goal are culled",
    ),
    (
        "obstacle_max_z_m",
        3.0,
        0.0,
        1e4,
        "m",
        "obstacles (with their zone) wholly above this height are culled",
    ),
)


def declare_planner_parameters(node) -> SimpleNamespace:
    """Declare every parameter of ``mobmanip-planner`` on ``node``; their values by name."""
    p = SimpleNamespace()
    p.scenario_path = declare_string(
        node, "scenario", "", "scenario YAML file; empty: the paper's scenario shipped in config/"
    )
    p.case_name = declare_string(node, "case", "sim2", "case of the scenario (gains and switches)")
    p.robot = declare_string(
        node,
        "robot",
        "",
        "robot: paper, tiago or a robot file; empty: the scenario's (top-level key robot, default paper)",
    )
    p.world_frame = declare_string(
        node, "world_frame", "world", "frame id that goals and obstacle markers must be expressed in"
    )
    for name, default, low, high, unit, description in NUMBER_PARAMETERS:
        setattr(p, name, declare_number(node, name, default, description, low, high, unit))
    p.use_scenario_obstacles = declare_bool(
        node,
        "use_scenario_obstacles",
        True,
        "start with the scenario's obstacles (then updated by obstacles); false: no obstacles until "
        "obstacles arrives",
    )
    p.base_from_odom = declare_bool(
        node,
        "base_from_odom",
        False,
        "take base_x, base_y, base_theta and their rates from nav_msgs/Odometry "
        "on odom (joint_states then needs only the wheel and arm joints)",
    )
    p.max_obstacles = declare_int(
        node, "max_obstacles", 48, "obstacles kept after culling, nearest first", 0, 1000
    )
    p.realtime_priority = declare_int(
        node,
        "realtime_priority",
        20,
        "SCHED_FIFO priority of the control thread where the system allows it "
        "(root, or an rtprio limit as ros2_control's set-up gives; the node's other threads run at 10); "
        "0: ordinary scheduling",
        0,
        99,
    )
    return p


@dataclasses.dataclass
class StatusFields:
    """Status fields when no command has been computed yet (the contract's keys, unknown values)."""

    state: str
    reason: str = ""
    error_norm: float = float("nan")
    planned_error_norm: float = float("nan")
    manipulability: float = float("nan")
    min_clearance: float = float("nan")
    constraint_residual: float = float("nan")
    gains: tuple = (float("nan"), float("nan"))


def goal_ack(last_command, state, reason: str):
    """The status of a goal as it is taken: the last command (or, before one, ``StatusFields``)
    with the goal's state and reason."""
    if last_command is None:
        return StatusFields(state=state, reason=reason)
    if dataclasses.is_dataclass(last_command):
        return dataclasses.replace(last_command, state=state, reason=reason)
    ack = copy.copy(last_command)
    ack.state, ack.reason = state, reason
    return ack


def warm_up(scenario, case, law) -> None:
    """A few moving steps of a throw-away planner (no route search), so that the first step
    after the first goal does not pay for first calls (measured: 26 ms instead of 2 ms)."""
    try:
        planner = build_planner(scenario, case, law, route_worker=None)
        q = np.asarray(scenario.start_q, dtype=float)
        planner.reset(q)
        planner.set_goal(law.kinematics(q)[0] + np.array([0.05, 0.0, 0.0]), 0.0)
        for k in range(3):
            planner.step(k * 0.01, q, np.zeros_like(q))
        planner.close()
    except Exception:  # noqa: BLE001 - only an optimisation
        pass
