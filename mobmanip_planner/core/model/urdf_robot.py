r"""A :class:`RobotModel` built from a URDF and a robot file (``config/robots/*.yaml``).

Kinematics and dynamics come from the URDF through ``adam.casadi`` (adam-robotics), evaluated on
CasADi ``SX`` symbols, so that the law's code generation and exact derivatives carry over
unchanged. The robot file says what the URDF cannot (``msg_docs/robots.md`` lists every key):
which joints are the differential-drive wheels, which joints the planner moves, the
end-effector link, control limits that override the URDF's efforts, the posture term and the
collision spheres.

Coordinates: q = (x, y, theta, phi_right, phi_left, s_1 ... s_p), the planar pose of the URDF's
root link in ``world`` (base_x, base_y, base_theta), the wheel angles, then the planned joints in
the robot file's order, under their URDF names. Every other non-fixed joint of the URDF is held:
at its ``held_joints`` value (baked into the URDF the model computes with, ``hold_joints``), else
at 0 (adam treats joints it is not given as fixed); ``held_joint_positions()`` lists them.

The platform is the (2,0) platform of the paper (Sec. 2) in Pfaffian form: with wheel radius r
and half-track a taken from the URDF (the wheel links' collision cylinders and the wheel joints'
positions), and sigma_i = +-1 the sign of the wheel axis along the platform's y axis,

.. math::

    \dot\theta = \frac{r}{2a}(\sigma_R \dot\phi_R - \sigma_L \dot\phi_L), \quad
    \dot x = \frac{r}{2}\cos\theta\,(\sigma_R\dot\phi_R + \sigma_L\dot\phi_L), \quad
    \dot y = \frac{r}{2}\sin\theta\,(\sigma_R\dot\phi_R + \sigma_L\dot\phi_L).

The root link's origin must lie on the vertical through the axle midpoint (checked).

Index (9)-(10): the manipulability w = sqrt(det(J J^T)) of the position Jacobian J of the
end-effector relative to the platform over the planned joints (for the paper robot exactly
w^r = l3 sin q3 (l2 + l3 cos q3) where q3 is in (0, pi)), plus the joint-limit penalties from
the URDF limits (``core/model/index.py``) and the robot file's quadratic posture term.

Dynamics (8): T = nu^T M(q) nu / 2 with adam's CRBA mass matrix in the mixed representation
(nu = (x_dot, y_dot, 0, 0, 0, theta_dot, s_dot): the root's world-frame linear and angular
velocity) and V = m g z_com(q). ``core/sim/dynamics.py`` forms M, C and G from these as for the
hand-written robot.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import casadi as ca
import numpy as np

from ..base.errors import InputError
from .index import JointLimitPenalty
from .robot_file import RobotFile, cylinder_radius, hold_joints, parse_urdf_joints, urdf_for_adam
from .robot_model import CollisionGeometry, RobotModel

__all__ = ["UrdfRobot", "RobotFile", "planar_transform"]


def planar_transform(q: ca.SX) -> ca.SX:
    """X_WR: the root link's pose in ``world`` for the planar pose (q[0], q[1], q[2])."""
    c, s = ca.cos(q[2]), ca.sin(q[2])
    return ca.vertcat(
        ca.horzcat(c, -s, 0, q[0]), ca.horzcat(s, c, 0, q[1]), ca.horzcat(0, 0, 1, 0), ca.horzcat(0, 0, 0, 1)
    )


def _fix_prismatic_motion_subspace(kindyn) -> None:
    """Work around adam-robotics 0.5.0 with CasADi: a prismatic joint's motion subspace is
    built from three (3, 1) zero blocks and comes out (12, 1) instead of (6, 1), which breaks the
    CRBA. Give those joints the 6-vector (axis, 0, 0, 0) and rebuild the algorithms' caches."""
    from adam.core import RBDAlgorithms

    rbd = kindyn.rbdalgos
    math = rbd.math
    patched = False
    for joint in rbd.model.joints.values():
        if joint.type == "prismatic":

            def subspace(joint=joint):
                z = math.zeros(1)
                return math.vertcat(joint.axis[0], joint.axis[1], joint.axis[2], z, z, z)

            joint.motion_subspace = subspace
            patched = True
    if patched:
        representation = rbd.frame_velocity_representation
        kindyn.rbdalgos = RBDAlgorithms(model=rbd.model, math=math)
        kindyn.rbdalgos.set_frame_velocity_representation(representation)


