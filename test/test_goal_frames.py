"""Goals in the robot's own frames (ros/goal_frames.py)."""

import math

import numpy as np
import pytest

from mobmanip_planner.ros.goal_frames import GoalFrameError, goal_in_world

BASE = ("base_link",)


def test_world_odom_and_empty_frames_are_the_world():
    for frame in ("", "world", "odom"):
        np.testing.assert_allclose(goal_in_world([1, 2, 3], frame, "world", BASE, None), [1, 2, 3])


def test_a_base_frame_goal_is_placed_ahead_of_the_measured_platform():
    # 0.6 m ahead, 0.9 m high, of a platform at (2, 1) facing +y
    goal = goal_in_world([0.6, 0.0, 0.9], "base_link", "world", BASE, (2.0, 1.0, math.pi / 2))
    np.testing.assert_allclose(goal, [2.0, 1.6, 0.9], atol=1e-12)
    # to the left of a platform facing -x
    goal = goal_in_world([0.0, 0.5, 1.0], "base_link", "world", BASE, (0.0, 0.0, math.pi))
    np.testing.assert_allclose(goal, [0.0, -0.5, 1.0], atol=1e-12)


def test_a_base_frame_goal_before_any_measurement_is_refused():
    with pytest.raises(GoalFrameError, match="measured base pose"):
        goal_in_world([0.6, 0.0, 0.9], "base_link", "world", BASE, None)


def test_an_unknown_frame_is_refused_with_the_frames_it_knows():
    with pytest.raises(GoalFrameError, match="'camera'.*'base_link'.*tf2_msgs"):
        goal_in_world([0, 0, 1], "camera", "world", BASE, (0, 0, 0))
