"""A recorded run as numpy arrays (:class:`RunData`, :func:`load_run`) and the quantities the
figures need, recomputed from q with the recorded robot's law (:class:`Derived`, :func:`derive`).

Only the recorded plant state (``/joint_states``), controls (``/effort_controller/commands``),
goal (``/goal``) and obstacles (``/obstacles``) are read. The robot is the one whose q has the
joint names of ``/joint_states`` (:func:`robot_of_joint_names`: ``paper``, ``tiago`` or another
robot of ``config/robots/``); q is read by name in its ``joint_names`` order, the controls in its
``actuator_names`` order, and collision points, manipulability, error and residual are
recomputed from q with its law (:func:`law_of_model`).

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
from typing import Any, Iterator, Sequence

import numpy as np

from ..core.base.errors import InputError
from ..core.io.scenario import ObstacleSpec
from ..core.model.robot_model import RobotModel
from ..visual.markers import apply_marker_array, obstacles_from_markers

TOPICS = ("/joint_states", "/effort_controller/commands", "/planner/reference", "/goal", "/obstacles")


@dataclass
class RunData:
    """One recorded run as numpy arrays; times in seconds from the first ``/joint_states``."""

    name: str
    path: Path
    t0_s: float  # absolute time of the first /joint_states message
    t: np.ndarray  # (N,)
    q: np.ndarray  # (N, n), the order of model.joint_names
    q_dot: np.ndarray  # (N, n)
    t_u: np.ndarray  # (M,)
    u: np.ndarray  # (M, n - k), the order of model.actuator_names
    goal_t: np.ndarray  # (K,) times of the /goal messages
    goals: np.ndarray  # (K, 3)
    obstacles: list[ObstacleSpec] = field(default_factory=list)  # the last set on /obstacles
    safety_zone_m: float | None = None
    lost: str = ""  # what an incomplete recording lost ('' when complete)
    model: RobotModel | None = None  # the recorded robot (None: the paper robot)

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
    """Quantities recomputed from q with the robot's law (one row per /joint_states sample)."""

    end_effector: np.ndarray  # (N, 3) f(q)
    manipulability: np.ndarray  # (N,) w^r(q)
    error: np.ndarray  # (N,) |f(q) - P_f|
    residual: np.ndarray  # (N,) |A(q) q_dot|
    distances: np.ndarray  # (N, J) Fig. 3 distance to obstacle j
    radii: np.ndarray  # (J,) obstacle radius (largest radius of a revolution solid)


def _joint_order(names: Sequence[str], wanted: Sequence[str], where: str) -> np.ndarray:
    names = list(names)
    missing = [n for n in wanted if n not in names]
    if missing:
        raise ValueError(f"{where}: missing joint(s) {', '.join(missing)} (has {', '.join(names)})")
    return np.array([names.index(n) for n in wanted])


def _candidate_robots() -> Iterator[RobotModel]:
    """The robots a recording may hold, in the order of ``robots.robot_for_joint_names``: the
    paper robot first, then ``config/robots/`` (a robot whose dependencies are missing is left
    out); each built only when asked for."""
    from ..core.model.robots import DEFAULT_ROBOT, robot_model, robot_names

    for name in (DEFAULT_ROBOT, *[n for n in robot_names() if n != DEFAULT_ROBOT]):
        try:
            yield robot_model(name)
        except InputError:
            continue


def robot_of_joint_names(names: Sequence[str], where: str = "/joint_states") -> RobotModel:
    """The robot of a recording's ``/joint_states`` names: the robot whose q has exactly these
    names (``robots.robot_for_joint_names``), else the first whose q names are all among them
    (another order, or extra joints such as a head); ValueError naming the joints that the
    closest robot misses when none has them all."""
    from ..core.model.robots import robot_for_joint_names

    names = [str(n) for n in names]
    exact = robot_for_joint_names(names)
    if exact is not None:
        return exact
    best: tuple[int, RobotModel, list[str]] | None = None
    for model in _candidate_robots():
        missing = [n for n in model.joint_names if n not in names]
        if not missing:
            return model
        if best is None or len(missing) < best[0]:
            best = (len(missing), model, missing)
    if best is None:
        raise ValueError(f"{where}: no robot model can be built to read it")
    _, model, missing = best
    raise ValueError(
        f"{where}: missing joint(s) {', '.join(missing)} of robot {robot_label(model)} "
        f"(has {', '.join(names)}); no known robot has all its joints"
    )


