"""The one way of finding ``config/``: the source tree, else the installed share folder."""

from __future__ import annotations

import sys
from pathlib import Path

PACKAGE = "mobmanip_planner"


def share_dir() -> Path:
    """The package's share folder: the source tree (development), else ``share/mobmanip_planner``
    of the Python prefix (pip), else the ament index (colcon install)."""
    source = Path(__file__).resolve().parents[3]
    if (source / "config").is_dir():
        return source
    for prefix in (Path(sys.prefix), Path(sys.base_prefix)):
        candidate = prefix / "share" / PACKAGE
        if (candidate / "config").is_dir():
            return candidate
    try:  # colcon install: ament index
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory(PACKAGE))
    except Exception:  # noqa: BLE001 - not installed with ament: report the source path
        return source


def config_dir() -> Path:
    """``config/`` of the source tree or of the install."""
    return share_dir() / "config"
