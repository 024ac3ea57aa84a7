"""The paper's figures (Sec. 4, Figs. 3-10) drawn from recorded runs, one labelled series per run:
:func:`make_figures` draws those of :data:`FIGURE_NAMES` whose data some run holds
(:func:`figure_gaps` says which cannot be drawn and why).

Any robot: the figures take the recorded robot's model (``RunData.model``). The wheels figure
shows its first two actuators, the arm figure the others (one axes per unit: torques in N m of
revolute joints, forces in N of prismatic ones, from the robot's URDF), each labelled with
``model.actuator_names[i]`` and drawn with its own limits ``u_min[i]``, ``u_max[i]``; the top view
draws the platform box ``model.platform_box_m()``; the manipulability figure draws the line of
``model.manipulability_max()`` when the model knows it.

Matplotlib is imported inside the functions and draws on the Agg canvas directly (no pyplot,
no global backend change).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from .run_data import RunData, derive, law_of_model, load_run, robot_label
from .style import DPI, FIGSIZE, FIGSIZE_TALL, _colors, _label, _new_figure, _run_style
from .top_view import _top_view_figure

FIGURE_NAMES = ("distances", "controls_wheels", "controls_arm", "manipulability", "top_view", "errors")


def _distances_figure(runs, derived):
    fig, (ax,) = _new_figure()
    colors = _colors()
    multi = len(runs) > 1
    radii, zones = set(), set()
    for r, (run, d) in enumerate(zip(runs, derived)):
        for j, spec in enumerate(run.obstacles):
            ax.plot(
                run.t,
                d.distances[:, j],
                color=colors[j % 10],
                ls=_run_style(r),
                lw=1.4,
                label=_label(run, f"obstacle {j} ({spec.type})", multi),
                gid=f"{run.name}/distance/{j}",
            )
            radii.add(round(float(d.radii[j]), 9))
        if run.safety_zone_m is not None and run.obstacles:
            zones.add(round(float(run.safety_zone_m), 9))
    for value in sorted(radii):
        ax.axhline(
            value, color="0.4", ls="--", lw=1.2, label=f"obstacle radius {value:g} m", gid="obstacle_radius"
        )
    for value in sorted(zones):
        ax.axhline(value, color="0.4", ls=":", lw=1.5, label=f"safety zone {value:g} m", gid="safety_zone")
    if not any(run.obstacles for run in runs):
        ax.text(0.5, 0.5, "no obstacles recorded on /obstacles", transform=ax.transAxes, ha="center")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("distance to obstacle centre / axis [m]")
    ax.set_title("Distances between the robot and the obstacles (paper Fig. 3)")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, ncol=2, loc="best")
    return fig


def _limit_lines(ax, low, high, color, ls, label, gid):
    ax.axhline(high, color=color, ls=ls, lw=1.2, label=label, gid=gid)
    ax.axhline(low, color=color, ls=ls, lw=1.2, gid=gid)


#: unit of a control by the URDF type of its joint (None: the model does not tell)
_UNITS = {"prismatic": "N", "revolute": "N m", "continuous": "N m"}
_UNKNOWN_UNIT = "N or N m"
#: y label of a controls axes by unit, in the order of the axes (torques on top, as the paper)
_AXES_LABELS = {
    "N m": "joint torque [N m]",
    "N": "prismatic force [N]",
    _UNKNOWN_UNIT: "joint torque or force [N or N m]",
}
_LIMIT_STYLES = (
    ("tab:red", "--"),
    ("tab:purple", ":"),
    ("tab:brown", "-."),
    ("tab:olive", "--"),
    ("tab:cyan", ":"),
    ("tab:pink", "-."),
)
_SERIES_STYLES = ("-", "-.", "--", ":")


def control_units(model) -> tuple[str, ...]:
    """The unit of each control of ``model.actuator_names``: N m for a revolute or continuous
    joint, N for a prismatic one, from the robot's URDF (a URDF robot's own; the paper robot's
    generated one); "N or N m" where the model does not tell."""
    from ..core.model.paper_robot import PaperRobot
    from ..core.model.robot_file import parse_urdf_joints
    from ..core.model.robots import robot_urdf

    joints = getattr(model, "urdf_joints", None)
    if joints is None and isinstance(model, PaperRobot):
        joints = parse_urdf_joints(robot_urdf(model))
    joints = joints or {}
    return tuple(
        _UNITS.get(getattr(joints.get(name), "kind", None), _UNKNOWN_UNIT) for name in model.actuator_names
    )


def _u(k: int) -> str:
    """The paper's symbol of control k (0-based): $u_1$ ... $u_9$, $u_{10}$ ..."""
    return f"$u_{k + 1}$" if k < 9 else f"$u_{{{k + 1}}}$"


