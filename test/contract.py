"""Test helper: the contract's status keys, and a ``Command`` built with only what a test cares about."""

import numpy as np

from mobmanip_planner.core.planning.command import Command

#: the keys every ``/planner/status`` and planner diagnostic carries (shared/CONTRACT.md)
CONTRACT_VALUES = {
    "state",
    "goal_x",
    "goal_y",
    "goal_z",
    "error_norm",
    "min_clearance",
    "manipulability",
    "reason",
}


def command_of(state, reason="", *, u=None, q_ref=None, **fields) -> Command:
    """A ``Command`` at t = 0 in ``state``: controls ``u`` (zeros by default), reference ``q_ref``
    (zeros by default) at rest, and any other field given by name."""
    return Command(
        t_s=0.0,
        u=np.zeros(5) if u is None else u,
        u_planned=np.zeros(5),
        u_requested=np.zeros(5),
        q_ref=np.zeros(8) if q_ref is None else q_ref,
        q_dot_ref=np.zeros(8),
        q_ddot_ref=np.zeros(8),
        state=state,
        reason=reason,
        **fields,
    )
