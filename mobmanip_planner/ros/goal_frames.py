"""Goals in the robot's own frames (issue 19, item 4): the base frame and ``odom``.

A user asks for "0.6 m ahead of the robot, 0.9 m high" in the base frame; the planner knows the
measured base pose (x_c, y_c, theta) of ``base_link`` (the platform frame at the axle midpoint,
z = 0 on the floor, as ``/tf`` publishes it), so it transforms the goal once, when it arrives:

    p_W = (x_c, y_c, 0) + R_z(theta) p_B.

``odom``: the planner's world frame is the frame its base pose is measured in (``/joint_states``'
base_x/base_y/base_theta or ``/odom``), so ``odom`` is that frame itself; there is no
``map -> odom`` correction here. Any other frame would need ``/tf``, whose message package
(tf2_msgs) these wheels do not carry: such a goal is refused with the reason.
"""

from __future__ import annotations

import math

import numpy as np

#: frames taken as the planner's world frame besides ``world_frame`` (and the empty frame id)
ODOM_FRAMES = ("odom",)


class GoalFrameError(ValueError):
    """A goal in a frame the planner cannot transform; the message says which and why."""


def goal_in_world(point_xyz, frame_id: str, world_frame: str, base_frames, base_pose) -> np.ndarray:
    """The goal (3,) in the world frame, from ``point_xyz`` given in ``frame_id``.

    ``base_frames``: the names of the robot's base frame (e.g. ``("base_link",)`` or the URDF's
    root); ``base_pose``: the measured (x_c, y_c, theta), or None before the first measurement.
    """
    p = np.asarray(point_xyz, dtype=float).reshape(3)
    if frame_id in ("", world_frame, *ODOM_FRAMES):
        return p
    if frame_id in tuple(base_frames):
        if base_pose is None or not np.all(np.isfinite(np.asarray(base_pose, dtype=float))):
            raise GoalFrameError(
                f"goal in '{frame_id}' needs the measured base pose, and no valid measurement has arrived yet"
            )
        x, y, heading = (float(v) for v in base_pose)
        c, s = math.cos(heading), math.sin(heading)
        return np.array([x + c * p[0] - s * p[1], y + s * p[0] + c * p[1], p[2]])
    known = ", ".join(f"'{f}'" for f in (world_frame, *ODOM_FRAMES, *base_frames))
    raise GoalFrameError(
        f"goal frame '{frame_id}' is not one the planner knows ({known}); other frames need /tf, "
        "and tf2_msgs is not installed here"
    )
