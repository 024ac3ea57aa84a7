"""Visualisation without ROS: RViz/Foxglove markers (:mod:`.markers`); the figures are in
:mod:`mobmanip_planner.plot`."""

from .markers import (
    apply_marker_array,
    obstacle_markers,
    obstacles_from_markers,
    robot_markers,
)

__all__ = ["apply_marker_array", "obstacle_markers", "obstacles_from_markers", "robot_markers"]
