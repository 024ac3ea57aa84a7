"""Robot descriptions (URDF), ROS-free.

* :func:`paper_robot_urdf` (``paper_urdf.py``): the paper robot's URDF generated from
  ``config/paper_robot.yaml`` (installed as ``urdf/paper_robot.urdf``; regenerate with
  ``python -m mobmanip_planner.description``);
* :func:`resolve_uri` (``resolve.py``): ``package://`` URIs of robot files and URDFs;
* ``mujoco_model.py``: the same URDF as a MuJoCo model (tests and benchmark only).
"""

from __future__ import annotations

__all__ = ["paper_robot_urdf", "write_paper_robot_urdf", "resolve_uri"]


def __getattr__(name: str):
    # lazy: ``python -m mobmanip_planner.description.paper_urdf`` must not import itself twice
    if name in ("paper_robot_urdf", "write_paper_robot_urdf"):
        from . import paper_urdf

        return getattr(paper_urdf, name)
    if name == "resolve_uri":
        from .resolve import resolve_uri

        return resolve_uri
    raise AttributeError(name)
