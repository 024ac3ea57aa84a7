"""Obstacle shapes and their signed distance S(P) (19) (paper Sec. 3.2). Pure numpy.

Convention: S(P) is the *signed Euclidean distance* from a point P to the surface of the
obstacle: positive outside, zero on the surface, negative inside. Its gradient dS/dP is a
unit vector pointing away from the obstacle (outward), also inside.

Spheres and finite vertical cylinders are both *rounded cylinders* (one formula,
:func:`rounded_cylinder_distance`); a solid of revolution has its own polyline distance
(``revolution.py``), an oriented box its rounded-box distance (``box.py``). What a shape
knows besides S (zone, footprint, markers, axis) is in ``solid.py``. :data:`SHAPE_TYPES` maps
a scenario's ``type`` to its class: the one place where an obstacle type name is looked up.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

import numpy as np

from .box import Box
from .checks import as_points, positive_float, vec3
from .revolution import RevolutionSolid
from .solid import AxisSegment, FloorFootprint, MarkerGeometry, Solid

__all__ = [
    "Sphere",
    "Cylinder",
    "Box",
    "RevolutionSolid",
    "Obstacle",
    "SHAPE_TYPES",
    "shape_from_spec",
    "rounded_cylinder_distance",
    "FloorFootprint",
    "AxisSegment",
    "MarkerGeometry",
]


def rounded_cylinder_distance(
    dx, dy, dz, core_radius_m, core_half_height_m, rounding_m, with_gradient: bool = True
):
    """Signed distance S (...) to a rounded cylinder, and dS/dP (..., 3) (None without gradient).

    (dx, dy, dz) = P - centre, arrays of one shape (...); the parameters broadcast against it. In
    (rho, z) coordinates about the centre (rho the distance from the vertical axis) the core
    is the 2-D box of half-sizes (a, b) = (core_radius_m, core_half_height_m), grown by
    r = rounding_m:

        S = |max(d, 0)| + min(max(d_rho, d_z), 0) - r,   d = (rho - a, |z| - b).

    A sphere is a = b = 0, r = R (S = |P - c| - R); a cylinder a = R, b = H/2, r = 0 (exact,
    inside too). Outside the core grad S = v/|v|, v = P - its closest core point; inside (a
    cylinder, or a sphere's centre) it is the normal of the nearest face; on the axis the
    horizontal direction is +x. Passing r + delta gives the clearance c = S - delta (20).
    """
    radial = np.hypot(dx, dy)
    a = radial - core_radius_m
    b = np.abs(dz) - core_half_height_m
    a_out = np.maximum(a, 0.0)
    b_out = np.maximum(b, 0.0)
    to_core = np.hypot(a_out, b_out)
    distance = np.maximum(a, b)
    np.minimum(distance, 0.0, out=distance)
    distance += to_core
    distance -= rounding_m
    if not with_gradient:
        return distance, None
    if to_core.size and to_core.min() > 0.0:  # the usual case: outside every core
        g_radial, g_z = a_out / to_core, b_out / to_core
    else:
        outside = to_core > 0.0
        safe = np.where(outside, to_core, 1.0)
        g_radial = np.where(outside, a_out / safe, a >= b)
        g_z = np.where(outside, b_out / safe, a < b)
    g_z = g_z * np.copysign(1.0, dz)
    if radial.size and radial.min() > 0.0:  # off every axis
        along = g_radial / radial
        g_x, g_y = along * dx, along * dy
    else:
        off_axis = radial > 0.0
        safe = np.where(off_axis, radial, 1.0)
        g_x = np.where(off_axis, g_radial * dx / safe, g_radial)
        g_y = np.where(off_axis, g_radial * dy / safe, 0.0)
    return distance, np.stack(np.broadcast_arrays(g_x, g_y, g_z), axis=-1)


class _RoundedCylinder(Solid):
    """S (19) of a sphere or a cylinder: :func:`rounded_cylinder_distance` about ``center``."""

    center: tuple[float, float, float]
    radius_m: float

    @property
    def characteristic_radius_m(self) -> float:
        return self.radius_m

    @property
    def reference_point(self) -> tuple[float, float, float]:
        """The centre (the paper's Fig. 3 'distance to an obstacle' is measured from it)."""
        return self.center

    def signed_distance(self, points) -> tuple[np.ndarray, np.ndarray]:
        """S(P) (19) (L,) and dS/dP (L, 3) for points (L, 3)."""
        offset = as_points(points) - np.asarray(self.center)
        return rounded_cylinder_distance(*offset.T, *self.rounded_cylinder_parameters())


@dataclass(frozen=True)
class Sphere(_RoundedCylinder):
    """Sphere of radius ``radius_m`` centred at ``center`` (x, y, z) [m]."""

    center: tuple[float, float, float]
    radius_m: float

    type_name = "sphere"
    written_keys = ("center", "radius")

    def __post_init__(self):
        object.__setattr__(self, "center", vec3("Sphere.center", self.center))
        object.__setattr__(self, "radius_m", positive_float("Sphere.radius_m", self.radius_m))

    @classmethod
    def from_spec(cls, spec) -> "Sphere":
        return cls(center=spec.center, radius_m=spec.radius)

    @property
    def axis_z_range_m(self) -> tuple[float, float]:
        return (self.center[2], self.center[2])

    @property
    def bottom_z_m(self) -> float:
        return self.center[2] - self.radius_m

    def rounded_cylinder_parameters(self) -> tuple[float, float, float]:
        return 0.0, 0.0, self.radius_m

    def zone_semi_axes_m(self, thickness_m: float) -> tuple[float, float]:
        """The zone itself: a sphere of radius R + thickness."""
        return (self.radius_m + thickness_m,) * 2

    def marker_geometry(self) -> MarkerGeometry:
        diameter = 2.0 * self.radius_m
        return MarkerGeometry("sphere", self.center, (diameter,) * 3)

    def zone_marker_geometry(self, safety_zone_m: float) -> MarkerGeometry:
        """The zone as a SPHERE of diameter 2 x ``safety_zone_m`` about the centre."""
        return MarkerGeometry("sphere", self.center, (2.0 * safety_zone_m,) * 3)


@dataclass(frozen=True)
class Cylinder(_RoundedCylinder):
    """Finite solid cylinder, axis along world z; ``center`` is the centre of the volume.

    It spans z in [center_z - height_m/2, center_z + height_m/2].
    """

    center: tuple[float, float, float]
    radius_m: float
    height_m: float

    type_name = "cylinder"
    written_keys = ("center", "radius", "height")

    def __post_init__(self):
        object.__setattr__(self, "center", vec3("Cylinder.center", self.center))
        object.__setattr__(self, "radius_m", positive_float("Cylinder.radius_m", self.radius_m))
        object.__setattr__(self, "height_m", positive_float("Cylinder.height_m", self.height_m))

    @classmethod
    def from_spec(cls, spec) -> "Cylinder":
        return cls(center=spec.center, radius_m=spec.radius, height_m=spec.height)

    @property
    def axis_z_range_m(self) -> tuple[float, float]:
        return (self.center[2] - 0.5 * self.height_m, self.center[2] + 0.5 * self.height_m)

    @property
    def bottom_z_m(self) -> float:
        return self.axis_z_range_m[0]

    def rounded_cylinder_parameters(self) -> tuple[float, float, float]:
        return self.radius_m, 0.5 * self.height_m, 0.0

    def marker_geometry(self) -> MarkerGeometry:
        diameter = 2.0 * self.radius_m
        return MarkerGeometry("cylinder", self.center, (diameter, diameter, self.height_m))


Obstacle = Union[Sphere, Cylinder, Box, RevolutionSolid]

#: scenario ``type`` -> shape class (msg_docs/scenario.md)
SHAPE_TYPES: dict[str, type] = {cls.type_name: cls for cls in (Sphere, Cylinder, Box, RevolutionSolid)}


def shape_from_spec(spec) -> Obstacle:
    """The shape of an ``ObstacleSpec``-like record (``type`` one of :data:`SHAPE_TYPES`)."""
    if spec.type not in SHAPE_TYPES:
        raise ValueError(f"unknown obstacle type {spec.type!r}; use one of {', '.join(SHAPE_TYPES)}")
    return SHAPE_TYPES[spec.type].from_spec(spec)