def robot_label(model: RobotModel) -> str:
    """A robot's name for messages and titles (``paper`` for the hand-written paper robot)."""
    return str(getattr(model, "name", None) or "paper")


def law_of_model(model: RobotModel | None):
    """The compiled law of a robot model: the paper robot's (None: that one), or
    ``assemble.law_of`` of the ``config/robots/`` name this model instance belongs to (both
    built once per process), else a law of its own (built once per model)."""
    from ..core.assemble import law_of
    from ..core.model.paper_robot import PaperRobot
    from ..core.model.robots import robot_model, robot_names

    if model is None or (isinstance(model, PaperRobot) and model.params == law_of("paper").model.params):
        return law_of("paper")
    for name in robot_names():
        try:
            if robot_model(name) is model:
                return law_of(name)
        except InputError:
            continue
    return _own_law(model)


_OWN_LAWS: dict[int, Any] = {}


def _own_law(model: RobotModel):
    if id(model) not in _OWN_LAWS:
        from ..core.law.planning_law import PlanningLaw

        _OWN_LAWS[id(model)] = (model, PlanningLaw(model))  # the model kept alive with its id
    return _OWN_LAWS[id(model)][1]


def load_run(path: str | Path, name: str | None = None, model: RobotModel | None = None) -> RunData:
    """Read a recorded run (MCAP file or rosbag2 directory) into :class:`RunData`.

    ``model``: the robot (default: found from the ``/joint_states`` names, :func:`robot_of_joint_names`).
    """
    from ..recording.mcap_reading import read_run_report

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such recording")
    data, lost = read_run_report(path, topics=TOPICS)
    js = data.get("/joint_states", [])
    if not js:
        raise ValueError(f"{path}: no /joint_states messages; cannot plot a run without the robot's state")
    if model is None:
        model = robot_of_joint_names(js[0][1].name, f"{path}: /joint_states")
    n, n_u = len(model.joint_names), len(model.actuator_names)
    order = _joint_order(js[0][1].name, model.joint_names, f"{path}: /joint_states")
    t = np.array([ts for ts, _ in js])
    q = np.array([np.asarray(m.position, dtype=float)[order] for _, m in js])
    q_dot = np.array(
        [np.asarray(m.velocity, dtype=float)[order] if len(m.velocity) else np.zeros(n) for _, m in js]
    )
    t0 = float(t[0])

    cmds = data.get("/effort_controller/commands", [])
    if cmds:
        t_u = np.array([ts for ts, _ in cmds])
        u = np.array([_controls(m.data, n_u, f"{path}: /effort_controller/commands") for _, m in cmds])
    else:  # fall back to the planned controls on /planner/reference
        ref = [(ts, m) for ts, m in data.get("/planner/reference", []) if len(m.effort)]
        if ref:
            idx = _joint_order(ref[0][1].name, model.actuator_names, f"{path}: /planner/reference")
            t_u = np.array([ts for ts, _ in ref])
            u = np.array([np.asarray(m.effort, dtype=float)[idx] for _, m in ref])
        else:
            t_u, u = np.zeros(0), np.zeros((0, n_u))

    goals = data.get("/goal", [])
    goal_t = np.array([ts for ts, _ in goals]) - t0

    current: dict = {}
    for _, msg in data.get("/obstacles", []):
        current = apply_marker_array(current, msg)
    obstacles, zone = obstacles_from_markers(current) if current else ([], None)

    return RunData(
        name=name or path.stem,
        path=path,
        t0_s=t0,
        t=t - t0,
        q=q,
        q_dot=q_dot,
        t_u=t_u - t0,
        u=u.reshape(-1, n_u),
        goal_t=goal_t,
        goals=np.array([[m.point.x, m.point.y, m.point.z] for _, m in goals]).reshape(-1, 3),
        obstacles=obstacles,
        safety_zone_m=zone,
        lost=lost,
        model=model,
    )


def _controls(data: Sequence[float], n_u: int, where: str) -> np.ndarray:
    values = np.asarray(data, dtype=float)
    if len(values) < n_u:
        raise ValueError(f"{where}: a command has {len(values)} values, the robot has {n_u} actuators")
    return values[:n_u]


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
    """Recompute f(q), w^r, the error, |A q_dot| and the obstacle distances of every sample
    (``law``: default the law of the run's robot, :func:`law_of_model`)."""
    if law is None:
        law = law_of_model(run.model)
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
    return Derived(
        end_effector=ee,
        manipulability=w,
        error=error,
        residual=residual,
        distances=obstacle_distances(points, run.obstacles),
        radii=radii,
    )
