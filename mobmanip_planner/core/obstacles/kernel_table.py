"""Per-obstacle parameter table of the pairs (20)-(22): its column layout, defined once.

One row per obstacle j. The numpy :class:`~.obstacle_set.ObstacleSet` reads the table by these
names; the compiled kernel (``pair_kernel.py``) gets the same names as C ``#define``s from
:func:`c_defines`. ``KIND`` says which formula a row uses: a rounded cylinder (spheres and
cylinders, ``shapes.rounded_cylinder_distance``: CORE_RADIUS, CORE_HALF_HEIGHT), a rounded box
(``box.rounded_box_distance``: BOX_HALF_X, BOX_HALF_Y, CORE_HALF_HEIGHT as its core half z, the
yaw as YAW_COS, YAW_SIN), or another shape (a solid of revolution: its shape columns are zero;
the numpy path computes its distance itself and the compiled kernel does not take such a set).
"""

from __future__ import annotations

import numpy as np

from .penalty import penalty_coefficient

#: column names, in order
COLUMNS = (
    "KIND",  # KIND_ROUNDED_CYLINDER, KIND_BOX or KIND_OTHER
    "CORE_RADIUS",  # a of the rounded cylinder (m)
    "CORE_HALF_HEIGHT",  # b of the rounded cylinder, core half z of the box (m)
    "BOX_HALF_X",  # core half-sizes of the box in its own frame (m)
    "BOX_HALF_Y",
    "YAW_COS",  # cos, sin of the box's yaw about the vertical
    "YAW_SIN",
    "SURFACE_OFFSET",  # rounding radius r + delta (m): c = distance to the core - offset (20)
    "ZONE_EPS",  # eps of (22) (m)
    "RHO",  # rho of (22)
    "PENALTY_COEFFICIENT",  # penalty_coefficient(eps, rho) of the cubic penalty
    "REFERENCE_X",  # reference point (the centre, or mid-axis of a revolution solid) (m)
    "REFERENCE_Y",
    "REFERENCE_Z",
    "ZONE_REACH",  # bounding radius + eps + delta: the zone lies within this of the reference (m)
)
(
    KIND,
    CORE_RADIUS,
    CORE_HALF_HEIGHT,
    BOX_HALF_X,
    BOX_HALF_Y,
    YAW_COS,
    YAW_SIN,
    SURFACE_OFFSET,
    ZONE_EPS,
    RHO,
    PENALTY_COEFFICIENT,
    REFERENCE_X,
    REFERENCE_Y,
    REFERENCE_Z,
    ZONE_REACH,
) = range(len(COLUMNS))
N_COLUMNS = len(COLUMNS)
REFERENCE = slice(REFERENCE_X, REFERENCE_Z + 1)
#: values of the KIND column (``Solid.kernel_kind``)
KIND_OTHER, KIND_ROUNDED_CYLINDER, KIND_BOX = -1, 0, 1


def parameter_table(obstacles, eps: np.ndarray, rho: np.ndarray, delta_m: float) -> np.ndarray:
    """(J, N_COLUMNS) table of obstacles with thresholds ``eps`` (J,), strengths ``rho`` (J,) and
    the enlargement ``delta_m`` of (20)."""
    table = np.zeros((len(obstacles), N_COLUMNS))
    for j, obstacle in enumerate(obstacles):
        table[j, KIND] = KIND_OTHER
        rounded = obstacle.rounded_cylinder_parameters()
        box = obstacle.box_parameters() if rounded is None else None
        if rounded is not None:
            core_radius, core_half_height, rounding = rounded
            table[j, [KIND, CORE_RADIUS, CORE_HALF_HEIGHT, SURFACE_OFFSET]] = (
                KIND_ROUNDED_CYLINDER,
                core_radius,
                core_half_height,
                rounding + delta_m,
            )
        elif box is not None:
            half_x, half_y, half_z, cos_yaw, sin_yaw, rounding = box
            table[j, [KIND, BOX_HALF_X, BOX_HALF_Y, CORE_HALF_HEIGHT, YAW_COS, YAW_SIN, SURFACE_OFFSET]] = (
                KIND_BOX,
                half_x,
                half_y,
                half_z,
                cos_yaw,
                sin_yaw,
                rounding + delta_m,
            )
        table[j, REFERENCE] = obstacle.reference_point
        table[j, ZONE_REACH] = obstacle.bounding_radius_m
    table[:, ZONE_REACH] += np.asarray(eps, dtype=float) + delta_m
    table[:, ZONE_EPS] = eps
    table[:, RHO] = rho
    table[:, PENALTY_COEFFICIENT] = penalty_coefficient(eps, rho)
    return table


def c_defines(prefix: str = "MM_COL_") -> str:
    """``#define <prefix><NAME> <index>`` for every column, and ``<prefix>COUNT``."""
    lines = [f"#define {prefix}{name} {index}" for index, name in enumerate(COLUMNS)]
    return "\n".join(lines + [f"#define {prefix}COUNT {N_COLUMNS}"]) + "\n"
