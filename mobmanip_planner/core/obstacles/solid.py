"""What every obstacle shape knows about itself, besides its distance S(P) (19).

Each shape (``shapes.Sphere``, ``shapes.Cylinder``, ``box.Box``, ``revolution.RevolutionSolid``)
is a frozen dataclass deriving from :class:`Solid`. It owns its behaviour, so no caller branches
on a type name: the safety zone of Sec. 4 and the eps of (22), whether it contains a point, what
it occupies on the floor (global layer: a disc, and an oriented rectangle), its vertical axis
(plots, Fig. 3 and top view), its RViz/Foxglove marker and that of its zone
(``visual/markers.py``), and the bounding ellipsoid of its zone (prefilter of (21)).

Safety zone: the scenario gives a zone *radius* measured from the obstacle's centre/axis
(paper Sec. 4: 0.5 for obstacles of radius 0.25). The zone's thickness beyond the surface is
``safety_zone_m - characteristic_radius_m`` and the zone is {S(P) <= thickness}. With the
enlargement delta of (20), c = S - delta, the zone is c <= eps with
eps = safety_zone_m - characteristic_radius_m - delta_m, the eps of the penalty (22).
"""

from __future__ import annotations

import math
from typing import ClassVar, NamedTuple

import numpy as np

from .checks import as_points, non_negative_float, positive_float


class FloorFootprint(NamedTuple):
    """The disc an obstacle occupies on the floor: centre (x, y) and radius (m)."""

    x: float
    y: float
    radius_m: float


class FloorRectangle(NamedTuple):
    """The oriented rectangle an obstacle occupies on the floor: centre (x, y), half-lengths
    along its own x and y, and its yaw about the vertical (rad)."""

    x: float
    y: float
    half_x_m: float
    half_y_m: float
    yaw_rad: float


class AxisSegment(NamedTuple):
    """An obstacle's vertical axis (a sphere's is its centre) and its largest radius (m)."""

    xy: tuple[float, float]
    z_low_m: float
    z_high_m: float
    radius_m: float


class MarkerGeometry(NamedTuple):
    """What a visualization_msgs/Marker of a shape needs: type name, pose position, scale, and for
    a TRIANGLE_LIST solid of revolution its (h, r) profile (the mesh and the marker text), and
    the pose's orientation (x, y, z, w) (a box's yaw)."""

    marker_type: str
    position: tuple[float, float, float]
    scale: tuple[float, float, float]
    profile: tuple[tuple[float, float], ...] = ()
    orientation_xyzw: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)


