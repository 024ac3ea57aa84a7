"""ros/measurement.py: odometry paired with joint_states by stamp."""

import numpy as np

from mobmanip_planner.ros.measurement import OdometryHistory


def pose(x):
    return np.array([x, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])


def test_joint_states_get_the_base_pose_of_their_own_instant():
    history = OdometryHistory(max_gap_s=0.05)
    assert history.at(1.0) is None  # no odometry yet
    for k in range(10):
        history.add(1.0 + 0.01 * k, *pose(0.1 * k))
    np.testing.assert_allclose(history.at(1.03)[0], [0.3, 0.0, 0.0])  # the same stamp
    np.testing.assert_allclose(history.at(1.051)[0], [0.5, 0.0, 0.0])  # the nearest
    np.testing.assert_allclose(history.at(5.0)[0], [0.9, 0.0, 0.0])  # none near: the latest
    np.testing.assert_allclose(history.at(None)[0], [0.9, 0.0, 0.0])  # no stamp: the latest


def test_odometry_without_stamps_is_taken_as_latest():
    history = OdometryHistory()
    history.add(None, *pose(0.2))
    history.add(None, *pose(0.4))
    np.testing.assert_allclose(history.at(1.0)[0], [0.4, 0.0, 0.0])
