"""The route layer's plain data: what a robot is to the route search (:class:`Footprint`), a
request (:class:`RouteRequest`, sent to a worker process as is) and its decision (:class:`Route`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from .route_geometry import ArmObstacle
from .settings import RouteSettings


@dataclass(frozen=True)
class Footprint:
    """What route planning needs to know of a robot (from its ``RobotModel``)."""

    box_x_m: tuple[float, float]  # platform box in its frame, x forward
    box_y_m: tuple[float, float]
    platform_top_m: float  # obstacles whose bottom is above meet only the arm
    reach_m: float  # platform centre -> end-effector, horizontally, at rest
    end_effector_z_m: tuple[float, float] = (-math.inf, math.inf)  # reachable height band
    #: where the arm's column rises from the platform (its frame); None: unknown, and then
    #: obstacles above the platform keep the whole box out from under them (module text)
    column_xy_m: tuple[float, float] | None = None

    @classmethod
    def of(cls, model) -> "Footprint":
        band = model.end_effector_height_range() if hasattr(model, "end_effector_height_range") else None
        (x0, x1), (y0, y1) = model.platform_box_m()
        x_r = getattr(getattr(model, "params", None), "x_r", None)  # the paper robot's column
        return cls(
            (x0, x1),
            (y0, y1),
            float(model.platform_top_m()),
            float(model.nominal_reach_m()),
            tuple(float(v) for v in band) if band is not None else (-math.inf, math.inf),
            (float(x_r), 0.0) if x_r is not None else None,
        )


@dataclass(frozen=True)
class RouteRequest:
    """Everything a route search needs; plain data, so it can be sent to a worker process."""

    platform_pose: tuple[float, float, float]  # (x, y, heading) now
    end_effector: tuple[float, float, float]  # f(q) now
    goal: tuple[float, float, float]
    floor: tuple  # Disc | Rect: obstacle footprints that can touch the platform
    floor_zone_m: tuple[float, ...]  # their safety zones as rounding radii of their cores
    arm: tuple[ArmObstacle, ...]  # obstacles the end-effector path must pass
    footprint: Footprint
    settings: RouteSettings = field(default_factory=RouteSettings)
    allow_direct: bool = True  # False after the direct motion stalled


class RouteKind(StrEnum):
    """What a route search decided: law (26) alone, a route to follow, or no way."""

    DIRECT = "direct"
    ROUTE = "route"
    NONE = "none"


@dataclass(frozen=True)
class Route:
    """The decision of a search: ``direct`` (law (26) alone), ``route`` (follow the waypoints)
    or ``none`` (no way found; ``reason`` says why). ``directions`` (K,): per platform pose +1
    forward, -1 reverse, 0 turning in place."""

    kind: RouteKind
    platform_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (K, 3) poses
    end_effector_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (K, 3)
    margin_m: float = float("nan")
    reason: str = ""
    search_s: float = 0.0
    directions: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    #: per obstacle of the request (its ``floor`` order, one item per obstacle of
    #: :func:`request_for`): the least distance of the route's box (column, for an overhead
    #: item) to its surface, for a law that shrinks its zones along the route (inf: none)
    clearance_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
