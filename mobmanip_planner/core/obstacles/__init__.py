"""Obstacles (paper Sec. 3.2): shapes and their distance (19) (``shapes``, ``box``, ``revolution``, with what
every shape knows of itself in ``solid``), the penalty (22) (``penalty``), clearances (20) and the
perturbation (21) over a set (``obstacle_set``, with its ``zone_prefilter`` and ``kernel_table``),
the compiled pair kernel (``pair_kernel``), and the robot's avoidance with its joint-limit guard
(``avoidance``)."""

from .box import Box
from .obstacle_set import ObstacleSet, PerturbationResult, perturbation_21
from .penalty import cubic_penalty, quadratic_penalty
from .shapes import SHAPE_TYPES, Cylinder, Obstacle, RevolutionSolid, Sphere, shape_from_spec
from .solid import AxisSegment, FloorFootprint, FloorRectangle, MarkerGeometry, Solid

__all__ = [
    "ObstacleSet",
    "PerturbationResult",
    "perturbation_21",
    "cubic_penalty",
    "quadratic_penalty",
    "SHAPE_TYPES",
    "Box",
    "Cylinder",
    "Obstacle",
    "RevolutionSolid",
    "Sphere",
    "shape_from_spec",
    "AxisSegment",
    "FloorFootprint",
    "FloorRectangle",
    "MarkerGeometry",
    "Solid",
]
