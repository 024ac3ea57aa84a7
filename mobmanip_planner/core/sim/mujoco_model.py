"""A MuJoCo model of a URDF robot on a planar base (``mujoco``: tests, benchmark, ``engine: mujoco``).

The dynamics (8) are checked against an independent engine: this module writes MJCF from the
same URDF the planner reads (for the paper robot, the URDF generated from
``config/paper_robot.yaml``):

* the root link carries three joints, slide x, slide y and hinge z, in that order: the planar
  pose (base_x, base_y, base_theta) of the root in ``world`` (MuJoCo composes a body's joints in
  order, so both slides act along the world axes);
* every link behind a joint named in ``movable`` is a body at that joint's origin, the joint a
  hinge (revolute, continuous) or a slide (prismatic) with the URDF axis; links behind any other
  joint are welded to their parent's body (the planner holds them at 0, as adam does);
* each body's ``inertial`` is the exact composite of its links' URDF inertials; links without one
  are massless. No geometry, no contacts, no armature or damping:
  MuJoCo's M(q) (``mj_fullM``) and bias forces (``qfrc_bias`` = C(q, q_dot) q_dot + G(q))
  are then those of (8) without friction.

The planar base joints are free: the model has no nonholonomic rolling constraint A(q) q_dot = 0
(MuJoCo's equality constraints are holonomic). As the plant (``core/sim/mujoco_plant.py``) MuJoCo
integrates this model with the constraint forces A^T lambda of (8) applied at every RK4 stage.

MuJoCo requires the mass and inertia of every moving body to exceed mjMINVAL (1e-15): a massless
link (the paper robot's column) gets 1e-12 kg and 1e-12 kg m^2, and a slender rod's zero axial
inertia is raised to ``MIN_INERTIA`` (1e-12 kg m^2), far below the tolerance of the comparison.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from ..model.robot_file import floats, rpy_matrix

#: floor for the principal inertias handed to MuJoCo (kg m^2)
MIN_INERTIA = 1e-12


def _quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    w = np.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = np.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2
    y = np.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2
    z = np.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2
    x = np.copysign(x, R[2, 1] - R[1, 2])
    y = np.copysign(y, R[0, 2] - R[2, 0])
    z = np.copysign(z, R[1, 0] - R[0, 1])
    q = np.array([w, x, y, z])
    return q / np.linalg.norm(q)


def _fmt(v) -> str:
    return " ".join(repr(float(x)) for x in np.atleast_1d(v))


@dataclass(frozen=True)
class MujocoRobot:
    """A compiled MuJoCo model and the qpos/qvel addresses of the planner's coordinates."""

    model: object
    data: object
    qpos_index: np.ndarray  # qpos address of each coordinate of q (planner order)
    dof_index: np.ndarray  # qvel address of each coordinate of q

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) in the planner's coordinate order (``mj_fullM``)."""
        import mujoco

        self._set(q, np.zeros_like(q))
        full = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, full)
        return full[np.ix_(self.dof_index, self.dof_index)]

    def bias(self, q: np.ndarray, q_dot: np.ndarray) -> np.ndarray:
        """C(q, q_dot) q_dot + G(q) (``qfrc_bias``), planner order."""
        self._set(q, q_dot)
        return self.data.qfrc_bias[self.dof_index].copy()

    def _set(self, q, q_dot) -> None:
        import mujoco

        self.data.qpos[:] = 0.0
        self.data.qvel[:] = 0.0
        self.data.qpos[self.qpos_index] = q
        self.data.qvel[self.dof_index] = q_dot
        mujoco.mj_forward(self.model, self.data)


def _origin(element: ET.Element | None) -> np.ndarray:
    """4 x 4 transform of a URDF ``origin`` element (identity when absent)."""
    X = np.eye(4)
    if element is not None:
        X[:3, :3] = rpy_matrix(floats(element.get("rpy"), (0, 0, 0)))
        X[:3, 3] = floats(element.get("xyz"), (0, 0, 0))
    return X


def _link_inertia(link: ET.Element, X: np.ndarray) -> tuple[float, np.ndarray, np.ndarray] | None:
    """(mass, centre of mass, inertia about it) of a URDF link, expressed in a frame where the
    link frame sits at ``X``; None without an inertial."""
    element = link.find("inertial")
    if element is None:
        return None
    mass = float(element.find("mass").get("value"))
    Xi = X @ _origin(element.find("origin"))
    i = element.find("inertia")
    get = lambda key: float(i.get(key, 0)) if i is not None else 0.0  # noqa: E731
    I_local = np.array(
        [
            [get("ixx"), get("ixy"), get("ixz")],
            [get("ixy"), get("iyy"), get("iyz")],
            [get("ixz"), get("iyz"), get("izz")],
        ]
    )
    return mass, Xi[:3, 3], Xi[:3, :3] @ I_local @ Xi[:3, :3].T


