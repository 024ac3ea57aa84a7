"""A MuJoCo model of a URDF robot on a planar base (tests and benchmark only: ``mujoco``).

The dynamics (8) are checked against an independent engine: this module writes MJCF from the
same URDF the planner reads (for the paper robot, the URDF generated from
``config/paper_robot.yaml``):

* the root link carries three joints, slide x, slide y and hinge z, in that order: the planar
  pose (base_x, base_y, base_theta) of the root in ``world`` (MuJoCo composes a body's joints in
  order, so both slides act along the world axes);
* every other link is a body at its joint's origin; the joints named in ``movable`` become
  hinges (revolute, continuous) or slides (prismatic) with the URDF axis, all others are welded
  (the planner holds them at 0, as adam does);
* each link's URDF inertial becomes the body's ``inertial`` (``fullinertia`` at the inertial
  origin); links without one are massless. No geometry, no contacts, no armature or damping:
  MuJoCo's M(q) (``mj_fullM``) and bias forces (``qfrc_bias`` = C(q, q_dot) q_dot + G(q))
  are then those of (8) without friction.

MuJoCo requires the mass and inertia of every moving body to exceed mjMINVAL (1e-15): a massless
link (the paper robot's column) gets 1e-12 kg and 1e-12 kg m^2, and a slender rod's zero axial
inertia is raised to ``MIN_INERTIA`` (1e-12 kg m^2), far below the tolerance of the comparison.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

#: floor for the principal inertias handed to MuJoCo (kg m^2)
MIN_INERTIA = 1e-12


def _floats(text: str | None, default: tuple[float, ...]) -> np.ndarray:
    return np.array([float(v) for v in text.split()]) if text else np.array(default, dtype=float)


def _rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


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
    qpos_index: np.ndarray   # qpos address of each coordinate of q (planner order)
    dof_index: np.ndarray    # qvel address of each coordinate of q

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


def mjcf_from_urdf(urdf_text: str, movable: set[str], gravity_m_s2: float = 9.81) -> str:
    """MJCF of a URDF robot whose root sits on a planar base (see the module docstring)."""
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

    def inertial(link: ET.Element, indent: str) -> str:
        element = link.find("inertial")
        if element is None:  # massless link: MuJoCo rejects a massless moving body
            return f'{indent}<inertial pos="0 0 0" mass="{MIN_INERTIA!r}" diaginertia="{_fmt([MIN_INERTIA] * 3)}"/>\n'
        mass = float(element.find("mass").get("value"))
        origin = element.find("origin")
        xyz = _floats(origin.get("xyz") if origin is not None else None, (0, 0, 0))
        R = _rpy_matrix(_floats(origin.get("rpy") if origin is not None else None, (0, 0, 0)))
        i = element.find("inertia")
        I_local = np.array([[float(i.get("ixx", 0)), float(i.get("ixy", 0)), float(i.get("ixz", 0))],
                            [float(i.get("ixy", 0)), float(i.get("iyy", 0)), float(i.get("iyz", 0))],
                            [float(i.get("ixz", 0)), float(i.get("iyz", 0)), float(i.get("izz", 0))]])
        I_link = R @ I_local @ R.T
        values, vectors = np.linalg.eigh(I_link)
        if np.linalg.det(vectors) < 0:
            vectors[:, 0] *= -1
        values = np.maximum(values, MIN_INERTIA)
        return (f'{indent}<inertial pos="{_fmt(xyz)}" quat="{_fmt(_quat(vectors))}" '
                f'mass="{max(mass, MIN_INERTIA)!r}" diaginertia="{_fmt(values)}"/>\n')

    def body(link_name: str, joint: ET.Element | None, indent: str) -> str:
        out = []
        if joint is None:
            out.append(f'{indent}<body name="{link_name}">\n')
            out.append(f'{indent}  <joint name="base_x" type="slide" axis="1 0 0"/>\n')
            out.append(f'{indent}  <joint name="base_y" type="slide" axis="0 1 0"/>\n')
            out.append(f'{indent}  <joint name="base_theta" type="hinge" axis="0 0 1"/>\n')
        else:
            origin = joint.find("origin")
            xyz = _floats(origin.get("xyz") if origin is not None else None, (0, 0, 0))
            rpy = _floats(origin.get("rpy") if origin is not None else None, (0, 0, 0))
            out.append(f'{indent}<body name="{link_name}" pos="{_fmt(xyz)}" quat="{_fmt(_quat(_rpy_matrix(rpy)))}">\n')
            name, kind = joint.get("name"), joint.get("type")
            if name in movable:
                axis_el = joint.find("axis")
                axis = _floats(axis_el.get("xyz") if axis_el is not None else None, (1, 0, 0))
                mj_type = {"revolute": "hinge", "continuous": "hinge", "prismatic": "slide"}.get(kind)
                if mj_type is None:
                    raise ValueError(f"joint {name}: type {kind} cannot be movable")
                out.append(f'{indent}  <joint name="{name}" type="{mj_type}" axis="{_fmt(axis)}"/>\n')
        out.append(inertial(links[link_name], indent + "  "))
        for child in children.get(link_name, []):
            out.append(body(child.find("child").get("link"), child, indent + "  "))
        out.append(f"{indent}</body>\n")
        return "".join(out)

    return ('<mujoco model="planar_base_robot">\n'
            '  <compiler angle="radian" inertiafromgeom="false" boundmass="0" boundinertia="0"/>\n'
            f'  <option gravity="0 0 {-gravity_m_s2!r}" integrator="RK4">\n'
            '    <flag contact="disable"/>\n  </option>\n'
            '  <worldbody>\n' + body(roots[0], None, "    ") + '  </worldbody>\n</mujoco>\n')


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
