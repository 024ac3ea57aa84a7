"""Where the files a robot file names live: plain paths and ``package://`` URIs.

``package://mobmanip_planner/<path>`` is this package's share folder (the source tree in
development); ``package://example-robot-data/<path>`` is the data folder of the
``example-robot-data`` wheel (TIAGo's URDF and meshes), found without importing the package
(its ``__init__`` imports pinocchio, which this project does not need).
"""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

from .errors import InputError
from .paths import share_dir

_PACKAGE_URI = re.compile(r"^package://([^/]+)/(.*)$")


def example_robot_data_dir() -> Path:
    """``share/example-robot-data`` of the installed ``example-robot-data`` wheel."""
    spec = importlib.util.find_spec("example_robot_data")
    candidates = []
    if spec is not None and spec.origin:
        # cmeel layout: <site>/cmeel.prefix/lib/pythonX.Y/site-packages/example_robot_data/__init__.py
        candidates.append(Path(spec.origin).resolve().parents[4] / "share" / "example-robot-data")
    for entry in sys.path:
        candidates.append(Path(entry) / "cmeel.prefix" / "share" / "example-robot-data")
    for candidate in candidates:
        if (candidate / "robots").is_dir():
            return candidate
    raise InputError(
        "package://example-robot-data/...: the example-robot-data package is not installed "
        "(pip install example-robot-data, see requirements.txt)"
    )


def package_dir(package: str) -> Path:
    """Root folder that ``package://<package>/`` stands for."""
    if package == "mobmanip_planner":
        return share_dir()
    if package == "example-robot-data":
        return example_robot_data_dir()
    try:  # a ROS install: the ament index
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory(package))
    except Exception as error:  # noqa: BLE001 - no ament, or not found: say which package
        raise InputError(f"package://{package}/: unknown package (no ament index entry)") from error


def resolve_uri(uri: str, relative_to: Path | None = None) -> Path:
    """A file path for ``uri``: ``package://pkg/path``, ``file://path``, or a path (relative
    paths are taken from ``relative_to``, e.g. the robot file's folder)."""
    match = _PACKAGE_URI.match(uri)
    if match:
        return package_dir(match.group(1)) / match.group(2)
    if uri.startswith("file://"):
        uri = uri[len("file://") :]
    path = Path(uri).expanduser()
    if not path.is_absolute() and relative_to is not None:
        path = Path(relative_to) / path
    return path


def urdf_with_absolute_meshes(urdf_text: str) -> str:
    """The URDF with every ``package://`` mesh URI replaced by an absolute ``file://`` path,
    for libraries that cannot resolve ROS packages (yourdfpy, MuJoCo)."""

    def replace(match: re.Match) -> str:
        return f'filename="file://{resolve_uri(match.group(1))}"'

    return re.sub(r'filename="(package://[^"]+)"', replace, urdf_text)