def _composite(parts) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre and inertia (about the centre) of rigidly joined parts (parallel-axis theorem)."""
    mass = sum(m for m, _, _ in parts)
    if mass <= 0:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    centre = sum(m * c for m, c, _ in parts) / mass
    inertia = np.zeros((3, 3))
    for m, c, I in parts:
        d = c - centre
        inertia += I + m * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, centre, inertia


def mjcf_from_urdf(urdf_text: str, movable: set[str], gravity_m_s2: float = 9.81) -> str:
    """MJCF of a URDF robot whose root sits on a planar base (see the module docstring).

    Links joined by fixed (or welded, not ``movable``) joints form one MuJoCo body, their inertias
    combined exactly (parallel-axis theorem): MuJoCo checks each body's inertia for physical
    consistency, and a URDF may give a tiny link an inconsistent one (TIAGo's antennas)."""
    root = ET.fromstring(urdf_text)
    links = {link.get("name"): link for link in root.findall("link")}
    children: dict[str, list[ET.Element]] = {}
    child_links = set()
    for joint in root.findall("joint"):
        children.setdefault(joint.find("parent").get("link"), []).append(joint)
        child_links.add(joint.find("child").get("link"))
    roots = [name for name in links if name not in child_links]
    if len(roots) != 1:
        raise ValueError(f"URDF must have one root link, found {roots}")

    def gather(link_name: str, X: np.ndarray):
        """Inertias of the rigid group of ``link_name`` (at X in the body frame) and the movable
        joints leaving it, with their frames in the body frame."""
        parts, leaving = [], []
        inertia = _link_inertia(links[link_name], X)
        if inertia is not None:
            parts.append(inertia)
        for joint in children.get(link_name, []):
            Xj = X @ _origin(joint.find("origin"))
            child = joint.find("child").get("link")
            if joint.get("name") in movable:
                leaving.append((joint, Xj))
            else:
                more, more_leaving = gather(child, Xj)
                parts += more
                leaving += more_leaving
        return parts, leaving

    def inertial(parts, indent: str) -> str:
        mass, centre, I = _composite(parts)
        if mass <= 0:  # massless group: MuJoCo rejects a massless moving body
            inertia = _fmt([MIN_INERTIA] * 3)
            return f'{indent}<inertial pos="0 0 0" mass="{MIN_INERTIA!r}" diaginertia="{inertia}"/>\n'
        values, vectors = np.linalg.eigh(I)
        if np.linalg.det(vectors) < 0:
            vectors[:, 0] *= -1
        values = np.maximum(values, MIN_INERTIA)
        return (
            f'{indent}<inertial pos="{_fmt(centre)}" quat="{_fmt(_quat(vectors))}" '
            f'mass="{mass!r}" diaginertia="{_fmt(values)}"/>\n'
        )

    def body(link_name: str, joint: ET.Element | None, X: np.ndarray, indent: str) -> str:
        out = [f'{indent}<body name="{link_name}" pos="{_fmt(X[:3, 3])}" quat="{_fmt(_quat(X[:3, :3]))}">\n']
        if joint is None:
            out.append(f'{indent}  <joint name="base_x" type="slide" axis="1 0 0"/>\n')
            out.append(f'{indent}  <joint name="base_y" type="slide" axis="0 1 0"/>\n')
            out.append(f'{indent}  <joint name="base_theta" type="hinge" axis="0 0 1"/>\n')
        else:
            name, kind = joint.get("name"), joint.get("type")
            axis_el = joint.find("axis")
            axis = floats(axis_el.get("xyz") if axis_el is not None else None, (1, 0, 0))
            mj_type = {"revolute": "hinge", "continuous": "hinge", "prismatic": "slide"}.get(kind)
            if mj_type is None:
                raise ValueError(f"joint {name}: type {kind} cannot be movable")
            out.append(f'{indent}  <joint name="{name}" type="{mj_type}" axis="{_fmt(axis)}"/>\n')
        parts, leaving = gather(link_name, np.eye(4))
        out.append(inertial(parts, indent + "  "))
        for child_joint, Xj in leaving:
            out.append(body(child_joint.find("child").get("link"), child_joint, Xj, indent + "  "))
        out.append(f"{indent}</body>\n")
        return "".join(out)

    return (
        '<mujoco model="planar_base_robot">\n'
        '  <compiler angle="radian" inertiafromgeom="false" boundmass="0" boundinertia="0"/>\n'
        f'  <option gravity="0 0 {-gravity_m_s2!r}" integrator="RK4">\n'
        '    <flag contact="disable"/>\n  </option>\n'
        '  <worldbody>\n' + body(roots[0], None, np.eye(4), "    ") + '  </worldbody>\n</mujoco>\n'
    )


def mujoco_robot(urdf_text: str, joint_names: tuple[str, ...], gravity_m_s2: float = 9.81) -> MujocoRobot:
    """The MuJoCo model of a planar-base URDF robot whose coordinates are ``joint_names``
    (``base_x, base_y, base_theta`` then URDF joints; the others are welded)."""
    import mujoco

    movable = set(joint_names[3:])
    model = mujoco.MjModel.from_xml_string(mjcf_from_urdf(urdf_text, movable, gravity_m_s2))
    data = mujoco.MjData(model)
    qpos = np.array([model.joint(name).qposadr[0] for name in joint_names])
    dofs = np.array([model.joint(name).dofadr[0] for name in joint_names])
    return MujocoRobot(model, data, qpos, dofs)


def consistent_inertias(urdf_text: str) -> tuple[str, list[str]]:
    """The URDF with every link inertia that violates the triangle inequality of principal
    moments (A + B >= C, which MuJoCo enforces) made consistent by raising its smallest moments
    just enough, and the names of the links changed. For comparisons that feed the same
    corrected URDF to both sides (TIAGo's URDF has such links)."""
    root = ET.fromstring(urdf_text)
    changed = []
    for link in root.findall("link"):
        element = link.find("inertial")
        inertia = element.find("inertia") if element is not None else None
        if inertia is None:
            continue
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        ixx, ixy, ixz, iyy, iyz, izz = (float(inertia.get(k, 0)) for k in keys)
        I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        values, vectors = np.linalg.eigh(I)
        a, b, c = values
        if a + b >= c * (1 + 1e-9):
            continue
        deficit = c * (1 + 1e-6) - (a + b)
        values = np.array([a + deficit / 2, b + deficit / 2, c])
        J = vectors @ np.diag(values) @ vectors.T
        for key, value in zip(keys, (J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2])):
            inertia.set(key, repr(float(value)))
        changed.append(link.get("name"))
    return ET.tostring(root, encoding="unicode"), changed
