"""A recorded run as numpy arrays (:class:`RunData`, :func:`load_run`) and the quantities the
figures need, recomputed from q with the paper robot's law (:class:`Derived`, :func:`derive`).

Only the recorded plant state (``/joint_states``), controls (``/effort_controller/commands``),
goal (``/goal``) and obstacles (``/obstacles``) are read; collision points, manipulability,
error and residual are recomputed from q with the paper robot's law.

Distance to an obstacle (Fig. 3; the paper: "the minimum norm of the difference between the
centre of this obstacle and all points approximating the platform and manipulator links"):
min over the collision points P_l of

* sphere: |P_l - centre|;
* cylinder (vertical axis): the distance from P_l to the axis *segment* between the bottom and
  top faces, i.e. the horizontal distance to the axis when P_l's height is within the
  cylinder, else the 3-D distance to the nearest end of the segment. Below the obstacle radius
  (dashed line) therefore means inside the cylinder's side for points within its height;
* solid of revolution: the same with its axis segment and its largest radius.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..core.io.scenario import ObstacleSpec
from ..visual.markers import apply_marker_array, obstacles_from_markers

JOINT_NAMES = ("base_x", "base_y", "base_theta", "wheel_right", "wheel_left",
               "arm_joint1", "arm_joint2", "arm_joint3")
ACTUATOR_NAMES = ("wheel_right", "wheel_left", "arm_joint1", "arm_joint2", "arm_joint3")
TOPICS = ("/joint_states", "/effort_controller/commands", "/planner/reference", "/goal", "/obstacles")


@dataclass
class RunData:
    """One recorded run as numpy arrays; times in seconds from the first ``/joint_states``."""

    name: str
    path: Path
    t0_s: float                    # absolute time of the first /joint_states message
    t: np.ndarray                  # (N,)
    q: np.ndarray                  # (N, 8), contract order
    q_dot: np.ndarray              # (N, 8)
    t_u: np.ndarray                # (M,)
    u: np.ndarray                  # (M, 5), contract order
    goal_t: np.ndarray             # (K,) times of the /goal messages
    goals: np.ndarray              # (K, 3)
    obstacles: list[ObstacleSpec] = field(default_factory=list)  # the last set on /obstacles
    safety_zone_m: float | None = None
    lost: str = ""                 # what an incomplete recording lost ('' when complete)

    @property
    def goal(self) -> np.ndarray | None:
        """The last goal of the run (None without /goal)."""
        return self.goals[-1] if len(self.goals) else None

    def goal_at(self, t: np.ndarray) -> np.ndarray:
        """(N, 3) goal active at each time (the first goal before it arrived); NaN without goals."""
        t = np.asarray(t, dtype=float)
        if not len(self.goals):
            return np.full((len(t), 3), np.nan)
        idx = np.clip(np.searchsorted(self.goal_t, t, side="right") - 1, 0, len(self.goals) - 1)
        return self.goals[idx]


@dataclass
class Derived:
    """Quantities recomputed from q with the paper robot's law (one row per /joint_states sample)."""

    end_effector: np.ndarray       # (N, 3) f(q)
    manipulability: np.ndarray     # (N,) w^r(q)
    error: np.ndarray              # (N,) |f(q) - P_f|
    residual: np.ndarray           # (N,) |A(q) q_dot|
    distances: np.ndarray          # (N, J) Fig. 3 distance to obstacle j
    radii: np.ndarray              # (J,) obstacle radius (largest radius of a revolution solid)


def _joint_order(names: Sequence[str], wanted: Sequence[str], where: str) -> np.ndarray:
    names = list(names)
    missing = [n for n in wanted if n not in names]
    if missing:
        raise ValueError(f"{where}: missing joint(s) {', '.join(missing)} (has {', '.join(names)})")
    return np.array([names.index(n) for n in wanted])


