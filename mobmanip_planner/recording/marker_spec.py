"""A marker of the recordings (RViz/Foxglove ``visualization_msgs/msg/Marker``) in plain Python
values: :class:`MarkerSpec`, the type and action names, and their integer constants."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

MARKER_TYPES: dict[str, int] = {
    "arrow": 0,
    "cube": 1,
    "sphere": 2,
    "cylinder": 3,
    "line_strip": 4,
    "line_list": 5,
    "cube_list": 6,
    "sphere_list": 7,
    "points": 8,
    "text_view_facing": 9,
    "text": 9,
    "mesh_resource": 10,
    "triangle_list": 11,
    "arrow_strip": 12,
    # pseudo types: an action rather than a shape
    "delete": 0,
    "delete_all": 0,
}
_MARKER_ACTIONS: dict[str, int] = {"add": 0, "modify": 0, "delete": 2, "delete_all": 3, "deleteall": 3}


@dataclass
class MarkerSpec:
    """One RViz/Foxglove marker, in plain Python values.

    ``type`` is a name from :data:`MARKER_TYPES` (``'sphere'``, ``'cylinder'``, ``'cube'``,
    ``'line_strip'``, ...) or the integer constant of visualization_msgs/msg/Marker.
    ``type='delete_all'`` (or ``action='delete_all'``) clears the namespace's markers.
    ``position`` is the volume centre and ``scale`` the full extents (diameters, height),
    as RViz draws them; ``frame_id=None`` means the recorder's world frame.
    """

    ns: str
    id: int
    type: str | int
    position: Sequence[float] = (0.0, 0.0, 0.0)
    orientation_xyzw: Sequence[float] = (0.0, 0.0, 0.0, 1.0)
    scale: Sequence[float] = (1.0, 1.0, 1.0)
    color_rgba: Sequence[float] = (1.0, 1.0, 1.0, 1.0)
    points: Sequence[Sequence[float]] = ()
    frame_id: str | None = None
    action: str | int = "add"
    text: str = ""
    lifetime_s: float = 0.0
    frame_locked: bool = False
    colors_rgba: Sequence[Sequence[float]] = ()


def marker_type(m: MarkerSpec) -> tuple[int, int]:
    """(type, action) constants of a marker; ValueError naming the marker for an unknown name."""
    if isinstance(m.type, str):
        key = m.type.lower()
        try:
            mtype = MARKER_TYPES[key]
        except KeyError:
            raise ValueError(
                f"marker {m.ns!r}/{m.id}: unknown type {m.type!r}; expected one of {sorted(MARKER_TYPES)}"
            ) from None
    else:
        key = ""
        mtype = int(m.type)
    if key in ("delete", "delete_all"):
        return mtype, _MARKER_ACTIONS[key]
    if isinstance(m.action, str):
        try:
            action = _MARKER_ACTIONS[m.action.lower()]
        except KeyError:
            raise ValueError(
                f"marker {m.ns!r}/{m.id}: unknown action {m.action!r}; expected one of "
                f"{sorted(_MARKER_ACTIONS)}"
            ) from None
    else:
        action = int(m.action)
    return mtype, action
