r"""Geometry of route planning: the platform's box against floor discs and oriented rectangles,
a spatial index over them, and the arm's obstacles in 3-D.

**Floor items.** Every obstacle the platform can touch is a *core* grown by a rounding radius
rho: a :class:`Disc` is a point core with rho = its radius, a :class:`Rect` (a box's floor
rectangle, ``core/obstacles/box.py``) is a rectangle core with rho = 0. A safety zone or a
margin only grows rho, so discs and rectangles share one distance,

.. math::  d_i(\text{pose}) = \operatorname{dist}(\text{box}(\text{pose}), \text{core}_i) - \rho_i ,

negative when they overlap. Box to core is the distance of two oriented rectangles (a point
is a rectangle of half-sizes 0): when the separating-axis test over the four edge normals
finds them apart, the exact distance is the least distance of a corner of either to the other
(the closest features of two disjoint convex polygons are a vertex and an edge); when not, the
largest (negative) axis gap, the penetration depth. :func:`box_core_distances` is the
vectorised form (poses x items), :meth:`FloorIndex.clearance` the scalar one used per state of
a search.

**Spatial index.** :class:`FloorIndex` cuts long rectangles into pieces no longer than
``PIECE_M`` (a wall stays exact: the distance to a union is the least distance to its pieces),
puts the pieces' centres in a ``scipy.spatial.cKDTree`` and caches, per grid cell of side
``CELL_M``, the pieces that can come within ``FREE_M`` of the box for any pose in the cell: a
query radius of box circumradius + the piece's extent (half diagonal + rho) + half the cell's
diagonal + ``FREE_M``. A validity check is then a dictionary look-up plus the distance to a
handful of pieces, whatever the number of obstacles; building a cell costs one tree query
(O(log N)). Items outside the list are farther than ``FREE_M``, so the clearance it returns is
exact below ``FREE_M`` and capped there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: grid cell of the spatial index (m)
CELL_M = 0.25
#: clearance beyond which the index does not look (m): it caps :meth:`FloorIndex.clearance`
FREE_M = 0.3
#: longest piece a long rectangle is cut into (m)
PIECE_M = 0.6


@dataclass(frozen=True)
class Disc:
    """An obstacle's footprint on the floor: centre (x, y) and radius (m); its height range
    (for the arm's approach; unknown: all heights)."""

    x: float
    y: float
    radius_m: float
    z_range_m: tuple[float, float] = (-math.inf, math.inf)
    overhead: bool = False  # above the platform's top: only the arm's column must keep clear

    def core(self) -> tuple[float, float, float, float, float]:
        return (self.x, self.y, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Rect:
    """An oriented rectangle on the floor (a box's ``floor_rectangle``): centre, half-lengths
    along its own axes, yaw (rad), height range. Its core is itself (``radius_m`` 0)."""

    x: float
    y: float
    half_x_m: float
    half_y_m: float
    yaw_rad: float = 0.0
    z_range_m: tuple[float, float] = (-math.inf, math.inf)
    overhead: bool = False  # above the platform's top: only the arm's column must keep clear

    radius_m = 0.0

    def core(self) -> tuple[float, float, float, float, float]:
        return (self.x, self.y, self.half_x_m, self.half_y_m, self.yaw_rad)


_CORES: list = [None, None]  # the last large tuple of items and its rows (a search asks often)


def cores(items) -> np.ndarray:
    """(N, 5) rows (x, y, half x, half y, yaw) of floor items (read-only)."""
    if _CORES[0] is items:
        return _CORES[1]
    rows = np.array([item.core() for item in items], dtype=float).reshape(-1, 5)
    rows.flags.writeable = False
    if isinstance(items, tuple) and len(items) > 64:
        _CORES[:] = [items, rows]
    return rows


def box_frame(footprint) -> tuple[float, float, float, float]:
    """(offset x, offset y, half x, half y) of the platform's box in the platform frame."""
    (x0, x1), (y0, y1) = footprint.box_x_m, footprint.box_y_m
    return 0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (x1 - x0), 0.5 * (y1 - y0)


def circumradius_m(footprint) -> float:
    """Distance from the platform's centre (the pose) to its box's farthest corner."""
    (x0, x1), (y0, y1) = footprint.box_x_m, footprint.box_y_m
    return math.hypot(max(abs(x0), abs(x1)), max(abs(y0), abs(y1)))


def _rect_point_distance(px, py, hx, hy):
    """Signed distance of points (frame of a centred rectangle) to the rectangle."""
    qx, qy = np.abs(px) - hx, np.abs(py) - hy
    outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
    return outside + np.minimum(np.maximum(qx, qy), 0.0)


def box_core_distances(footprint, poses, core_rows) -> np.ndarray:
    """Distance (K, N) from the box at ``poses`` (K, 3) to the cores ``core_rows`` (N, 5)
    (negative: the penetration depth; see the module text)."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    rows = np.asarray(core_rows, dtype=float).reshape(-1, 5)
    ox, oy, ax, ay = box_frame(footprint)
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    acx = poses[:, 0][:, None] + c * ox - s * oy
    acy = poses[:, 1][:, None] + s * ox + c * oy
    bx, by, bhx, bhy = (rows[:, k][None, :] for k in range(4))
    cb, sb = np.cos(rows[:, 4])[None, :], np.sin(rows[:, 4])[None, :]
    dx, dy = bx - acx, by - acy
    # separating axes: the box's x and y, the core's x and y
    gaps = []
    for nx, ny in ((c, s), (-s, c), (cb, sb), (-sb, cb)):
        radius = (
            ax * np.abs(c * nx + s * ny)
            + ay * np.abs(-s * nx + c * ny)
            + bhx * np.abs(cb * nx + sb * ny)
            + bhy * np.abs(-sb * nx + cb * ny)
        )
        gaps.append(np.abs(dx * nx + dy * ny) - radius)
    separation = np.max(gaps, axis=0)
    best = np.full(separation.shape, np.inf)
    for ex, ey in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        # a corner of the core in the box's frame
        wx, wy = dx + ex * bhx * cb - ey * bhy * sb, dy + ex * bhx * sb + ey * bhy * cb
        best = np.minimum(best, _rect_point_distance(c * wx + s * wy, -s * wx + c * wy, ax, ay))
        # a corner of the box in the core's frame
        vx, vy = -dx + ex * ax * c - ey * ay * s, -dy + ex * ax * s + ey * ay * c
        best = np.minimum(best, _rect_point_distance(cb * vx + sb * vy, -sb * vx + cb * vy, bhx, bhy))
    return np.where(separation > 0.0, best, separation)


def box_clearance(footprint, pose, items, radii) -> float:
    """Least distance from the platform's box at ``pose`` to the floor ``items`` grown to the
    rounding ``radii`` (N,) (negative: overlap); inf without items."""
    if not items:
        return math.inf
    distance = box_core_distances(footprint, pose, cores(items))[0]
    return float(np.min(distance - np.asarray(radii, dtype=float)))


def column_footprint(footprint):
    """The arm's column as a footprint of its own (a point box at ``column_xy_m``), or None when
    the robot does not say where its column stands (its overhead items then keep the box out)."""
    column = getattr(footprint, "column_xy_m", None)
    if column is None:
        return None
    from dataclasses import replace

    return replace(footprint, box_x_m=(column[0], column[0]), box_y_m=(column[1], column[1]))


def overhead_mask(footprint, items) -> np.ndarray:
    """(N,) the items only the arm's column must keep clear of (the overhead rule of
    ``route_search.py``): overhead items, when the footprint knows its column."""
    if column_footprint(footprint) is None:
        return np.zeros(len(items), dtype=bool)
    return np.array([bool(getattr(item, "overhead", False)) for item in items], dtype=bool)


def platform_core_distances(footprint, poses, items) -> np.ndarray:
    """Distance (K, N) from the robot at ``poses`` (K, 3) to the cores of ``items``: the box's to
    floor items, the column's to overhead ones (:func:`overhead_mask`)."""
    rows = cores(items)
    above = overhead_mask(footprint, items)
    out = box_core_distances(footprint, poses, rows)
    if above.any():
        out[:, above] = box_core_distances(column_footprint(footprint), poses, rows[above])
    return out


def platform_clearance(footprint, pose, items, radii) -> float:
    """:func:`box_clearance` with the overhead rule (:func:`platform_core_distances`)."""
    if not items:
        return math.inf
    distance = platform_core_distances(footprint, pose, items)[0]
    return float(np.min(distance - np.asarray(radii, dtype=float)))


class PlatformIndex:
    """Two :class:`FloorIndex` es, the box's over the floor items and the column's over the
    overhead items: the clearance is the lesser (``reach``: the box's circumradius)."""

    def __init__(self, footprint, core_rows, radii, above):
        rows, radii, above = np.asarray(core_rows, float).reshape(-1, 5), np.asarray(radii, float), above
        self.floor = FloorIndex(footprint, rows[~above], radii[~above])
        self.column = FloorIndex(column_footprint(footprint), rows[above], radii[above])
        self.reach, self.free = self.floor.reach, self.floor.free

    def clearance(self, x: float, y: float, heading: float) -> float:
        d = self.floor.clearance(x, y, heading)
        return min(d, self.column.clearance(x, y, heading)) if d > 0.0 else d


def _split(row, rho, piece_m):
    """Pieces (x, y, hx, hy, yaw, rho) of a core, none longer than ``piece_m``."""
    x, y, hx, hy, yaw = row
    c, s = math.cos(yaw), math.sin(yaw)
    nx, ny = max(1, math.ceil(2 * hx / piece_m)), max(1, math.ceil(2 * hy / piece_m))
    pieces = []
    for i in range(nx):
        for j in range(ny):
            lx, ly = -hx + (2 * i + 1) * hx / nx, -hy + (2 * j + 1) * hy / ny
            pieces.append((x + c * lx - s * ly, y + s * lx + c * ly, hx / nx, hy / ny, yaw, rho))
    return pieces


class FloorIndex:
    """The floor items of one search level, indexed for per-state clearance queries (module
    text): ``clearance(x, y, heading)`` is the box's least distance to the grown items, exact
    below ``FREE_M`` and capped there."""

    def __init__(self, footprint, core_rows, radii, cell_m: float = CELL_M, free_m: float = FREE_M):
        from scipy.spatial import cKDTree

        self.ox, self.oy, self.ax, self.ay = box_frame(footprint)
        self.half_diagonal = math.hypot(self.ax, self.ay)
        self.reach = circumradius_m(footprint)
        self.cell, self.free = float(cell_m), float(free_m)
        pieces = []
        for row, rho in zip(np.asarray(core_rows, dtype=float).reshape(-1, 5), np.asarray(radii, float)):
            pieces.extend(_split(row, float(rho), PIECE_M))
        self.pieces = np.array(pieces, dtype=float).reshape(-1, 6)
        extent = np.hypot(self.pieces[:, 2], self.pieces[:, 3]) + self.pieces[:, 5]
        self.extent = extent
        self.tree = cKDTree(self.pieces[:, :2]) if len(self.pieces) else None
        self.slack = self.reach + 0.5 * math.sqrt(2.0) * self.cell + self.free
        self.query_m = self.slack + (float(extent.max()) if len(extent) else 0.0)
        self._cells: dict[tuple[int, int], tuple] = {}

    def candidates(self, x: float, y: float) -> tuple:
        """The pieces that can come within ``free_m`` of the box at a pose in the cell of (x, y):
        tuples (x, y, hx, hy, cos yaw, sin yaw, rho, extent)."""
        key = (math.floor(x / self.cell), math.floor(y / self.cell))
        found = self._cells.get(key)
        if found is None:
            found = ()
            if self.tree is not None:
                centre = ((key[0] + 0.5) * self.cell, (key[1] + 0.5) * self.cell)
                near = []
                for k in self.tree.query_ball_point(centre, self.query_m):
                    px, py, hx, hy, yaw, rho = (float(v) for v in self.pieces[k])  # not numpy's
                    if math.hypot(px - centre[0], py - centre[1]) <= self.slack + float(self.extent[k]):
                        near.append(
                            (px, py, hx, hy, math.cos(yaw), math.sin(yaw), rho, float(self.extent[k]))
                        )
                # nearest first: the best distance so far then skips most of the others
                near.sort(key=lambda n: math.hypot(n[0] - centre[0], n[1] - centre[1]) - n[7])
                found = tuple(near)
            self._cells[key] = found
        return found

    def clearance(self, x: float, y: float, heading: float) -> float:
        c, s = math.cos(heading), math.sin(heading)
        ox, oy, ax, ay = self.ox, self.oy, self.ax, self.ay
        acx, acy = x + c * ox - s * oy, y + s * ox + c * oy
        best, half_diagonal = self.free, self.half_diagonal
        for px, py, hx, hy, cb, sb, rho, extent in self.candidates(x, y):
            dx, dy = px - acx, py - acy
            if dx * dx + dy * dy >= (best + half_diagonal + extent) ** 2:
                continue  # farther than the best so far, whatever the orientations
            if hx == 0.0 and hy == 0.0:  # a disc: the distance of its centre to the box
                qx, qy = abs(c * dx + s * dy) - ax, abs(-s * dx + c * dy) - ay
                if qx > 0.0 or qy > 0.0:
                    d = math.hypot(max(qx, 0.0), max(qy, 0.0))
                else:
                    d = max(qx, qy)
            else:
                d = _rect_rect(c, s, ax, ay, dx, dy, cb, sb, hx, hy, best + rho)
            d -= rho
            if d < best:
                best = d
        return best


def _rect_rect(c, s, ax, ay, dx, dy, cb, sb, bx, by, enough=math.inf) -> float:
    """Scalar twin of :func:`box_core_distances` for one box (axes (c, s), halves ax, ay) and one
    rectangle (axes (cb, sb), halves bx, by) whose centre is (dx, dy) from the box's centre; a
    separating gap of ``enough`` or more is returned as it is (the distance is at least that)."""
    separation = -math.inf
    for nx, ny in ((c, s), (-s, c), (cb, sb), (-sb, cb)):
        radius = (
            ax * abs(c * nx + s * ny)
            + ay * abs(-s * nx + c * ny)
            + bx * abs(cb * nx + sb * ny)
            + by * abs(-sb * nx + cb * ny)
        )
        gap = abs(dx * nx + dy * ny) - radius
        if gap > separation:
            separation = gap
    if separation <= 0.0 or separation >= enough:
        return separation
    best = math.inf
    for ex, ey in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        wx, wy = dx + ex * bx * cb - ey * by * sb, dy + ex * bx * sb + ey * by * cb
        qx, qy = abs(c * wx + s * wy) - ax, abs(-s * wx + c * wy) - ay
        best = min(best, math.hypot(max(qx, 0.0), max(qy, 0.0)))
        vx, vy = -dx + ex * ax * c - ey * ay * s, -dy + ex * ax * s + ey * ay * c
        qx, qy = abs(cb * vx + sb * vy) - bx, abs(-sb * vx + cb * vy) - by
        best = min(best, math.hypot(max(qx, 0.0), max(qy, 0.0)))
    return best


# --- the arm's obstacles in 3-D ------------------------------------------------------------
@dataclass(frozen=True)
class ArmObstacle:
    """An obstacle above the platform, as the end-effector path sees it: a ball (``center``,
    surface ``radius_m``) or, with ``half_sizes_m``, a box of that yaw; ``zone_radius_m`` is its
    safety zone's radius (the zone's thickness beyond the surface: zone_radius_m - radius_m)."""

    center: tuple[float, float, float]
    zone_radius_m: float
    radius_m: float = 0.0
    half_sizes_m: tuple[float, float, float] | None = None
    yaw_rad: float = 0.0

    @property
    def thickness_m(self) -> float:
        return max(self.zone_radius_m - self.radius_m, 0.0)

    def surface_distance(self, points) -> np.ndarray:
        """Distance (L,) of points (L, 3) to the obstacle's surface."""
        if self.half_sizes_m is None:
            return point_ball_distance(points, self.center, self.radius_m)
        p = np.asarray(points, dtype=float).reshape(-1, 3) - np.asarray(self.center)
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        local = np.column_stack([c * p[:, 0] + s * p[:, 1], -s * p[:, 0] + c * p[:, 1], p[:, 2]])
        q = np.abs(local) - np.asarray(self.half_sizes_m)
        return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)

    def blocked_heights(self, x: float, y: float, grow_m: float) -> tuple[float, float] | None:
        """The heights at (x, y) closer than ``grow_m`` to the surface, or None."""
        cx, cy, cz = self.center
        if self.half_sizes_m is None:
            reach = self.radius_m + grow_m
            horizontal = math.hypot(x - cx, y - cy)
            if horizontal >= reach:
                return None
            rise = math.sqrt(reach**2 - horizontal**2)
            return cz - rise, cz + rise
        hx, hy, hz = self.half_sizes_m
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        lx, ly = c * (x - cx) + s * (y - cy), -s * (x - cx) + c * (y - cy)
        horizontal = math.hypot(max(abs(lx) - hx, 0.0), max(abs(ly) - hy, 0.0))
        if horizontal >= grow_m:
            return None
        rise = math.sqrt(grow_m**2 - horizontal**2)
        return cz - hz - rise, cz + hz + rise


