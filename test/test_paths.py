"""core/base/paths.py: ``config/`` of the source tree, else of a pip install, else of the ament index."""

import sys
import types
from pathlib import Path

import pytest

from mobmanip_planner.core.base import paths

ROOT = Path(__file__).resolve().parents[1]


def test_config_dir_of_the_source_tree_holds_the_shipped_files():
    assert paths.share_dir() == ROOT
    assert paths.config_dir() == ROOT / "config"
    for name in ("paper_scenario.yaml", "paper_robot.yaml", "free_space_scenario.yaml"):
        assert (paths.config_dir() / name).is_file(), name


def test_the_default_scenario_is_the_paper_scenario_of_config_dir():
    from mobmanip_planner.core.io.scenario import default_scenario_path, load_scenario

    assert default_scenario_path() == paths.config_dir() / "paper_scenario.yaml"
    assert load_scenario().goal == (3.5, 2.0, 1.0)  # P_f of the paper, Sec. 4


@pytest.fixture
def outside_the_source_tree(tmp_path, monkeypatch):
    """paths.py as if installed in site-packages (no config/ three folders up) and no ament index."""
    site = tmp_path / "lib" / "site-packages" / "mobmanip_planner" / "core" / "base" / "paths.py"
    monkeypatch.setattr(paths, "__file__", str(site))
    monkeypatch.setattr(
        paths, "sys", types.SimpleNamespace(prefix=str(tmp_path / "venv"), base_prefix=str(tmp_path / "base"))
    )
    monkeypatch.setitem(sys.modules, "ament_index_python", None)  # import fails
    monkeypatch.setitem(sys.modules, "ament_index_python.packages", None)
    return tmp_path, site.parents[3]


def test_a_pip_install_finds_share_of_the_prefix(outside_the_source_tree):
    tmp_path, _ = outside_the_source_tree
    share = tmp_path / "venv" / "share" / "mobmanip_planner"
    (share / "config").mkdir(parents=True)
    assert paths.config_dir() == share / "config"
    # the base prefix is the second choice
    (share / "config").rmdir()
    base = tmp_path / "base" / "share" / "mobmanip_planner"
    (base / "config").mkdir(parents=True)
    assert paths.config_dir() == base / "config"


def test_a_colcon_install_asks_the_ament_index(outside_the_source_tree, monkeypatch):
    tmp_path, _ = outside_the_source_tree
    asked = []
    module = types.ModuleType("ament_index_python.packages")
    module.get_package_share_directory = lambda name: asked.append(name) or str(tmp_path / "install" / name)
    monkeypatch.setitem(sys.modules, "ament_index_python", types.ModuleType("ament_index_python"))
    monkeypatch.setitem(sys.modules, "ament_index_python.packages", module)
    assert paths.config_dir() == tmp_path / "install" / "mobmanip_planner" / "config"
    assert asked == ["mobmanip_planner"]


def test_without_any_install_the_source_path_is_reported(outside_the_source_tree):
    _, source = outside_the_source_tree
    assert paths.share_dir() == source