def _control_label(run, k: int, name: str, multi: bool) -> str:
    return _label(run, f"{_u(k)} ({name})", multi)


def _plot_control(ax, run, k: int, name: str, multi: bool, color, ls: str) -> None:
    """u_k of a run over time, labelled and tagged ``<run>/u/<k>``."""
    label = _control_label(run, k, name, multi)
    ax.plot(run.t_u, run.u[:, k], color=color, ls=ls, lw=1.3, label=label, gid=f"{run.name}/u/{k}")


def _controls_wheels_figure(runs, model):
    fig, (ax,) = _new_figure()
    colors = _colors()
    multi = len(runs) > 1
    u_min, u_max, names, units = model.u_min, model.u_max, model.actuator_names, control_units(model)
    for r, run in enumerate(runs):
        for k in (0, 1):
            color, ls = (colors[r % 10], ("-", "--")[k]) if multi else (colors[k], "-")
            _plot_control(ax, run, k, names[k], multi, color, ls)
    if np.allclose([u_min[0], u_max[0]], [u_min[1], u_max[1]]):
        ax.axhspan(u_min[0], u_max[0], color="tab:green", alpha=0.06, lw=0)
        _limit_lines(
            ax,
            u_min[0],
            u_max[0],
            "tab:red",
            "--",
            f"limits {u_min[0]:g} .. {u_max[0]:g} {units[0]}",
            "limit/0",
        )
    else:
        for k in (0, 1):
            _limit_lines(
                ax,
                u_min[k],
                u_max[k],
                ("tab:red", "tab:purple")[k],
                ("--", ":")[k],
                f"{_u(k)} limits {u_min[k]:g} .. {u_max[k]:g} {units[k]}",
                f"limit/{k}",
            )
    unit = units[0] if units[0] == units[1] else _UNKNOWN_UNIT
    ax.set_ylabel("wheel torque [N m]" if unit == "N m" else f"wheel control [{unit}]")
    ax.set_xlabel("time t [s]")
    ax.set_title("Controls of the platform wheels (paper Figs. 4a, 5a)")
    ax.legend(fontsize=8, loc="best")
    return fig


def _arm_groups(model) -> list[tuple[str, list[int]]]:
    """The arm's controls (every actuator after the two wheels) grouped by unit, one axes each:
    [(unit, [actuator index, ...]), ...], torques first."""
    units = control_units(model)
    arm = range(2, len(model.actuator_names))
    return [
        (unit, [k for k in arm if units[k] == unit])
        for unit in _AXES_LABELS
        if any(units[k] == unit for k in arm)
    ]


