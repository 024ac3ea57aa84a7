"""Argument checks shared by the obstacle modules; each message names the argument and its value."""

from __future__ import annotations

import math

import numpy as np


def finite_float(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def positive_float(name: str, value) -> float:
    v = finite_float(name, value)
    if v <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return v


def non_negative_float(name: str, value) -> float:
    v = finite_float(name, value)
    if v < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return v


def vec3(name: str, value) -> tuple[float, float, float]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 3-vector of numbers, got {value!r}") from None
    if arr.shape != (3,):
        raise ValueError(f"{name} must be a 3-vector (x, y, z), got shape {arr.shape}: {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def as_points(points) -> np.ndarray:
    """Points as an (L, 3) float array (a single point (3,) becomes (1, 3))."""
    P = np.asarray(points, dtype=float)
    if P.ndim == 1:
        P = P.reshape(1, -1)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ValueError(f"points must have shape (L, 3), got {np.shape(points)}")
    return P


def per_obstacle(name: str, value, n_obstacles: int, positive: bool) -> np.ndarray:
    """A scalar (same for all) or one finite value per obstacle, as an (n_obstacles,) array."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or a sequence of numbers, got {value!r}") from None
    if arr.ndim == 0:
        arr = np.full(n_obstacles, float(arr))
    if arr.shape != (n_obstacles,):
        raise ValueError(
            f"{name} must be a scalar or have one value per obstacle ({n_obstacles}), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    if positive and np.any(arr <= 0.0):
        bad = int(np.argmax(arr <= 0.0))
        raise ValueError(f"{name} must be > 0, got {arr[bad]} for obstacle {bad}")
    return arr
