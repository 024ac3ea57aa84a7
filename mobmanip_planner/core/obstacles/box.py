r"""Oriented box obstacle (any yaw about the vertical) with a smooth signed distance S(P) (19).

A box is ``center`` (the centre of its volume), ``size`` (full edge lengths along its own x, y,
z) and ``yaw`` (rotation about the world z axis): a standing cabinet, a lying table top or
shelf board, a wall. It is modelled as a *rounded box*: the core box of half-sizes
h = size/2 - r (the box shrunk by the rounding radius r) grown by r. With
p = R(yaw)^T (P - centre) and d = |p| - h (per axis),

.. math::  S(P) = \lVert \max(d, 0) \rVert + \min(\max_k d_k, 0) - r .

Outside the core (S > -r, i.e. everywhere a collision point can be without penetrating the
box by more than r) S is C^1: its gradient is the unit vector from the closest core point,
continuous across the faces' edges because the edges and corners are quarter-cylinders and
sphere octants of radius r. The faces coincide with the box's faces; only the edges and
corners are rounded *inwards* (by at most r (sqrt(3) - 1) ~ 0.73 r at a corner), so the
obstacle is slightly smaller than the box there. :data:`BOX_ROUNDING_M` = 0.01 m keeps that
below 7.3 mm; a board thinner than 4 r gets r = a quarter of its thickness. Inside the core
(deep penetration) S is the exact box distance and grad S the normal of the nearest face.

The same formula is compiled into the pair kernel (``pair_kernel.py``, the box branch of the
loop) from the table columns of ``kernel_table.py``; :func:`rounded_box_distance` is its numpy
twin used by the :class:`~.obstacle_set.ObstacleSet`.

Safety zone: a box has no centre or axis of the paper's zone radius, so its characteristic
radius (the zone thickness is ``safety_zone_m - characteristic_radius_m``, ``solid.py``) is the
radius of its largest inscribed sphere, half its smallest edge: a cube of 0.5 m gets the zone
of a sphere of radius 0.25 m, a wall or a board the scenario's zone less half its thickness.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .checks import as_points, finite_float, positive_float, vec3
from .solid import FloorFootprint, FloorRectangle, MarkerGeometry, Solid

__all__ = ["Box", "BOX_ROUNDING_M", "rounded_box_distance", "yaw_quaternion"]

#: rounding radius r of the rounded box (m); a quarter of the smallest edge when that is less
BOX_ROUNDING_M = 0.01


def yaw_quaternion(yaw_rad: float) -> tuple[float, float, float, float]:
    """The unit quaternion (x, y, z, w) of a rotation by ``yaw_rad`` about the z axis."""
    return (0.0, 0.0, math.sin(0.5 * yaw_rad), math.cos(0.5 * yaw_rad))


def rounded_box_distance(
    dx, dy, dz, half_x, half_y, half_z, cos_yaw, sin_yaw, rounding_m, with_gradient: bool = True
):
    """Signed distance S (...) to rounded boxes, and dS/dP (..., 3) (None without gradient).

    (dx, dy, dz) = P - centre, arrays of one shape (...); core half-sizes, yaw (as cos, sin) and
    rounding r broadcast against them (see the module docstring). Passing r + delta as
    ``rounding_m`` gives the clearance c = S - delta (20). Inside the core the gradient is the
    normal of the nearest face (ties: x before y before z); on a face plane p_k = 0 it points
    to +k.
    """
    lx = cos_yaw * dx + sin_yaw * dy
    ly = cos_yaw * dy - sin_yaw * dx
    qx = np.abs(lx) - half_x
    qy = np.abs(ly) - half_y
    qz = np.abs(dz) - half_z
    ox, oy, oz = np.maximum(qx, 0.0), np.maximum(qy, 0.0), np.maximum(qz, 0.0)
    to_core = np.sqrt(ox * ox + oy * oy + oz * oz)
    deepest = np.maximum(np.maximum(qx, qy), qz)
    distance = to_core + np.minimum(deepest, 0.0) - rounding_m
    if not with_gradient:
        return distance, None
    outside = to_core > 0.0
    safe = np.where(outside, to_core, 1.0)
    face_x = qx >= np.maximum(qy, qz)
    face_y = ~face_x & (qy >= qz)
    face_z = ~face_x & ~face_y
    ux = np.where(outside, ox / safe, face_x) * np.where(lx >= 0.0, 1.0, -1.0)
    uy = np.where(outside, oy / safe, face_y) * np.where(ly >= 0.0, 1.0, -1.0)
    uz = np.where(outside, oz / safe, face_z) * np.where(dz >= 0.0, 1.0, -1.0)
    gx = cos_yaw * ux - sin_yaw * uy
    gy = sin_yaw * ux + cos_yaw * uy
    return distance, np.stack(np.broadcast_arrays(gx, gy, uz), axis=-1)


@dataclass(frozen=True)
class Box(Solid):
    """Box of edge lengths ``size`` (x, y, z in its own frame) centred at ``center``, turned by
    ``yaw_rad`` about the vertical; a rounded box (module docstring)."""

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    yaw_rad: float = 0.0

    type_name = "box"
    written_keys = ("center", "size", "yaw")
    optional_keys = ("yaw",)

    def __post_init__(self):
        object.__setattr__(self, "center", vec3("Box.center", self.center))
        size = vec3("Box.size", self.size)
        for axis, value in zip("xyz", size):
            positive_float(f"Box.size.{axis}", value)
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "yaw_rad", finite_float("Box.yaw_rad", self.yaw_rad))

    @classmethod
    def from_spec(cls, spec) -> "Box":
        return cls(center=spec.center, size=spec.size, yaw_rad=spec.yaw)

    # --- geometry -------------------------------------------------------------------------
    @property
    def rounding_m(self) -> float:
        """Rounding radius r: :data:`BOX_ROUNDING_M`, or a quarter of the smallest edge."""
        return min(BOX_ROUNDING_M, 0.25 * min(self.size))

    @property
    def core_half_sizes_m(self) -> tuple[float, float, float]:
        r = self.rounding_m
        return tuple(0.5 * s - r for s in self.size)

    @property
    def half_sizes_m(self) -> tuple[float, float, float]:
        return tuple(0.5 * s for s in self.size)

    @property
    def characteristic_radius_m(self) -> float:
        """Half the smallest edge (the largest inscribed sphere; module docstring)."""
        return 0.5 * min(self.size)

    @property
    def reference_point(self) -> tuple[float, float, float]:
        return self.center

    @property
    def axis_z_range_m(self) -> tuple[float, float]:
        return (self.center[2] - 0.5 * self.size[2], self.center[2] + 0.5 * self.size[2])

    @property
    def bottom_z_m(self) -> float:
        return self.axis_z_range_m[0]

    @property
    def horizontal_radius_m(self) -> float:
        """Half the diagonal of the box's floor rectangle (its circumscribed circle)."""
        return 0.5 * math.hypot(self.size[0], self.size[1])

    @property
    def bounding_radius_m(self) -> float:
        return 0.5 * math.sqrt(sum(s * s for s in self.size))

    def box_parameters(self) -> tuple[float, float, float, float, float, float]:
        """(core half x, y, z, cos yaw, sin yaw, rounding r): the kernel table's box row."""
        hx, hy, hz = self.core_half_sizes_m
        return hx, hy, hz, math.cos(self.yaw_rad), math.sin(self.yaw_rad), self.rounding_m

    def signed_distance(self, points) -> tuple[np.ndarray, np.ndarray]:
        """S(P) (19) (L,) and dS/dP (L, 3) for points (L, 3)."""
        offset = as_points(points) - np.asarray(self.center)
        return rounded_box_distance(*offset.T, *self.box_parameters())

    # --- zone, footprint, markers ------------------------------------------------------------
    def zone_semi_axes_m(self, thickness_m: float) -> tuple[float, float]:
        """{S <= t} lies in the box grown by t; its horizontal rectangle in the circle of radius
        hypot(hx + t, hy + t), so the ellipsoid of the bounding cylinder encloses it."""
        hx, hy, hz = self.half_sizes_m
        t = float(thickness_m)
        return math.sqrt(1.5) * math.hypot(hx + t, hy + t), math.sqrt(3.0) * (hz + t)

    def floor_footprint(self, platform_top_m: float) -> FloorFootprint | None:
        """The circumscribed disc of the floor rectangle (callers that take discs); see
        :meth:`floor_rectangle` for the exact footprint."""
        if self.bottom_z_m > platform_top_m:
            return None
        return FloorFootprint(self.center[0], self.center[1], self.horizontal_radius_m)

    def floor_rectangle(self, platform_top_m: float) -> FloorRectangle | None:
        """The oriented rectangle the box occupies on the floor, None when above the platform."""
        if self.bottom_z_m > platform_top_m:
            return None
        hx, hy, _ = self.half_sizes_m
        return FloorRectangle(self.center[0], self.center[1], hx, hy, self.yaw_rad)

    def marker_geometry(self) -> MarkerGeometry:
        """A CUBE: pose = centre and yaw, scale = edge lengths (as RViz draws it)."""
        return MarkerGeometry("cube", self.center, self.size, (), yaw_quaternion(self.yaw_rad))

    def zone_marker_geometry(self, safety_zone_m: float) -> MarkerGeometry:
        """The zone's bounding box: a CUBE grown by the zone thickness on every side."""
        grow = 2.0 * max(safety_zone_m - self.characteristic_radius_m, 0.0)
        scale = tuple(s + grow for s in self.size)
        return MarkerGeometry("cube", self.center, scale, (), yaw_quaternion(self.yaw_rad))

    def axis_segment(self):
        """The vertical axis through the centre; radius the circumscribed one (plots)."""
        segment = super().axis_segment()
        return segment._replace(radius_m=self.horizontal_radius_m)
