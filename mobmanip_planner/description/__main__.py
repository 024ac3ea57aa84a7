"""``python -m mobmanip_planner.description``: regenerate ``urdf/paper_robot.urdf``."""

from .paper_urdf import write_paper_robot_urdf

print(write_paper_robot_urdf())
