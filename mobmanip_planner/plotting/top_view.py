"""The top view of the paper's figures (Figs. 3, 6a): the platform's path with its box outlined
every few seconds, obstacles and their safety zones, the end-effector path and the goal."""

from __future__ import annotations

import numpy as np

from ..core.io.scenario import ObstacleSpec
from .run_data import axis_segment
from .style import _colors, _label, _new_figure


def _outline_every(t_end: float, every_s: float | None) -> float:
    if every_s is not None:
        return float(every_s)
    raw = max(t_end / 8.0, 0.5)
    nice = np.array([0.5, 1.0, 2.0, 2.5, 5.0, 10.0, 20.0, 30.0, 60.0])
    return float(nice[np.argmin(np.abs(nice - raw))])


def arm_mount(model):
    """A function q -> (x, y) of the arm's mount in the platform frame, or None when the model
    does not tell: the paper robot's (x_r, y_r); for a URDF robot the origin of the link its
    first planned revolute joint moves (TIAGo: the shoulder, arm_1_link)."""
    params = getattr(model, "params", None)
    if params is not None and hasattr(params, "x_r"):
        return lambda q: np.array([params.x_r, params.y_r], dtype=float)
    joints = getattr(model, "urdf_joints", None) or {}
    for name in getattr(model, "planned_joints", ()):
        joint = joints.get(name)
        if joint is not None and joint.kind in ("revolute", "continuous"):
            import casadi as ca

            q = ca.SX.sym("q", model.n)
            pose = ca.Function("arm_mount", [q], [model.link_pose_relative(joint.child, q)])
            return lambda q_num: np.array(pose(q_num)).reshape(4, 4)[:2, 3]
    return None


def _top_view_figure(runs, derived, model, outline_every_s):
    from matplotlib.patches import Circle

    fig, (ax,) = _new_figure()
    colors = _colors()
    multi = len(runs) > 1
    (x0, x1), (y0, y1) = model.platform_box_m()
    mount = arm_mount(model)
    body = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
    # obstacles and zones: the union of the runs' sets (usually the same scenario)
    drawn: list[tuple[ObstacleSpec, float | None]] = []
    for run in runs:
        for spec in run.obstacles:
            if (spec, run.safety_zone_m) not in drawn:
                drawn.append((spec, run.safety_zone_m))
    for i, (spec, zone) in enumerate(drawn):
        xy, _, _, radius = axis_segment(spec)
        ax.add_patch(
            Circle(
                tuple(xy),
                radius,
                facecolor="0.55",
                edgecolor="0.25",
                alpha=0.6,
                gid=f"obstacle/{i}",
                label="obstacle" if i == 0 else None,
            )
        )
        if zone is not None:
            ax.add_patch(
                Circle(
                    tuple(xy),
                    zone,
                    fill=False,
                    edgecolor="0.35",
                    ls="--",
                    lw=1.0,
                    gid=f"zone/{i}",
                    label="safety zone" if i == 0 else None,
                )
            )
    for r, (run, d) in enumerate(zip(runs, derived)):
        c_path, c_ee = (colors[r % 10], colors[r % 10]) if multi else (colors[0], colors[3])
        ax.plot(
            run.q[:, 0],
            run.q[:, 1],
            color=c_path,
            lw=1.6,
            label=_label(run, "platform $(x_c, y_c)$", multi),
            gid=f"{run.name}/platform_path",
        )
        ax.plot(
            d.end_effector[:, 0],
            d.end_effector[:, 1],
            color=c_ee,
            ls="--",
            lw=1.4,
            label=_label(run, "end-effector $f_{x,y}(q)$", multi),
            gid=f"{run.name}/ee_path",
        )
        every = _outline_every(float(run.t[-1]) if len(run.t) else 0.0, outline_every_s)
        times = np.arange(0.0, float(run.t[-1]) + 1e-9, every) if len(run.t) else np.zeros(0)
        times = np.append(times, run.t[-1]) if len(run.t) and run.t[-1] - times[-1] > 0.25 * every else times
        for n_out, ts in enumerate(times):
            i = min(int(np.searchsorted(run.t, ts)), len(run.t) - 1)
            x, y, th = run.q[i, :3]
            c, s = np.cos(th), np.sin(th)
            corners = body @ np.array([[c, s], [-s, c]]) + [x, y]
            ax.plot(
                corners[:, 0],
                corners[:, 1],
                color=c_path,
                lw=0.9,
                alpha=0.8,
                gid=f"{run.name}/outline",
                label=_label(run, f"platform every {every:g} s", multi) if n_out == 0 else None,
            )
            if mount is None:
                continue
            x_r, y_r = mount(run.q[i])
            base = np.array([x + c * x_r - s * y_r, y + s * x_r + c * y_r])
            ee = d.end_effector[i, :2]
            ax.plot(
                [base[0], ee[0]],
                [base[1], ee[1]],
                color=c_ee,
                lw=1.8,
                alpha=0.8,
                solid_capstyle="round",
                gid=f"{run.name}/arm",
            )
    goals = {tuple(np.round(run.goal, 9)) for run in runs if run.goal is not None}
    for k, g in enumerate(sorted(goals)):
        ax.plot(
            [g[0]],
            [g[1]],
            marker="*",
            ms=14,
            ls="none",
            color="tab:green",
            markeredgecolor="k",
            label="goal $P_f$" if k == 0 else None,
            gid="goal",
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Robot motion, top view (paper Fig. 7)")
    ax.legend(fontsize=7, loc="best")
    return fig