def load_run(path: str | Path, name: str | None = None) -> RunData:
    """Read a recorded run (MCAP file or rosbag2 directory) into :class:`RunData`."""
    from ..recording.mcap_reading import read_run_report

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such recording")
    data, lost = read_run_report(path, topics=TOPICS)
    js = data.get("/joint_states", [])
    if not js:
        raise ValueError(f"{path}: no /joint_states messages; cannot plot a run without the robot's state")
    order = _joint_order(js[0][1].name, JOINT_NAMES, f"{path}: /joint_states")
    t = np.array([ts for ts, _ in js])
    q = np.array([np.asarray(m.position, dtype=float)[order] for _, m in js])
    q_dot = np.array([np.asarray(m.velocity, dtype=float)[order] if len(m.velocity) else np.zeros(8)
                      for _, m in js])
    t0 = float(t[0])

    cmds = data.get("/effort_controller/commands", [])
    if cmds:
        t_u = np.array([ts for ts, _ in cmds])
        u = np.array([np.asarray(m.data, dtype=float)[:5] for _, m in cmds])
    else:  # fall back to the planned controls on /planner/reference
        ref = [(ts, m) for ts, m in data.get("/planner/reference", []) if len(m.effort)]
        if ref:
            idx = _joint_order(ref[0][1].name, ACTUATOR_NAMES, f"{path}: /planner/reference")
            t_u = np.array([ts for ts, _ in ref])
            u = np.array([np.asarray(m.effort, dtype=float)[idx] for _, m in ref])
        else:
            t_u, u = np.zeros(0), np.zeros((0, 5))

    goals = data.get("/goal", [])
    goal_t = np.array([ts for ts, _ in goals]) - t0
    goal_xyz = np.array([[m.point.x, m.point.y, m.point.z] for _, m in goals]).reshape(-1, 3)

    current: dict = {}
    for _, msg in data.get("/obstacles", []):
        current = apply_marker_array(current, msg)
    obstacles, zone = obstacles_from_markers(current) if current else ([], None)

    return RunData(name=name or path.stem, path=path, t0_s=t0, t=t - t0, q=q, q_dot=q_dot, t_u=t_u - t0,
                   u=u.reshape(-1, 5), goal_t=goal_t, goals=goal_xyz, obstacles=obstacles, safety_zone_m=zone,
                   lost=lost)


def axis_segment(spec: ObstacleSpec) -> tuple[np.ndarray, float, float, float]:
    """(axis point xy, z_low, z_high, radius) of an obstacle; a sphere is a zero-length segment."""
    xy, z_low, z_high, radius = spec.shape.axis_segment()
    return np.asarray(xy), z_low, z_high, radius


def obstacle_distances(points: np.ndarray, obstacles: Sequence[ObstacleSpec]) -> np.ndarray:
    """(..., J): min over the points (axis -2 of ``points`` (..., L, 3)) of the Fig. 3 distance."""
    points = np.asarray(points, dtype=float)
    out = np.empty(points.shape[:-2] + (len(obstacles),))
    for j, spec in enumerate(obstacles):
        xy, z0, z1, _ = axis_segment(spec)
        horizontal = points[..., :2] - xy
        vertical = points[..., 2] - np.clip(points[..., 2], z0, z1)
        d = np.sqrt(np.einsum("...k,...k->...", horizontal, horizontal) + vertical**2)
        out[..., j] = d.min(axis=-1)
    return out


def derive(run: RunData, law: Any = None) -> Derived:
    """Recompute f(q), w^r, the error, |A q_dot| and the obstacle distances of every sample."""
    if law is None:
        from ..core.assemble import paper_robot_law

        law = paper_robot_law()
    n = len(run.t)
    goals = run.goal_at(run.t)
    ee = np.empty((n, 3))
    w = np.empty(n)
    residual = np.empty(n)
    points = np.empty((n, law.n_collision_points, 3))
    zero = np.zeros(3)
    for i in range(n):
        out = law.errors(run.q[i], run.q_dot[i], np.nan_to_num(goals[i]), zero)
        residual[i] = np.linalg.norm(np.ravel(out[2]))
        ee[i] = np.ravel(out[3])
        w[i] = float(np.ravel(out[4])[0])
        points[i] = np.asarray(law.collision_points(run.q[i])[0]).reshape(-1, 3)
    error = np.linalg.norm(ee - goals, axis=1)
    radii = np.array([axis_segment(s)[3] for s in run.obstacles])
    return Derived(end_effector=ee, manipulability=w, error=error, residual=residual,
                   distances=obstacle_distances(points, run.obstacles), radii=radii)

