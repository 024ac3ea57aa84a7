"""The robots a scenario can name: ``robot: paper`` (default), ``robot: tiago``, or a robot file.

One call for the wiring: :func:`robot_model` turns the scenario's ``robot`` value into a
:class:`RobotModel`, :func:`home_configuration` gives the start q when a scenario omits
``start_q`` (the robot's home posture at the world origin, heading +x).

* ``paper``: the hand-written model of Sec. 4 (``paper_robot.py``); its URDF path
  (``config/robots/paper.yaml``) is equivalent and used by the tests.
* ``tiago`` (or any other name): ``config/robots/<name>.yaml``.
* a path to a robot file (``*.yaml``), relative to the working directory.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from ..base.errors import InputError
from ..base.paths import config_dir
from .robot_model import RobotModel

#: the scenario's default ``robot``
DEFAULT_ROBOT = "paper"


def robots_dir() -> Path:
    """``config/robots/`` of the source tree or of the install."""
    return config_dir() / "robots"


def robot_names() -> tuple[str, ...]:
    """Names accepted besides a path: ``paper`` and every ``config/robots/<name>.yaml``."""
    return tuple(sorted({DEFAULT_ROBOT, *(p.stem for p in robots_dir().glob("*.yaml"))}))


def robot_file_path(name_or_path: str | Path) -> Path | None:
    """The robot file of a name or path; None for the hand-written paper robot."""
    text = str(name_or_path)
    if text == DEFAULT_ROBOT:
        return None
    candidate = Path(text).expanduser()
    if candidate.suffix in (".yaml", ".yml"):
        if not candidate.is_file():
            raise InputError(f"robot: {text!r}: no such robot file")
        return candidate.resolve()
    named = robots_dir() / f"{text}.yaml"
    if not named.is_file():
        raise InputError(
            f"robot: {text!r}: unknown robot; use one of {list(robot_names())} or a path to a robot file"
        )
    return named


@lru_cache(maxsize=None)
def _cached(key: str) -> RobotModel:
    path = robot_file_path(key)
    if path is None:
        from .paper_robot import PaperRobot

        return PaperRobot()
    from .urdf_robot import UrdfRobot

    return UrdfRobot(path)


def robot_model(name_or_path: str | Path = DEFAULT_ROBOT) -> RobotModel:
    """The :class:`RobotModel` of ``paper``, ``tiago``, another ``config/robots/`` name, or a
    robot-file path (one instance per process and name: the law's compiled code is keyed on it)."""
    path = robot_file_path(name_or_path)
    return _cached(DEFAULT_ROBOT if path is None else str(path))


def home_configuration(model: RobotModel) -> np.ndarray:
    """q of the robot's home posture at the world origin, heading +x.

    * a URDF robot: its robot file's ``home`` (``UrdfRobot.home_configuration``);
    * the paper robot: the arm posture of the paper's q0 (q1 = 0, q2 = 0.5, q3 = 0.3);
    * any other model with a ``home_configuration()`` method: that;
    * else every coordinate at 0, or at the middle of its limits when 0 lies outside.
    """
    from .paper_robot import PaperRobot

    if isinstance(model, PaperRobot):
        q = np.zeros(model.n)
        q[5:] = (0.0, 0.5, 0.3)
        return q
    home = getattr(model, "home_configuration", None)
    if callable(home):
        return np.asarray(home(), dtype=float)
    lo, hi = np.asarray(model.q_min, dtype=float), np.asarray(model.q_max, dtype=float)
    q = np.zeros(model.n)
    outside = (q < lo) | (q > hi)
    q[outside] = 0.5 * (lo[outside] + hi[outside])
    return q


def robot_urdf(model: RobotModel) -> str:
    """The URDF text of a model (for ``/robot_description``): the robot file's URDF with every
    joint outside q fixed at its held value (``UrdfRobot.description_urdf_text``: the joints of
    ``/joint_states`` are then all its movable joints), or the generated paper-robot URDF."""
    text = getattr(model, "description_urdf_text", None)
    if text is not None:
        return text
    from .paper_urdf import paper_robot_urdf

    return paper_robot_urdf(getattr(model, "params", None))


def robot_for_joint_names(names) -> RobotModel | None:
    """The robot whose q has exactly these joint names (e.g. a recording's ``/joint_states``),
    among ``paper`` and ``config/robots/``; None when none matches. The paper robot wins over
    its URDF twin (``config/robots/paper.yaml``), which has the same names."""
    names = tuple(names)
    for name in (DEFAULT_ROBOT, *[n for n in robot_names() if n != DEFAULT_ROBOT]):
        try:
            model = robot_model(name)
        except InputError:
            continue  # e.g. TIAGo without example-robot-data installed
        if tuple(model.joint_names) == names:
            return model
    return None


def urdf_root_link(urdf: str | None, default: str = "base_link") -> str:
    """The root link of a URDF (the link no joint has as child): the frame ``/tf`` places in
    ``world`` (``base_link`` for the paper robot, ``base_footprint`` for TIAGo)."""
    if not urdf:
        return default
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(urdf)
    except ET.ParseError:
        return default
    links = [link.get("name") for link in root.findall("link")]
    children = {child.get("link") for child in root.findall("joint/child")}
    roots = [name for name in links if name and name not in children]
    return roots[0] if len(roots) == 1 else default