def point_item_distance(points, item) -> np.ndarray:
    """Distance (L,) from points (L, 3) to the surface of a floor item taken as a vertical prism
    over its height range (a disc: a cylinder; conservative for a sphere on the floor)."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    x, y, hx, hy, yaw = item.core()
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = p[:, 0] - x, p[:, 1] - y
    horizontal = _rect_point_distance(c * dx + s * dy, -s * dx + c * dy, hx, hy) - item.radius_m
    low, high = item.z_range_m
    vertical = np.maximum(low - p[:, 2], p[:, 2] - high)
    outside = np.hypot(np.maximum(horizontal, 0.0), np.maximum(vertical, 0.0))
    return outside + np.minimum(np.maximum(horizontal, vertical), 0.0)


def point_items_distance(points, items, horizontal: bool = False) -> np.ndarray:
    """Distance (L, N) from points (L, 3) to floor items as vertical prisms (vectorised
    :func:`point_item_distance`); ``horizontal``: to their footprints, whatever the height."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    rows = cores(items)
    rho = np.array([item.radius_m for item in items], dtype=float)
    z = np.array([item.z_range_m for item in items], dtype=float).reshape(-1, 2)
    c, s = np.cos(rows[:, 4]), np.sin(rows[:, 4])
    dx, dy = p[:, :1] - rows[:, 0], p[:, 1:2] - rows[:, 1]
    flat = _rect_point_distance(c * dx + s * dy, -s * dx + c * dy, rows[:, 2], rows[:, 3]) - rho
    if horizontal:
        return flat
    horizontal = flat
    vertical = np.maximum(z[:, 0] - p[:, 2:3], p[:, 2:3] - z[:, 1])
    outside = np.hypot(np.maximum(horizontal, 0.0), np.maximum(vertical, 0.0))
    return outside + np.minimum(np.maximum(horizontal, vertical), 0.0)


def extents_m(items) -> np.ndarray:
    """Per item (N,): the farthest a point of it lies from its centre, horizontally."""
    rows = cores(items)
    return np.hypot(rows[:, 2], rows[:, 3]) + np.array([item.radius_m for item in items], dtype=float)


def point_ball_distance(points, center, radius_m: float) -> np.ndarray:
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    return np.linalg.norm(p - np.asarray(center, dtype=float), axis=1) - radius_m


def segment_points(a, b, spacing_m: float = 0.01) -> np.ndarray:
    """Points (L, 3) along the segment a-b, at most ``spacing_m`` apart, both ends included."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    count = max(int(math.ceil(np.linalg.norm(b - a) / spacing_m)), 1) + 1
    return a + np.linspace(0.0, 1.0, count)[:, None] * (b - a)
