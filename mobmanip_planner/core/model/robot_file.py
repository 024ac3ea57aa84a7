"""Robot files (``config/robots/*.yaml``) and the URDF edits a URDF robot needs.

:class:`RobotFile` reads and checks a robot file (every key: ``msg_docs/robots.md``);
``parse_urdf_joints`` and ``cylinder_radius`` read what the model needs of a URDF;
``hold_joints`` fixes joints at given values (their motion baked into the joint origins);
``urdf_for_adam`` strips what adam's URDF parser warns about.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from ..base.errors import InputError
from ..base.resolve import resolve_uri


def floats(text: str | None, default: tuple[float, ...]) -> np.ndarray:
    """The numbers of a URDF attribute such as ``xyz="0 0 1"`` (``default`` when absent)."""
    return np.array([float(v) for v in text.split()]) if text else np.array(default, dtype=float)


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw as a rotation matrix, R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


#: keys a robot file may have (anything else is an error)
ROBOT_FILE_KEYS = {
    "name",
    "description",
    "urdf",
    "end_effector_link",
    "wheels",
    "joints",
    "task_joints",
    "control_limits",
    "actuator_signs",
    "gravity_m_s2",
    "posture",
    "home",
    "collision",
    "platform",
    "manipulability_joints",
    "joint_limit_penalty",
    "held_joints",
}


@dataclass(frozen=True)
class CollisionSphere:
    """A collision sphere: centre in a link's frame, radius (m)."""

    link: str
    center: tuple[float, float, float]
    radius: float


@dataclass(frozen=True)
class RobotFile:
    """The contents of a robot file (``config/robots/<name>.yaml``), validated."""

    name: str
    path: Path
    urdf_path: Path
    end_effector_link: str
    wheel_right: str
    wheel_left: str
    joints: tuple[str, ...]
    task_joints: tuple[str, ...]
    control_limits: dict = field(default_factory=dict)
    actuator_signs: dict = field(default_factory=dict)
    gravity_m_s2: float = 9.81
    posture: dict = field(default_factory=dict)
    home: dict = field(default_factory=dict)
    spheres: tuple[CollisionSphere, ...] = ()
    platform: dict = field(default_factory=dict)
    manipulability_joints: tuple[str, ...] = ()
    joint_limit_penalty: dict = field(default_factory=dict)
    held_joints: dict = field(default_factory=dict)

    @classmethod
    def load(cls, path: str | Path) -> "RobotFile":
        path = Path(path)
        try:
            data = yaml.safe_load(path.read_text())
        except OSError as error:
            raise InputError(f"robot file {path}: cannot be read ({error.strerror})") from error
        if not isinstance(data, dict):
            raise InputError(f"robot file {path}: expected a mapping of keys")
        unknown = set(data) - ROBOT_FILE_KEYS
        if unknown:
            raise InputError(
                f"robot file {path}: unknown key(s) {sorted(unknown)}; allowed: {sorted(ROBOT_FILE_KEYS)}"
            )
        for key in ("urdf", "end_effector_link", "wheels", "joints"):
            if key not in data:
                raise InputError(f"robot file {path}: missing key '{key}'")
        wheels = data["wheels"]
        if not isinstance(wheels, dict) or set(wheels) != {"right", "left"}:
            raise InputError(
                f"robot file {path}: 'wheels' must be {{right: <joint>, left: <joint>}}, got {wheels!r}"
            )
        joints = tuple(data["joints"])
        task = tuple(data.get("task_joints", joints[:3]))
        if not set(data.get("manipulability_joints") or ()) <= set(joints):
            raise InputError(
                f"robot file {path}: 'manipulability_joints' must be some of 'joints', "
                f"got {data['manipulability_joints']}"
            )
        if len(task) != 3 or not set(task) <= set(joints):
            raise InputError(f"robot file {path}: 'task_joints' must be 3 of 'joints', got {list(task)}")
        spheres = []
        for i, s in enumerate((data.get("collision") or {}).get("spheres", [])):
            try:
                spheres.append(
                    CollisionSphere(str(s["link"]), tuple(float(c) for c in s["center"]), float(s["radius"]))
                )
            except (KeyError, TypeError, ValueError) as error:
                raise InputError(
                    f"robot file {path}: collision.spheres[{i}] = {s!r}: "
                    "expected {link, center: [x, y, z], radius}"
                ) from error
        return cls(
            name=str(data.get("name", path.stem)),
            path=path,
            urdf_path=resolve_uri(str(data["urdf"]), path.parent),
            end_effector_link=str(data["end_effector_link"]),
            wheel_right=str(wheels["right"]),
            wheel_left=str(wheels["left"]),
            joints=joints,
            task_joints=task,
            control_limits=dict(data.get("control_limits") or {}),
            actuator_signs=dict(data.get("actuator_signs") or {}),
            gravity_m_s2=float(data.get("gravity_m_s2", 9.81)),
            posture=dict(data.get("posture") or {}),
            home=dict(data.get("home") or {}),
            spheres=tuple(spheres),
            platform=dict(data.get("platform") or {}),
            manipulability_joints=tuple(data.get("manipulability_joints") or joints),
            joint_limit_penalty=dict(data.get("joint_limit_penalty") or {}),
            held_joints={str(k): float(v) for k, v in (data.get("held_joints") or {}).items()},
        )


