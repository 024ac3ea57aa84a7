"""Scenes and numerical helpers shared by the obstacle tests (test_shapes, test_obstacle_set, ...)."""

from __future__ import annotations

import numpy as np

from mobmanip_planner.core.obstacles.revolution import RevolutionSolid
from mobmanip_planner.core.obstacles.shapes import Cylinder, Sphere

RNG_SEED = 1234


def paper_obstacles():
    """Sec. 4 scene: 4 cylinders r=0.25 h=0.2 standing on the floor, 2 spheres r=0.25."""
    cyl = [(0.7, 0.4), (1.0, 1.65), (2.25, 1.0), (2.1, 1.95)]
    obs = [Cylinder((x, y, 0.1), 0.25, 0.2) for x, y in cyl]
    obs += [Sphere((0.5, 1.3, 0.7), 0.25), Sphere((2.7, 1.9, 0.8), 0.25)]
    return obs


def vase():
    """A non-convex solid of revolution (waist between two bulges)."""
    return RevolutionSolid((1.5, 0.5, 0.0), [(0.0, 0.15), (0.2, 0.25), (0.4, 0.1), (0.6, 0.2), (0.7, 0.05)])


def fd_grad(f, P, h=1e-6):
    """Central differences of a scalar function of each point: f (L, 3) -> (L,), returns (L, 3)."""
    g = np.empty(P.shape)
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        g[:, k] = (f(P + e) - f(P - e)) / (2 * h)
    return g


def arm_points(q):
    """Platform translating in the plane + 2-link arm in a vertical plane.

    q = (x, y, th1, th2). Platform points: a ring at z = 0.1; arm: shoulder at (x, y, 0.35),
    link 1 (0.5 m) direction (cos th1, 0, sin th1), link 2 (0.45 m) at th1 + th2.
    Returns points (L, 3) and dP/dq (L, 3, 4).
    """
    x, y, t1, t2 = q
    ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    ring = np.column_stack([x + 0.3 * np.cos(ang), y + 0.3 * np.sin(ang), np.full(12, 0.1)])
    Jr = np.zeros((12, 3, 4))
    Jr[:, 0, 0] = 1.0
    Jr[:, 1, 1] = 1.0
    s1 = np.linspace(0.0, 0.5, 6)
    s2 = np.linspace(0.1, 0.45, 5)
    u1 = np.array([np.cos(t1), 0.0, np.sin(t1)])
    du1 = np.array([-np.sin(t1), 0.0, np.cos(t1)])
    u2 = np.array([np.cos(t1 + t2), 0.0, np.sin(t1 + t2)])
    du2 = np.array([-np.sin(t1 + t2), 0.0, np.cos(t1 + t2)])
    sh = np.array([x, y, 0.35])
    l1 = sh + s1[:, None] * u1
    l2 = sh + 0.5 * u1 + s2[:, None] * u2
    J1 = np.zeros((6, 3, 4))
    J1[:, 0, 0] = J1[:, 1, 1] = 1.0
    J1[:, :, 2] = s1[:, None] * du1
    J2 = np.zeros((5, 3, 4))
    J2[:, 0, 0] = J2[:, 1, 1] = 1.0
    J2[:, :, 2] = 0.5 * du1 + s2[:, None] * du2
    J2[:, :, 3] = s2[:, None] * du2
    return np.vstack([ring, l1, l2]), np.concatenate([Jr, J1, J2])
