"""Per-obstacle parameter table of the pairs (20)-(22): its column layout, defined once.

One row per obstacle j. The numpy :class:`~.obstacle_set.ObstacleSet` reads the table by these
names; the compiled kernel (``pair_kernel.py``) gets the same names as C ``#define``s from
:func:`c_defines`. The rounded-cylinder columns (``rounded_cylinder_distance``) are zero for
a solid of revolution (the numpy path computes its distance itself).
"""

from __future__ import annotations

import numpy as np

from .penalty import penalty_coefficient

#: column names, in order
COLUMNS = (
    "CORE_RADIUS",  # a of the rounded cylinder (m)
    "CORE_HALF_HEIGHT",  # b (m)
    "SURFACE_OFFSET",  # rounding radius r + delta (m): c = distance to the core - offset (20)
    "ZONE_EPS",  # eps of (22) (m)
    "RHO",  # rho of (22)
    "PENALTY_COEFFICIENT",  # penalty_coefficient(eps, rho) of the cubic penalty
    "REFERENCE_X",  # reference point (the centre, or mid-axis of a revolution solid) (m)
    "REFERENCE_Y",
    "REFERENCE_Z",
)
(
    CORE_RADIUS,
    CORE_HALF_HEIGHT,
    SURFACE_OFFSET,
    ZONE_EPS,
    RHO,
    PENALTY_COEFFICIENT,
    REFERENCE_X,
    REFERENCE_Y,
    REFERENCE_Z,
) = range(len(COLUMNS))
N_COLUMNS = len(COLUMNS)
REFERENCE = slice(REFERENCE_X, REFERENCE_Z + 1)


def parameter_table(obstacles, eps: np.ndarray, rho: np.ndarray, delta_m: float) -> np.ndarray:
    """(J, N_COLUMNS) table of obstacles with thresholds ``eps`` (J,), strengths ``rho`` (J,) and
    the enlargement ``delta_m`` of (20)."""
    table = np.zeros((len(obstacles), N_COLUMNS))
    for j, obstacle in enumerate(obstacles):
        rounded = obstacle.rounded_cylinder_parameters()
        if rounded is not None:
            core_radius, core_half_height, rounding = rounded
            table[j, [CORE_RADIUS, CORE_HALF_HEIGHT, SURFACE_OFFSET]] = (
                core_radius,
                core_half_height,
                rounding + delta_m,
            )
        table[j, REFERENCE] = obstacle.reference_point
    table[:, ZONE_EPS] = eps
    table[:, RHO] = rho
    table[:, PENALTY_COEFFICIENT] = penalty_coefficient(eps, rho)
    return table


def c_defines(prefix: str = "MM_COL_") -> str:
    """``#define <prefix><NAME> <index>`` for every column, and ``<prefix>COUNT``."""
    lines = [f"#define {prefix}{name} {index}" for index, name in enumerate(COLUMNS)]
    return "\n".join(lines + [f"#define {prefix}COUNT {N_COLUMNS}"]) + "\n"