@dataclass(frozen=True)
class UrdfJoint:
    """What the model needs of a URDF joint."""

    name: str
    kind: str
    parent: str
    child: str
    lower: float
    upper: float
    effort: float


def parse_urdf_joints(urdf_text: str) -> dict[str, UrdfJoint]:
    """Joints of a URDF by name (type, parent, child, limits, effort)."""
    root = ET.fromstring(urdf_text)
    joints = {}
    for j in root.findall("joint"):
        limit = j.find("limit")
        kind = j.get("type")
        lower, upper = -np.inf, np.inf
        effort = np.inf
        if limit is not None:
            effort = float(limit.get("effort", "inf"))
            if kind in ("revolute", "prismatic"):
                lower, upper = float(limit.get("lower", "-inf")), float(limit.get("upper", "inf"))
        joints[j.get("name")] = UrdfJoint(
            j.get("name"),
            kind,
            j.find("parent").get("link"),
            j.find("child").get("link"),
            lower,
            upper,
            effort,
        )
    return joints


def cylinder_radius(urdf_text: str, link: str) -> float | None:
    """Radius of the first collision cylinder (or sphere) of ``link``, None if it has none."""
    root = ET.fromstring(urdf_text)
    for element in root.findall("link"):
        if element.get("name") != link:
            continue
        for collision in element.findall("collision"):
            geometry = collision.find("geometry")
            for tag in ("cylinder", "sphere"):
                shape = geometry.find(tag) if geometry is not None else None
                if shape is not None:
                    return float(shape.get("radius"))
    return None


def _rpy(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw of a rotation matrix (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    pitch = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
    if abs(R[2, 0]) < 1 - 1e-12:
        return float(np.arctan2(R[2, 1], R[2, 2])), pitch, float(np.arctan2(R[1, 0], R[0, 0]))
    return float(np.arctan2(-R[1, 2], R[1, 1])), pitch, 0.0


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def hold_joints(urdf_text: str, held: dict[str, float]) -> str:
    """The URDF with each joint of ``held`` made fixed at that value (its motion baked into the
    joint origin), so that adam, which holds the joints it is not given at 0, holds them there."""
    if not held:
        return urdf_text
    root = ET.fromstring(urdf_text)
    found = set()
    for joint in root.findall("joint"):
        name = joint.get("name")
        if name not in held:
            continue
        found.add(name)
        origin = joint.find("origin")
        if origin is None:
            origin = ET.SubElement(joint, "origin")
        xyz = floats(origin.get("xyz"), (0, 0, 0))
        R = rpy_matrix(floats(origin.get("rpy"), (0, 0, 0)))
        axis_el = joint.find("axis")
        axis = floats(axis_el.get("xyz") if axis_el is not None else None, (1, 0, 0))
        value = held[name]
        if joint.get("type") == "prismatic":
            xyz = xyz + R @ (axis / np.linalg.norm(axis) * value)
        elif joint.get("type") in ("revolute", "continuous"):
            R = R @ _axis_rotation(axis, value)
        else:
            raise InputError(f"held_joints: '{name}' is a {joint.get('type')} joint")
        origin.set("xyz", " ".join(repr(float(v)) for v in xyz))
        origin.set("rpy", " ".join(repr(v) for v in _rpy(R)))
        joint.set("type", "fixed")
    missing = set(held) - found
    if missing:
        raise InputError(f"held_joints: no joint(s) {sorted(missing)} in the URDF")
    return ET.tostring(root, encoding="unicode")


def urdf_for_adam(urdf_text: str) -> str:
    """The URDF as adam's parser (urdf_parser_py) takes it without complaint: ``transmission``
    and ``gazebo`` elements and materials inside ``collision`` removed (parsed but unused, each
    printed a warning), and a zero ``origin`` added to inertials without one (adam needs it).
    Kinematics and inertias are untouched."""
    root = ET.fromstring(urdf_text)
    for tag in ("transmission", "gazebo"):
        for element in root.findall(tag):
            root.remove(element)
    for link in root.findall("link"):
        for collision in link.findall("collision"):
            for material in collision.findall("material"):
                collision.remove(material)
        inertial = link.find("inertial")
        if inertial is not None and inertial.find("origin") is None:
            ET.SubElement(inertial, "origin", {"xyz": "0 0 0", "rpy": "0 0 0"})
    return ET.tostring(root, encoding="unicode")
