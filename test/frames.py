"""Test helper: the planar base pose as a homogeneous transform (world -> the URDF's root)."""

import numpy as np


def planar(q):
    """4 x 4 transform of (x, y, theta) = q[:3]."""
    c, s = np.cos(q[2]), np.sin(q[2])
    X = np.eye(4)
    X[:2, :2] = [[c, -s], [s, c]]
    X[:2, 3] = q[:2]
    return X