def _controls_arm_figure(runs, model):
    """One axes per unit of the arm's controls (the paper robot: u3, u5 torques on top, u4 the
    prismatic force below); each control with its own limits, equal limits drawn once."""
    groups = _arm_groups(model)
    fig, axes = _new_figure(FIGSIZE_TALL if len(groups) > 1 else FIGSIZE, nrows=max(len(groups), 1))
    colors = _colors()
    multi = len(runs) > 1
    u_min, u_max, names = model.u_min, model.u_max, model.actuator_names
    for ax, (unit, members) in zip(axes, groups):
        for r, run in enumerate(runs):
            for pos, k in enumerate(members):
                color, ls = (colors[r % 10], _SERIES_STYLES[pos % 4]) if multi else (colors[k % 10], "-")
                _plot_control(ax, run, k, names[k], multi, color, ls)
        limits: dict[tuple[float, float], list[int]] = {}
        for k in members:
            limits.setdefault((float(u_min[k]), float(u_max[k])), []).append(k)
        for i, ((low, high), ks) in enumerate(limits.items()):
            color, ls = _LIMIT_STYLES[i % len(_LIMIT_STYLES)]
            symbols = ", ".join(_u(k) for k in ks)
            _limit_lines(
                ax,
                low,
                high,
                color,
                ls,
                f"{symbols} limits {low:g} .. {high:g} {unit}",
                "limit/" + ",".join(str(k) for k in ks),
            )
        ax.set_ylabel(_AXES_LABELS[unit])
        ax.legend(fontsize=8, loc="best")
    if not groups:
        axes[0].text(0.5, 0.5, "the robot has no arm actuators", transform=axes[0].transAxes, ha="center")
        axes[0].set_ylabel("control [N or N m]")
    axes[-1].set_xlabel("time t [s]")
    axes[0].set_title("Controls of the manipulator joints (paper Figs. 4b, 5b)")
    return fig


def _manipulability_figure(runs, derived, model):
    from ..core.model.paper_robot import PaperRobot

    fig, (ax,) = _new_figure()
    colors = _colors()
    for r, (run, d) in enumerate(zip(runs, derived)):
        ax.plot(
            run.t,
            d.manipulability,
            color=colors[r % 10],
            lw=1.5,
            label=f"$w^r$ {run.name}" if len(runs) > 1 else "$w^r(q(t))$",
            gid=f"{run.name}/manipulability",
        )
    w_max = float(model.manipulability_max())
    if np.isfinite(w_max):  # NaN: the model does not know its maximum (a URDF robot)
        ax.axhline(
            w_max, color="0.3", ls="--", lw=1.2, label=f"$w^r_{{max}}$ = {w_max:.4f} m$^2$", gid="w_max"
        )
    ax.set_xlabel("time t [s]")
    if isinstance(model, PaperRobot):
        ax.set_ylabel("manipulability $w^r$ [m$^2$]")
    else:  # sqrt(det(J J^T)) of a position Jacobian with revolute (m/rad) and prismatic (1) columns
        ax.set_ylabel(r"manipulability $\sqrt{\det(J J^T)}$ [SI]")
    ax.set_title("Holonomic manipulability measure (paper Figs. 6, 10)")
    ax.legend(fontsize=8, loc="best")
    return fig


