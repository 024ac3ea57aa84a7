"""Collision spheres fitted to a URDF's collision geometry (for robot files).

``python -m mobmanip_planner.description.spheres ROBOT_FILE`` prints, as YAML for the robot
file's ``collision.spheres``, spheres that cover the collision geometry of every link that a
planned joint moves, and of the platform (the links welded to the root).

The fit, per link: take the collision geometry in the link frame (boxes, cylinders and spheres
analytically, meshes by their vertices; ``trimesh``, which ``yourdfpy`` brings, loads them),
its axis-aligned bounding box in the link frame, and cut that box into near-cubic cells whose
side is the box's smallest extent (at least ``min_cell_m``, at most ``max_cell_m``). Every cell
that holds part of the geometry (a mesh vertex, or any cell of a primitive) gets the sphere
around it: centre at the cell centre, radius half the cell's diagonal. The spheres therefore
cover the geometry (conservatively, by at most the cell's half diagonal). A long link becomes a
row of spheres, the flat platform a grid.

Development tool only: the robot file stores the spheres; the planner never reads meshes.
"""

from __future__ import annotations

import argparse
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..core.model.robot_file import floats, rpy_matrix
from .resolve import resolve_uri


def _geometry_points(collision: ET.Element, base_dir: Path) -> tuple[np.ndarray, bool]:
    """Points spanning one collision element in its link frame; True when they are vertices of a
    mesh (only some cells are occupied) rather than the corners of a primitive's box."""
    origin = collision.find("origin")
    xyz = floats(origin.get("xyz") if origin is not None else None, (0, 0, 0))
    R = rpy_matrix(floats(origin.get("rpy") if origin is not None else None, (0, 0, 0)))
    geometry = collision.find("geometry")
    shape = geometry[0]
    mesh = False
    if shape.tag == "box":
        half = floats(shape.get("size"), (0, 0, 0)) / 2
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    elif shape.tag == "cylinder":
        r, h = float(shape.get("radius")), float(shape.get("length"))
        local = np.array([[sx * r, sy * r, sz * h / 2] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    elif shape.tag == "sphere":
        r = float(shape.get("radius"))
        local = np.array([[sx * r, sy * r, sz * r] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    elif shape.tag == "mesh":
        import trimesh

        path = resolve_uri(shape.get("filename"), base_dir)
        loaded = trimesh.load(str(path), force="mesh")
        local = np.asarray(loaded.vertices) * floats(shape.get("scale"), (1, 1, 1))
        mesh = True
    else:
        raise ValueError(f"collision geometry <{shape.tag}> is not supported")
    return local @ R.T + xyz, mesh


def fit_link_spheres(
    points: np.ndarray, all_cells: bool, min_cell_m: float = 0.06, max_cell_m: float = 0.25
) -> list[tuple[np.ndarray, float]]:
    """Spheres covering ``points`` (see the module docstring)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    extent = np.maximum(hi - lo, 1e-9)
    cell = float(np.clip(extent.min(), min_cell_m, max_cell_m))
    counts = np.maximum(np.ceil(extent / cell - 1e-9).astype(int), 1)
    size = extent / counts
    occupied = set()
    if all_cells:
        occupied = {tuple(c) for c in np.ndindex(*counts)}
    else:
        index = np.minimum(((points - lo) / size).astype(int), counts - 1)
        occupied = {tuple(c) for c in index}
    radius = 0.5 * float(np.linalg.norm(size))
    return [(lo + (np.array(c) + 0.5) * size, radius) for c in sorted(occupied)]


def fit_spheres(model, min_cell_m: float = 0.06, max_cell_m: float = 0.25) -> list[dict]:
    """Spheres for a :class:`UrdfRobot` (its ``collision.spheres`` ignored): the links moved by
    the planned joints and the platform's links, from their URDF collision geometry."""
    root = ET.fromstring(model.dynamics_urdf_text)
    base_dir = model.robot_file.urdf_path.parent
    wanted_links = set(_links_to_cover(model))
    out = []
    for link in root.findall("link"):
        name = link.get("name")
        if name not in wanted_links or not link.findall("collision"):
            continue
        groups = [_geometry_points(c, base_dir) for c in link.findall("collision")]
        points = np.vstack([g[0] for g in groups])
        all_cells = not any(g[1] for g in groups)
        if np.max(points.max(axis=0) - points.min(axis=0)) < 0.02:
            continue  # a marker-sized geometry (antennas, tool flanges): covered by its neighbours
        for centre, radius in fit_link_spheres(points, all_cells, min_cell_m, max_cell_m):
            out.append(
                {"link": name, "center": [round(float(c), 4) for c in centre], "radius": round(radius, 4)}
            )
    return _prune_platform(model, out)


def _prune_platform(model, spheres: list[dict]) -> list[dict]:
    """Drop spheres of the platform (links welded to the root) that lie inside another
    platform sphere (antennas, casters inside the base's spheres)."""
    planned = set(_links_behind_planned_joints(model))
    world = {}
    for i, s in enumerate(spheres):
        if s["link"] not in planned:
            X = model._numeric_pose(s["link"])
            world[i] = X[:3, :3] @ np.array(s["center"]) + X[:3, 3]
    keep = []
    for i, s in enumerate(spheres):
        covered = i in world and any(
            j != i and np.linalg.norm(world[i] - world[j]) + s["radius"] <= spheres[j]["radius"] + 1e-9
            for j in world
        )
        if not covered:
            keep.append(s)
    return keep


def _links_behind_planned_joints(model) -> list[str]:
    children: dict[str, list] = {}
    for j in model.urdf_joints.values():
        children.setdefault(j.parent, []).append(j)
    out = []

    def walk(link):
        out.append(link)
        for j in children.get(link, []):
            walk(j.child)

    for name in model.planned_joints:
        walk(model.urdf_joints[name].child)
    return out


def _links_to_cover(model) -> list[str]:
    """Links of the platform (welded to the root) and links moved by the planned joints; links
    behind non-planned movable joints (head, wheels, casters) are left out."""
    joints = model.urdf_joints
    children: dict[str, list] = {}
    for j in joints.values():
        children.setdefault(j.parent, []).append(j)
    parents = {j.child for j in joints.values()}
    root = next(link for link in {j.parent for j in joints.values()} if link not in parents)
    out = []

    def walk(link: str) -> None:
        out.append(link)
        for j in children.get(link, []):
            if j.kind == "fixed" or j.name in model.planned_joints:
                walk(j.child)

    walk(root)
    return out


def main(argv=None) -> None:
    import yaml

    from ..core.model.urdf_robot import UrdfRobot

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot_file")
    parser.add_argument("--min-cell", type=float, default=0.06)
    parser.add_argument("--max-cell", type=float, default=0.25)
    args = parser.parse_args(argv)
    model = UrdfRobot(args.robot_file)
    spheres = fit_spheres(model, args.min_cell, args.max_cell)
    print(yaml.safe_dump({"spheres": [dict(s) for s in spheres]}, default_flow_style=None, sort_keys=False))


if __name__ == "__main__":
    main()
