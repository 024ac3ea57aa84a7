"""``package://`` URIs of robot files and URDFs: see ``core/base/resolve.py`` (re-exported here)."""

from ..core.base.resolve import example_robot_data_dir, package_dir, resolve_uri, urdf_with_absolute_meshes

__all__ = ["example_robot_data_dir", "package_dir", "resolve_uri", "urdf_with_absolute_meshes"]