def _positive_or_nan(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    return np.where(values > 0, values, np.nan)  # log axis: zeros leave a gap instead of a spike


def _errors_figure(runs, derived):
    fig, (ax_e, ax_r) = _new_figure(FIGSIZE_TALL, nrows=2)
    colors = _colors()
    for r, (run, d) in enumerate(zip(runs, derived)):
        label = run.name if len(runs) > 1 else None
        ax_e.plot(
            run.t,
            _positive_or_nan(d.error),
            color=colors[r % 10],
            lw=1.4,
            label=label or "$|f(q) - P_f|$",
            gid=f"{run.name}/error",
        )
        ax_r.plot(
            run.t,
            _positive_or_nan(d.residual),
            color=colors[r % 10],
            lw=1.2,
            label=label or r"$|A(q)\,\dot q|$",
            gid=f"{run.name}/residual",
        )
    has_error = any(np.any(np.isfinite(_positive_or_nan(d.error))) for d in derived)
    has_residual = any(np.any(np.isfinite(_positive_or_nan(d.residual))) for d in derived)
    for ax, drawn, why in (
        (ax_e, has_error, "no /goal recorded: no end-effector error"),
        (ax_r, has_residual, "the constraint residual is exactly 0"),
    ):
        if drawn:
            ax.set_yscale("log")
        else:
            ax.text(0.5, 0.5, why, transform=ax.transAxes, ha="center")
        ax.legend(fontsize=8, loc="best")
    ax_e.set_ylabel("end-effector error [m]")
    ax_r.set_ylabel(r"residual $|A\dot q|$ [m/s, rad/s]")
    ax_r.set_xlabel("time t [s]")
    ax_e.set_title("Task error and nonholonomic constraint residual")
    return fig


def make_figures(
    runs: Iterable[RunData | str | Path],
    out_dir: str | Path | None = None,
    law: Any = None,
    outline_every_s: float | None = None,
) -> dict[str, Any]:
    """The figures of :data:`FIGURE_NAMES` for one or more runs; saved as ``out_dir/<name>.png`` when given.

    ``runs`` are :class:`RunData` (or paths, read with :func:`load_run`), all of one robot;
    ``law`` defaults to that robot's (:func:`law_of_model`). Returns ``{name: matplotlib.figure.Figure}``.
    """
    runs = [run if isinstance(run, RunData) else load_run(run) for run in runs]
    if not runs:
        raise ValueError("make_figures needs at least one run")
    _unique_names(runs)
    model = _common_model(runs, law)
    if law is None:
        law = law_of_model(model)
    model = law.model
    derived = [derive(run, law) for run in runs]
    gaps = figure_gaps(runs)
    makers = {
        "distances": lambda: _distances_figure(runs, derived),
        "controls_wheels": lambda: _controls_wheels_figure(runs, model),
        "controls_arm": lambda: _controls_arm_figure(runs, model),
        "manipulability": lambda: _manipulability_figure(runs, derived, model),
        "top_view": lambda: _top_view_figure(runs, derived, model, outline_every_s),
        "errors": lambda: _errors_figure(runs, derived),
    }
    figures = {name: make() for name, make in makers.items() if name not in gaps}
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        for name, fig in figures.items():
            fig.savefig(out / f"{name}.png", dpi=DPI)
        for name in gaps:  # no stale figure of an earlier run under the name of one not drawn
            (out / f"{name}.png").unlink(missing_ok=True)
    return figures


def figure_gaps(runs: Sequence[RunData]) -> dict[str, str]:
    """Figures of :data:`FIGURE_NAMES` that cannot be drawn because no run holds their data:
    ``{name: why}`` (the others are drawn; a run without the data is simply absent from it)."""
    gaps = {}
    if not any(len(run.t_u) for run in runs):
        why = "no controls recorded (/effort_controller/commands, or efforts on /planner/reference)"
        gaps["controls_wheels"] = gaps["controls_arm"] = why
    if not any(run.obstacles for run in runs):
        gaps["distances"] = "no obstacles recorded on /obstacles"
    return gaps


def _common_model(runs: Sequence[RunData], law: Any):
    """The robot of the figures: the law's when one is given, else the one the runs recorded;
    ValueError when a run recorded another robot."""
    model = law.model if law is not None else (runs[0].model or law_of_model(None).model)
    for run in runs:
        if run.model is not None and tuple(run.model.joint_names) != tuple(model.joint_names):
            raise ValueError(
                f"{run.path}: the run recorded robot {robot_label(run.model)}, the figures are drawn "
                f"for {robot_label(model)}; draw each robot's runs apart"
            )
    return model


def _unique_names(runs: list[RunData]) -> None:
    """Runs with the same file stem get their parent folder in the label."""
    stems = [run.name for run in runs]
    for run in runs:
        if stems.count(run.name) > 1:
            run.name = f"{run.path.parent.name}/{run.name}"