class Solid:
    """Behaviour shared by all obstacle shapes.

    A subclass defines ``type_name`` and ``written_keys`` (its scenario ``type`` and keys),
    :meth:`from_spec`, ``characteristic_radius_m``, ``reference_point``, ``axis_z_range_m``,
    ``bottom_z_m``, :meth:`signed_distance` and :meth:`marker_geometry`; a sphere overrides the
    zone drawing and the zone's bounding ellipsoid, spheres and cylinders give their
    :meth:`rounded_cylinder_parameters`, a box its :meth:`box_parameters` (the compiled
    kernel's rows), its zone, footprints (:meth:`floor_footprint` disc, :meth:`floor_rectangle`)
    and markers (``box.py``).
    """

    #: the scenario's ``type`` of this shape, the keys a scenario entry of it has, and which of
    #: those may be omitted (every entry may also carry an ``id``)
    type_name: ClassVar[str] = ""
    written_keys: ClassVar[tuple[str, ...]] = ()
    optional_keys: ClassVar[tuple[str, ...]] = ()

    @classmethod
    def from_spec(cls, spec) -> "Solid":  # pragma: no cover - every shape defines it
        """The shape of an ``ObstacleSpec``-like record (``center``, ``radius``, ``height``, ``profile``)."""
        raise NotImplementedError

    characteristic_radius_m: float
    reference_point: tuple[float, float, float]
    axis_z_range_m: tuple[float, float]
    bottom_z_m: float

    def signed_distance(self, points) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        """S(P) (19) (L,) and dS/dP (L, 3) for points (L, 3)."""
        raise NotImplementedError

    def marker_geometry(self) -> MarkerGeometry:  # pragma: no cover
        """The marker drawing the obstacle itself (msg_docs/markers.md)."""
        raise NotImplementedError

    def rounded_cylinder_parameters(self) -> tuple[float, float, float] | None:
        """(core radius, core half-height, rounding radius) when the shape is a rounded cylinder
        (``rounded_cylinder.rounded_cylinder_distance``; the compiled pair kernel), else None."""
        return None

    def box_parameters(self) -> tuple[float, float, float, float, float, float] | None:
        """(core half x, y, z, cos yaw, sin yaw, rounding radius) when the shape is a rounded box
        (``box.rounded_box_distance``; the compiled pair kernel), else None."""
        return None

    @property
    def kernel_kind(self) -> int:
        """Row kind of the shape in ``kernel_table``: KIND_ROUNDED_CYLINDER, KIND_BOX, or
        KIND_OTHER (distance by :meth:`signed_distance` in numpy only)."""
        if self.rounded_cylinder_parameters() is not None:
            return 0
        return 1 if self.box_parameters() is not None else -1

    # --- safety zone (Sec. 4) and the eps of (22) -----------------------------------------
    def zone_thickness(self, safety_zone_m: float) -> float:
        """Thickness of the safety zone beyond the surface: safety_zone_m - characteristic radius."""
        zone = positive_float("safety_zone_m", safety_zone_m)
        thickness = zone - self.characteristic_radius_m
        if thickness <= 0.0:
            raise ValueError(
                f"safety_zone_m={zone} must exceed the characteristic radius "
                f"{self.characteristic_radius_m} of {self!r}"
            )
        return thickness

    def zone_threshold(self, safety_zone_m: float, delta_m: float) -> float:
        """eps of (22): c = S - delta <= eps  <=>  S <= zone thickness (point inside the zone)."""
        delta = non_negative_float("delta_m", delta_m)
        eps = self.zone_thickness(safety_zone_m) - delta
        if eps <= 0.0:
            raise ValueError(
                f"zone threshold eps = safety_zone_m - radius - delta_m = {eps} must be > 0 "
                f"(safety_zone_m={safety_zone_m}, delta_m={delta_m}) for {self!r}"
            )
        return eps

    def zone_semi_axes_m(self, thickness_m: float) -> tuple[float, float]:
        """(horizontal, vertical) semi-axes of an ellipsoid about ``reference_point`` enclosing
        {S <= thickness_m}: the smallest enclosing ellipsoid of its bounding cylinder (radius
        R + t, half-height h + t), semi-axes sqrt(3/2) (R + t) and sqrt(3) (h + t)."""
        low, high = self.axis_z_range_m
        return (
            math.sqrt(1.5) * (self.characteristic_radius_m + thickness_m),
            math.sqrt(3.0) * (0.5 * (high - low) + thickness_m),
        )

    def zone_marker_geometry(self, safety_zone_m: float) -> MarkerGeometry:
        """The zone as a vertical CYLINDER: diameter 2 x ``safety_zone_m``, (zone - radius) taller
        than the axis at each end (the bounding cylinder of the zone {S <= thickness})."""
        low, high = self.axis_z_range_m
        diameter = 2.0 * safety_zone_m
        height = (high - low) + 2.0 * max(safety_zone_m - self.characteristic_radius_m, 0.0)
        return MarkerGeometry("cylinder", self.reference_point, (diameter, diameter, height))

    # --- what the planning layer and the plots ask ------------------------------------------
    def contains(self, point_xyz, margin_m: float = 0.0) -> bool:
        """True iff S(P) (19) < ``margin_m``: P lies inside the obstacle grown by ``margin_m``
        (strictly: a point on the grown surface is outside; with margin_m = delta this is a
        violated constraint (20))."""
        distance, _ = self.signed_distance(as_points(point_xyz)[:1])
        return bool(distance[0] < margin_m)

    def floor_footprint(self, platform_top_m: float) -> FloorFootprint | None:
        """The disc the obstacle occupies on the floor, radius its widest radius, when its bottom
        is at or below ``platform_top_m`` (the platform can hit it); None otherwise."""
        if self.bottom_z_m > platform_top_m:
            return None
        x, y, _ = self.reference_point
        return FloorFootprint(x, y, self.characteristic_radius_m)

    def floor_rectangle(self, platform_top_m: float) -> FloorRectangle | None:
        """The oriented rectangle the obstacle occupies on the floor (a box's own; for a round
        shape the square around its :meth:`floor_footprint` disc, yaw 0), or None when its
        bottom is above ``platform_top_m``."""
        disc = self.floor_footprint(platform_top_m)
        if disc is None:
            return None
        return FloorRectangle(disc.x, disc.y, disc.radius_m, disc.radius_m, 0.0)

    @property
    def bounding_radius_m(self) -> float:
        """Radius of the smallest sphere about ``reference_point`` that encloses the obstacle."""
        low, high = self.axis_z_range_m
        return math.hypot(self.characteristic_radius_m, 0.5 * (high - low))

    def axis_segment(self) -> AxisSegment:
        """The vertical axis and widest radius (the plots' Fig. 3 distance and top view)."""
        x, y, _ = self.reference_point
        low, high = self.axis_z_range_m
        return AxisSegment((x, y), low, high, self.characteristic_radius_m)
