"""Visualisation without ROS: obstacle markers and obstacles from markers (:mod:`.markers`), the
robot's markers (:mod:`.robot_markers`); the figures are in :mod:`mobmanip_planner.plot`."""

from .markers import apply_marker_array, obstacle_markers, obstacles_from_markers
from .robot_markers import robot_markers

__all__ = ["apply_marker_array", "obstacle_markers", "obstacles_from_markers", "robot_markers"]
