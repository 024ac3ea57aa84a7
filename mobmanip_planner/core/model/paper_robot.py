"""The robot of the paper's Sec. 4: a (2,0) platform with an RPR arm.

q = (x_c, y_c, theta, phi_1, phi_2, q_1, q_2, q_3): platform pose, right and left wheel
angles, arm yaw, arm height (prismatic) and the angle of the last link below horizontal.
Parameters come from ``config/paper_robot.yaml``; their origin (paper or choice) is noted there.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np
import yaml

from ..base.paths import config_dir
from .robot_model import CollisionGeometry, RobotModel

GRAVITY_M_S2 = 9.81


def default_config_path() -> Path:
    """``config/paper_robot.yaml`` of the source tree, or of the installed share folder."""
    return config_dir() / "paper_robot.yaml"


@dataclass(frozen=True)
class PaperRobotParameters:
    l2: float
    l3: float
    a: float
    r: float
    x_r: float
    y_r: float
    q_arm_min: tuple[float, float, float]
    q_arm_max: tuple[float, float, float]
    u_min: tuple[float, ...]
    u_max: tuple[float, ...]
    platform_kg: float
    link2_kg: float
    link3_kg: float
    platform_yaw_kgm2: float
    wheel_spin_kgm2: float
    body_x_m: tuple[float, float]
    body_y_m: tuple[float, float]
    body_z_m: tuple[float, float]
    point_spacing_m: float
    ring_heights_m: tuple[float, ...]
    arm_yaw_weight: float

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> "PaperRobotParameters":
        data = yaml.safe_load(Path(path or default_config_path()).read_text())
        k, lim, mass, inertia, geo = (
            data[s] for s in ("kinematics", "limits", "masses", "inertias", "geometry")
        )
        return cls(
            **_pick(k, "l2", "l3", "a", "r", "x_r", "y_r"),
            q_arm_min=tuple(lim["q_min"]),
            q_arm_max=tuple(lim["q_max"]),
            **_pick(lim, "u_min", "u_max", as_tuple=True),
            **_pick(mass, "platform_kg", "link2_kg", "link3_kg"),
            **_pick(inertia, "platform_yaw_kgm2", "wheel_spin_kgm2"),
            **_pick(geo, "body_x_m", "body_y_m", "body_z_m", "ring_heights_m", as_tuple=True),
            point_spacing_m=geo["point_spacing_m"],
            arm_yaw_weight=data["posture"]["arm_yaw_weight"],
        )


def _pick(section: dict, *keys: str, as_tuple: bool = False) -> dict:
    """``{key: section[key]}`` of ``keys``; ``as_tuple``: the values as tuples (YAML gives lists)."""
    return {key: tuple(section[key]) if as_tuple else section[key] for key in keys}


def _samples(start: float, stop: float, spacing: float) -> np.ndarray:
    """Points from start to stop inclusive, no further apart than ``spacing``."""
    count = max(int(np.ceil(abs(stop - start) / spacing - 1e-9)), 1) + 1
    return np.linspace(start, stop, count)


class PaperRobot(RobotModel):
    """The mobile manipulator of Pajak & Pajak (2016), Sec. 4."""

    actuator_names = ("wheel_right", "wheel_left", "arm_joint1", "arm_joint2", "arm_joint3")
    joint_names = ("base_x", "base_y", "base_theta", *actuator_names)
    m = 3
    k = 3
    # J^F: the wheel-angle columns. J^R (x, y, theta, q1, q2, q3) is then block triangular
    # with the permutation A[:, x,y,theta] and the arm Jacobian on its diagonal, so it is
    # nonsingular exactly when the arm is (paper, remark after (11)).
    free_columns = (3, 4)

    def __init__(self, params: PaperRobotParameters | None = None):
        self.params = params or PaperRobotParameters.from_yaml()
        p = self.params
        inf = np.inf
        self.q_min = np.array([-inf, -inf, -inf, -inf, -inf, *p.q_arm_min])
        self.q_max = np.array([inf, inf, inf, inf, inf, *p.q_arm_max])
        self.u_min = np.array(p.u_min, dtype=float)
        self.u_max = np.array(p.u_max, dtype=float)

    # --- kinematics -------------------------------------------------------------------
    def _arm_point(self, q: ca.SX, reach: ca.SX, height: ca.SX) -> ca.SX:
        """World point at horizontal ``reach`` along the arm yaw and ``height`` above the floor."""
        p = self.params
        x_c, y_c, theta, q1 = q[0], q[1], q[2], q[5]
        px = p.x_r + reach * ca.cos(q1)
        py = p.y_r + reach * ca.sin(q1)
        return ca.vertcat(
            x_c + ca.cos(theta) * px - ca.sin(theta) * py,
            y_c + ca.sin(theta) * px + ca.cos(theta) * py,
            height,
        )

    def end_effector(self, q):
        """f(q) of Sec. 4."""
        p = self.params
        return self._arm_point(q, p.l2 + p.l3 * ca.cos(q[7]), q[6] - p.l3 * ca.sin(q[7]))

    def pfaffian(self, q):
        """Rolling without slipping of the (2,0) platform, Sec. 4 (rows: theta, x, y)."""
        p = self.params
        c, s = ca.cos(q[2]), ca.sin(q[2])
        ra = p.r / (2 * p.a)
        A = ca.SX.zeros(3, 8)
        A[0, 2], A[0, 3], A[0, 4] = 1, -ra, ra
        A[1, 0], A[1, 3], A[1, 4] = 1, -p.r / 2 * c, -p.r / 2 * c
        A[2, 1], A[2, 3], A[2, 4] = 1, -p.r / 2 * s, -p.r / 2 * s
        return A

    def null_space(self, q):
        """N(q) of (28) with the paper's N~ (Sec. 3.3)."""
        p = self.params
        c, s = ca.cos(q[2]), ca.sin(q[2])
        N = ca.SX.zeros(8, 5)
        N[0, 0], N[1, 0], N[2, 0], N[3, 0] = c, s, 1 / p.a, 2 / p.r
        N[0, 1], N[1, 1], N[2, 1], N[4, 1] = c, s, -1 / p.a, 2 / p.r
        N[5, 2] = N[6, 3] = N[7, 4] = 1
        return N

    def input_matrix(self):
        """B of (8). Column 5 is -1: the paper's limits 0..20 N m count the joint-3 torque
        with the sign opposite to the generalised force along q3 (see msg_docs/controls.md)."""
        B = np.zeros((8, 5))
        B[3, 0] = B[4, 1] = B[5, 2] = B[6, 3] = 1.0
        B[7, 4] = -1.0
        return B

    def manipulability(self, q):
        """w^r = l3 sin q3 (l2 + l3 cos q3), the holonomic manipulability of Sec. 4.

        The paper's w^r is the absolute value; without it the measure is smooth and equal to
        w^r for q3 in (0, pi), where the index keeps the arm."""
        p = self.params
        return p.l3 * ca.sin(q[7]) * (p.l2 + p.l3 * ca.cos(q[7]))

    def manipulability_max(self):
        p = self.params
        # d/dq3 [s3 (l2 + l3 c3)] = 0  <=>  2 l3 c3^2 + l2 c3 - l3 = 0
        c3 = (-p.l2 + np.sqrt(p.l2**2 + 8 * p.l3**2)) / (4 * p.l3)
        return float(p.l3 * np.sqrt(1 - c3**2) * (p.l2 + p.l3 * c3))

    def posture_term(self, q):
        """weight/2 q1^2: the arm in front of the platform. A convex term (unlike 1 - cos q1,
        whose curvature vanishes at |q1| = pi/2) keeps [E^I_q; A] regular for any arm yaw:
        with 1 - cos q1 the matrix became singular at q1 = 2.05 rad in the paper's scene."""
        return 0.5 * self.params.arm_yaw_weight * q[5] ** 2

    # --- geometry ----------------------------------------------------------------------
    def _body_points_platform_frame(self) -> list[tuple[float, float, float]]:
        p = self.params
        (x0, x1), (y0, y1), (_, z_top) = p.body_x_m, p.body_y_m, p.body_z_m
        h = p.point_spacing_m
        xs, ys = _samples(x0, x1, h), _samples(y0, y1, h)
        ring = (
            [(x, y0) for x in xs]
            + [(x1, y) for y in ys[1:]]
            + [(x, y1) for x in xs[-2::-1]]
            + [(x0, y) for y in ys[-2:0:-1]]
        )
        points = [(x, y, z) for z in p.ring_heights_m for (x, y) in ring]
        points += [(x, y, z_top) for x in xs[1:-1] for y in ys[1:-1]]
        return points

    def collision_geometry(self, q):
        p = self.params
        x_c, y_c, theta = q[0], q[1], q[2]
        c, s = ca.cos(theta), ca.sin(theta)
        points, body = [], []
        for bx, by, bz in self._body_points_platform_frame():
            points.append(ca.horzcat(x_c + c * bx - s * by, y_c + s * bx + c * by, bz))
            body.append("platform")
        z_top = p.body_z_m[1]
        h = p.point_spacing_m
        # the column of the prismatic joint, from the platform top to the link-2 height q2
        for t in _samples(0.0, 1.0, h / max(p.q_arm_max[1] - z_top, h))[1:]:
            points.append(self._arm_point(q, 0.0, z_top + t * (q[6] - z_top)).T)
            body.append("column")
        for t in _samples(0.0, 1.0, h / p.l2)[1:]:
            points.append(self._arm_point(q, t * p.l2, q[6]).T)
            body.append("link2")
        for t in _samples(0.0, 1.0, h / p.l3)[1:]:
            points.append(
                self._arm_point(q, p.l2 + t * p.l3 * ca.cos(q[7]), q[6] - t * p.l3 * ca.sin(q[7])).T
            )
            body.append("link3")
        return CollisionGeometry(points=ca.vertcat(*points), body=tuple(body))

    def footprint_radius(self):
        p = self.params
        return float(max(np.hypot(x, y) for x in p.body_x_m for y in p.body_y_m))

    def platform_box_m(self):
        p = self.params
        return (float(p.body_x_m[0]), float(p.body_x_m[1])), (float(p.body_y_m[0]), float(p.body_y_m[1]))

    def platform_top_m(self):
        return float(self.params.body_z_m[1])

    def nominal_reach_m(self):
        p = self.params
        c3 = (-p.l2 + np.sqrt(p.l2**2 + 8 * p.l3**2)) / (4 * p.l3)
        return float(p.x_r + p.l2 + p.l3 * c3)

    # --- dynamics (8) ------------------------------------------------------------------
    def _rod_kinetic_energy(self, mass: float, start: ca.SX, end: ca.SX, q_dot: ca.SX, q: ca.SX) -> ca.SX:
        """T of a uniform slender rod from ``start`` to ``end`` (world points, functions of q).

        With p(s) = start + s (end - start), s in [0, 1]:
        T = m/2 * (|v0|^2 + v0.v1 + |v1|^2 / 3), v0 = d start/dt, v1 = d (end - start)/dt.
        """
        v0 = ca.jtimes(start, q, q_dot)
        v1 = ca.jtimes(end - start, q, q_dot)
        return 0.5 * mass * (ca.dot(v0, v0) + ca.dot(v0, v1) + ca.dot(v1, v1) / 3)

    def kinetic_energy(self, q, q_dot):
        p = self.params
        platform = (
            0.5 * p.platform_kg * (q_dot[0] ** 2 + q_dot[1] ** 2) + 0.5 * p.platform_yaw_kgm2 * q_dot[2] ** 2
        )
        wheels = 0.5 * p.wheel_spin_kgm2 * (q_dot[3] ** 2 + q_dot[4] ** 2)
        joint3 = self._arm_point(q, p.l2, q[6])
        link2 = self._rod_kinetic_energy(p.link2_kg, self._arm_point(q, 0.0, q[6]), joint3, q_dot, q)
        link3 = self._rod_kinetic_energy(p.link3_kg, joint3, self.end_effector(q), q_dot, q)
        return platform + wheels + link2 + link3

    def potential_energy(self, q):
        p = self.params
        z_link3 = q[6] - 0.5 * p.l3 * ca.sin(q[7])
        return GRAVITY_M_S2 * (p.link2_kg * q[6] + p.link3_kg * z_link3)
