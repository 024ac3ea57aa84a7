"""core/base/resolve.py: where the files a robot file names live."""

from pathlib import Path

import pytest

from mobmanip_planner.core.base.errors import InputError
from mobmanip_planner.core.base.paths import share_dir
from mobmanip_planner.core.base.resolve import resolve_uri, urdf_with_absolute_meshes


def test_package_uri_of_this_package_is_the_share_folder():
    assert (
        resolve_uri("package://mobmanip_planner/urdf/paper_robot.urdf")
        == share_dir() / "urdf" / "paper_robot.urdf"
    )


def test_relative_paths_are_taken_from_the_given_folder(tmp_path):
    assert resolve_uri("../x.urdf", tmp_path / "robots") == tmp_path / "robots" / ".." / "x.urdf"
    assert resolve_uri("file:///abs/x.urdf") == Path("/abs/x.urdf")


def test_unknown_package_is_an_input_error():
    with pytest.raises(InputError, match="no_such_package"):
        resolve_uri("package://no_such_package/x.urdf")


def test_mesh_uris_become_absolute_files():
    text = '<mesh filename="package://mobmanip_planner/meshes/a.stl"/>'
    assert urdf_with_absolute_meshes(text) == f'<mesh filename="file://{share_dir() / "meshes" / "a.stl"}"/>'