class UrdfRobot(RobotModel):
    """A differential-drive mobile manipulator from a URDF and a robot file."""

    m = 3
    k = 3

    def __init__(self, robot_file: RobotFile | str | Path):
        from adam.casadi import KinDynComputations

        self.robot_file = rf = robot_file if isinstance(robot_file, RobotFile) else RobotFile.load(robot_file)
        try:
            self.urdf_text = rf.urdf_path.read_text()
        except OSError as error:
            raise InputError(
                f"robot file {rf.path}: urdf {rf.urdf_path} cannot be read ({error.strerror})"
            ) from error
        joints = parse_urdf_joints(self.urdf_text)
        moved = (rf.wheel_right, rf.wheel_left, *rf.joints)
        for name in moved:
            if name not in joints or joints[name].kind == "fixed":
                raise InputError(
                    f"robot file {rf.path}: '{name}' is not a movable joint of {rf.urdf_path.name}"
                )
        self.name = rf.name
        self.joint_names = ("base_x", "base_y", "base_theta", *moved)
        self.actuator_names = tuple(moved)
        self.planned_joints = tuple(rf.joints)
        nq = len(self.joint_names)
        self._arm = list(range(5, nq))
        task_idx = [self.joint_names.index(j) for j in rf.task_joints]
        self.free_columns = tuple(i for i in range(3, nq) if i not in task_idx)

        inf = np.inf
        self.q_min = np.array([-inf, -inf, -inf, -inf, -inf] + [joints[j].lower for j in rf.joints])
        self.q_max = np.array([inf, inf, inf, inf, inf] + [joints[j].upper for j in rf.joints])
        u_min, u_max = [], []
        for name in moved:
            lo, hi = rf.control_limits.get(name, (-joints[name].effort, joints[name].effort))
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise InputError(
                    f"robot file {rf.path}: control limits of '{name}' = ({lo}, {hi}): "
                    "give finite limits (control_limits) where the URDF has no effort"
                )
            u_min.append(float(lo))
            u_max.append(float(hi))
        self.u_min, self.u_max = np.array(u_min), np.array(u_max)
        self._signs = np.array([float(rf.actuator_signs.get(name, 1.0)) for name in moved])

        gravity = np.array([0.0, 0.0, -rf.gravity_m_s2, 0.0, 0.0, 0.0])
        for name in rf.held_joints:
            if name in moved:
                raise InputError(f"robot file {rf.path}: held_joints.{name} is also moved by the planner")
        #: the URDF the model computes with: held joints fixed at their values (MuJoCo reads it too)
        self.dynamics_urdf_text = hold_joints(self.urdf_text, rf.held_joints)
        self.urdf_joints = parse_urdf_joints(self.dynamics_urdf_text)
        #: the URDF for ``/robot_description``: every movable joint that is not in q fixed at its
        #: held value, so that the joints of ``/joint_states`` (q's names) place every link and an
        #: independent reader of a recording (URDF + joint states) computes the same f(q)
        self.description_urdf_text = hold_joints(self.urdf_text, self.held_joint_positions())
        self.kindyn = KinDynComputations(urdf_for_adam(self.dynamics_urdf_text), list(moved), gravity=gravity)
        _fix_prismatic_motion_subspace(self.kindyn)
        self._fk_cache: dict[str, ca.Function] = {}
        self._mass_matrix_fn = self.kindyn.mass_matrix_fun()
        self._com_fn = self.kindyn.CoM_position_fun()
        self.total_mass_kg = float(self.kindyn.rbdalgos.model.get_total_mass())
        self._init_platform()

    def held_joint_positions(self) -> dict[str, float]:
        """Every movable joint of the original URDF that is not in q, and the value the model holds
        it at (``held_joints``, else 0); ``description_urdf_text`` has them fixed there."""
        held = {}
        for name, joint in parse_urdf_joints(self.urdf_text).items():
            if joint.kind != "fixed" and name not in self.joint_names:
                held[name] = float(self.robot_file.held_joints.get(name, 0.0))
        return held

    # --- helpers ------------------------------------------------------------------------
    def _fk(self, link: str) -> ca.Function:
        fn = self._fk_cache.get(link)
        if fn is None:
            try:
                fn = self._fk_cache[link] = self.kindyn.forward_kinematics_fun(link)
            except Exception as error:  # noqa: BLE001 - adam raises KeyError/ValueError for unknown links
                raise InputError(
                    f"robot file {self.robot_file.path}: no link '{link}' in the URDF"
                ) from error
        return fn

    def link_pose(self, link: str, q: ca.SX) -> ca.SX:
        """X_WL(q), the 4 x 4 world pose of ``link``."""
        return self._fk(link)(planar_transform(q), q[3:])

    def link_pose_relative(self, link: str, q: ca.SX) -> ca.SX:
        """X_RL(q): the pose of ``link`` in the platform (root) frame."""
        return self._fk(link)(ca.SX.eye(4), q[3:])

    def _numeric_pose(self, link: str, q: np.ndarray | None = None) -> np.ndarray:
        q = np.zeros(self.n) if q is None else q
        return np.array(ca.evalf(self.link_pose(link, ca.SX(q))))

    def _init_platform(self) -> None:
        rf = self.robot_file
        right, left = (
            self._numeric_pose(self.urdf_joints[rf.wheel_right].child),
            self._numeric_pose(self.urdf_joints[rf.wheel_left].child),
        )
        axis = {}
        for side, name, pose in (("right", rf.wheel_right, right), ("left", rf.wheel_left, left)):
            local = self._joint_axis(name)
            axis[side] = pose[:3, :3] @ local
            if abs(abs(axis[side][1]) - 1.0) > 1e-6:
                raise InputError(
                    f"robot file {rf.path}: wheel joint '{name}' must turn about the platform's y axis "
                    f"(its axis is {np.round(axis[side], 6).tolist()})"
                )
        midpoint = 0.5 * (right[:3, 3] + left[:3, 3])
        if np.hypot(midpoint[0], midpoint[1]) > 1e-6 or abs(right[0, 3] - left[0, 3]) > 1e-6:
            raise InputError(
                f"robot file {rf.path}: the root link must lie on the vertical through the axle "
                f"midpoint (midpoint at {np.round(midpoint, 6).tolist()} in the root frame)"
            )
        self.half_track_m = 0.5 * float(np.linalg.norm(right[:2, 3] - left[:2, 3]))
        if right[1, 3] > left[1, 3]:
            raise InputError(
                f"robot file {rf.path}: wheels.right '{rf.wheel_right}' lies left of wheels.left"
            )
        radius = cylinder_radius(self.urdf_text, self.urdf_joints[rf.wheel_right].child)
        self.wheel_radius_m = float(radius if radius is not None else right[2, 3])
        self._wheel_sign = (float(np.sign(axis["right"][1])), float(np.sign(axis["left"][1])))

    def _joint_axis(self, name: str) -> np.ndarray:
        root = ET.fromstring(self.urdf_text)
        for j in root.findall("joint"):
            if j.get("name") == name:
                a = j.find("axis")
                return np.array([float(v) for v in (a.get("xyz") if a is not None else "1 0 0").split()])
        raise KeyError(name)  # pragma: no cover - checked in __init__

    # --- kinematics -------------------------------------------------------------------
    def end_effector(self, q):
        """f(q): the origin of the end-effector link in ``world``."""
        return self.link_pose(self.robot_file.end_effector_link, q)[:3, 3]

    def end_effector_relative(self, q):
        """The end-effector position in the platform frame (a function of the arm joints)."""
        return self.link_pose_relative(self.robot_file.end_effector_link, q)[:3, 3]

    def pfaffian(self, q):
        """A(q) of the (2,0) platform, rows (theta, x, y) as for the paper's robot."""
        r, a = self.wheel_radius_m, self.half_track_m
        sr, sl = self._wheel_sign
        c, s = ca.cos(q[2]), ca.sin(q[2])
        A = ca.SX.zeros(3, self.n)
        A[0, 2], A[0, 3], A[0, 4] = 1, -r / (2 * a) * sr, r / (2 * a) * sl
        A[1, 0], A[1, 3], A[1, 4] = 1, -r / 2 * c * sr, -r / 2 * c * sl
        A[2, 1], A[2, 3], A[2, 4] = 1, -r / 2 * s * sr, -r / 2 * s * sl
        return A

    def null_space(self, q):
        """N(q) (27)-(28) with the paper's N~ (Sec. 3.3), the planned joints' velocities appended."""
        r, a = self.wheel_radius_m, self.half_track_m
        sr, sl = self._wheel_sign
        c, s = ca.cos(q[2]), ca.sin(q[2])
        N = ca.SX.zeros(self.n, self.n - 3)
        # the paper's N~: eta_1, eta_2 are the rim speeds r phi_dot / 2 of the two wheels
        N[0, 0], N[1, 0], N[2, 0], N[3, 0] = c, s, 1 / a, 2 / (r * sr)
        N[0, 1], N[1, 1], N[2, 1], N[4, 1] = c, s, -1 / a, 2 / (r * sl)
        for col, i in enumerate(self._arm, start=2):
            N[i, col] = 1
        return N

    def input_matrix(self):
        """B of (8): actuator i drives coordinate 3 + i, with the robot file's sign."""
        B = np.zeros((self.n, self.n - 3))
        for i, sign in enumerate(self._signs):
            B[3 + i, i] = sign
        return B

    def manipulability(self, q):
        """w = sqrt(det(J J^T)), J = d p_RE / d s: the arm's position Jacobian relative to the
        platform over the robot file's ``manipulability_joints`` (default: all planned joints), the
        holonomic manipulability of the arm. A wrist whose joints barely move the tool point is
        better left out and held by the posture term: its columns are small, and their share of
        det(J J^T) makes the index non-convex in the wrist directions (measured on TIAGo: the
        wrist ran away from its home posture within 1.3 s)."""
        columns = [self.joint_names.index(j) for j in self.robot_file.manipulability_joints]
        J = ca.jacobian(self.end_effector_relative(q), q)[:, columns]
        return ca.sqrt(ca.det(ca.mtimes(J, J.T)))

    def posture_term(self, q):
        """sum_i weight_i / 2 (s_i - nominal_i)^2 over the robot file's ``posture`` entries
        (``{joint: {weight, nominal}}``, or ``{joint: weight}`` with nominal 0), plus the robot
        file's ``joint_limit_penalty: {weight, margin}``: the penalty kappa^I of
        ``core/model/index.py`` once more on every limited planned joint, on top of the index's
        own (weight 5, margin 0.1). That default was chosen for the paper robot, whose start lies
        on a limit; on TIAGo it let the manipulability pull arm_2 0.033 rad past its limit."""
        term = ca.SX(0)
        if self.robot_file.joint_limit_penalty:
            extra = JointLimitPenalty(**{k: float(v) for k, v in self.robot_file.joint_limit_penalty.items()})
            for i in self._arm:
                if np.isfinite(self.q_min[i]):
                    term += extra(q[i] - self.q_min[i])
                if np.isfinite(self.q_max[i]):
                    term += extra(self.q_max[i] - q[i])
        for name, spec in self.robot_file.posture.items():
            i = self.joint_names.index(name)
            weight, nominal = (spec, 0.0) if np.isscalar(spec) else (spec["weight"], spec.get("nominal", 0.0))
            term += 0.5 * float(weight) * (q[i] - float(nominal)) ** 2
        return term

    # --- geometry ----------------------------------------------------------------------
    def collision_geometry(self, q):
        """The centres of the robot file's collision spheres (``collision_radii`` their radii)."""
        points, body = [], []
        poses: dict[str, ca.SX] = {}
        for sphere in self.robot_file.spheres:
            if sphere.link not in poses:
                poses[sphere.link] = self.link_pose(sphere.link, q)
            X = poses[sphere.link]
            points.append((X[:3, :3] @ ca.DM(sphere.center) + X[:3, 3]).T)
            body.append(sphere.link)
        if not points:
            raise InputError(f"robot file {self.robot_file.path}: collision.spheres is empty")
        return CollisionGeometry(points=ca.vertcat(*points), body=tuple(body))

    def collision_radii(self):
        return np.array([s.radius for s in self.robot_file.spheres])

    def _platform_spheres(self) -> list[tuple[np.ndarray, float]]:
        """Collision spheres on links that the planned joints do not move, in the root frame."""
        moving = set()
        children = {j.parent: [] for j in self.urdf_joints.values()}
        for j in self.urdf_joints.values():
            children.setdefault(j.parent, []).append(j)

        def mark(link):
            for j in children.get(link, []):
                moving.add(j.child)
                mark(j.child)

        for name in self.planned_joints:
            moving.add(self.urdf_joints[name].child)
            mark(self.urdf_joints[name].child)
        out = []
        for s in self.robot_file.spheres:
            if s.link not in moving:
                X = self._numeric_pose(s.link)
                out.append((X[:3, :3] @ np.array(s.center) + X[:3, 3], s.radius))
        return out

    def footprint_radius(self):
        if "footprint_radius_m" in self.robot_file.platform:
            return float(self.robot_file.platform["footprint_radius_m"])
        return float(max((np.hypot(c[0], c[1]) + r for c, r in self._platform_spheres()), default=0.0))

    def platform_box_m(self):
        """The platform spheres' bounding box in the platform frame ((x_min, x_max), (y_min, y_max))."""
        if "box_m" in self.robot_file.platform:
            (x0, x1), (y0, y1) = self.robot_file.platform["box_m"]
            return (float(x0), float(x1)), (float(y0), float(y1))
        spheres = self._platform_spheres()
        if not spheres:
            return super().platform_box_m()
        xs = [(c[0] - r, c[0] + r) for c, r in spheres]
        ys = [(c[1] - r, c[1] + r) for c, r in spheres]
        return (float(min(a for a, _ in xs)), float(max(b for _, b in xs))), (
            float(min(a for a, _ in ys)),
            float(max(b for _, b in ys)),
        )

    def home_configuration(self) -> np.ndarray:
        """q of the robot file's ``home`` posture at the world origin, heading +x: a planned joint
        without a ``home`` value sits at 0, or mid-range when 0 lies outside its limits."""
        rf = self.robot_file
        unknown = set(rf.home) - set(self.planned_joints)
        if unknown:
            raise InputError(
                f"robot file {rf.path}: home names joints that are not planned: {sorted(unknown)}"
            )
        q = np.zeros(self.n)
        for i in self._arm:
            name, lo, hi = self.joint_names[i], self.q_min[i], self.q_max[i]
            value = float(rf.home.get(name, 0.0))
            if name not in rf.home and not lo <= value <= hi:
                value = 0.5 * (lo + hi)
            if not lo <= value <= hi:
                raise InputError(
                    f"robot file {rf.path}: home.{name} = {value} lies outside its limits [{lo}, {hi}]"
                )
            q[i] = value
        return q

    def platform_top_m(self):
        if "top_m" in self.robot_file.platform:
            return float(self.robot_file.platform["top_m"])
        return float(max((c[2] + r for c, r in self._platform_spheres()), default=0.0))

    def nominal_reach_m(self):
        """Horizontal distance from the platform centre to the end-effector in the posture term's
        nominal posture (the home posture for joints without one)."""
        if "nominal_reach_m" in self.robot_file.platform:
            return float(self.robot_file.platform["nominal_reach_m"])
        q = self.home_configuration()
        for name, spec in self.robot_file.posture.items():
            if not np.isscalar(spec) and "nominal" in spec:
                q[self.joint_names.index(name)] = float(spec["nominal"])
        p = np.array(ca.evalf(self.end_effector_relative(ca.SX(q)))).ravel()
        return float(np.hypot(p[0], p[1]))

    # --- dynamics (8) ------------------------------------------------------------------
    def base_velocity(self, q_dot: ca.SX) -> ca.SX:
        """adam's mixed-representation base velocity of the planar root:
        (x_dot, y_dot, 0, 0, 0, theta_dot)."""
        return ca.vertcat(q_dot[0], q_dot[1], 0, 0, 0, q_dot[2])

    def mass_matrix_full(self, q: ca.SX) -> ca.SX:
        """adam's (6 + n_s) x (6 + n_s) floating-base mass matrix at the planar pose of q."""
        return self._mass_matrix_fn(planar_transform(q), q[3:])

    def kinetic_energy(self, q, q_dot):
        nu = ca.vertcat(self.base_velocity(q_dot), q_dot[3:])
        return 0.5 * ca.mtimes([nu.T, self.mass_matrix_full(q), nu])

    def potential_energy(self, q):
        return self.robot_file.gravity_m_s2 * self.total_mass_kg * self._com_fn(planar_transform(q), q[3:])[2]
