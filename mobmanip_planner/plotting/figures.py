"""The paper's figures (Sec. 4, Figs. 3-10) drawn from recorded runs, one labelled series per run:
:func:`make_figures` draws those of :data:`FIGURE_NAMES` whose data some run holds
(:func:`figure_gaps` says which cannot be drawn and why).

Matplotlib is imported inside the functions and draws on the Agg canvas directly (no pyplot,
no global backend change).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from ..core.io.scenario import ObstacleSpec
from .run_data import RunData, axis_segment, derive, load_run

FIGURE_NAMES = ("distances", "controls_wheels", "controls_arm", "manipulability", "top_view", "errors")

FIGSIZE = (8.0, 4.5)
FIGSIZE_TALL = (8.0, 6.0)
DPI = 120
RUN_STYLES = ("-", "--", "-.", ":")


def _new_figure(figsize=FIGSIZE, nrows: int = 1):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, 1, sharex=True, squeeze=False)[:, 0]
    for ax in axes:
        ax.grid(True, alpha=0.4)
    return fig, axes


def _colors() -> list:
    from matplotlib import colormaps

    return list(colormaps["tab10"].colors)


def _label(run: RunData, text: str, multi: bool) -> str:
    return f"{run.name}: {text}" if multi else text


def _run_style(i: int) -> str:
    return RUN_STYLES[i % len(RUN_STYLES)]


def _distances_figure(runs, derived):
    fig, (ax,) = _new_figure()
    colors = _colors()
    multi = len(runs) > 1
    radii, zones = set(), set()
    for r, (run, d) in enumerate(zip(runs, derived)):
        for j, spec in enumerate(run.obstacles):
            ax.plot(run.t, d.distances[:, j], color=colors[j % 10], ls=_run_style(r), lw=1.4,
                    label=_label(run, f"obstacle {j} ({spec.type})", multi), gid=f"{run.name}/distance/{j}")
            radii.add(round(float(d.radii[j]), 9))
        if run.safety_zone_m is not None and run.obstacles:
            zones.add(round(float(run.safety_zone_m), 9))
    for value in sorted(radii):
        ax.axhline(value, color="0.4", ls="--", lw=1.2, label=f"obstacle radius {value:g} m", gid="obstacle_radius")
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


def _controls_wheels_figure(runs, u_min, u_max):
    fig, (ax,) = _new_figure()
    colors = _colors()
    multi = len(runs) > 1
    for r, run in enumerate(runs):
        for k, (sym, name) in enumerate((("u_1", "wheel_right"), ("u_2", "wheel_left"))):
            color, ls = (colors[r % 10], ("-", "--")[k]) if multi else (colors[k], "-")
            ax.plot(run.t_u, run.u[:, k], color=color, ls=ls, lw=1.3,
                    label=_label(run, f"${sym}$ ({name})", multi), gid=f"{run.name}/u/{k}")
    if np.allclose([u_min[0], u_max[0]], [u_min[1], u_max[1]]):
        ax.axhspan(u_min[0], u_max[0], color="tab:green", alpha=0.06, lw=0)
        _limit_lines(ax, u_min[0], u_max[0], "tab:red", "--", f"limits {u_min[0]:g} .. {u_max[0]:g} N m", "limit/0")
    else:
        for k in (0, 1):
            _limit_lines(ax, u_min[k], u_max[k], ("tab:red", "tab:purple")[k], ("--", ":")[k],
                         f"$u_{k + 1}$ limits {u_min[k]:g} .. {u_max[k]:g} N m", f"limit/{k}")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("wheel torque [N m]")
    ax.set_title("Controls of the platform wheels (paper Figs. 4a, 5a)")
    ax.legend(fontsize=8, loc="best")
    return fig


def _controls_arm_figure(runs, u_min, u_max):
    fig, (ax_t, ax_f) = _new_figure(FIGSIZE_TALL, nrows=2)
    colors = _colors()
    multi = len(runs) > 1
    for r, run in enumerate(runs):
        for k, sym, name, ax, ls_multi in ((2, "u_3", "arm_joint1", ax_t, "-"), (4, "u_5", "arm_joint3", ax_t, "-."),
                                           (3, "u_4", "arm_joint2", ax_f, "-")):
            color, ls = (colors[r % 10], ls_multi) if multi else (colors[k], "-")
            ax.plot(run.t_u, run.u[:, k], color=color, ls=ls, lw=1.3,
                    label=_label(run, f"${sym}$ ({name})", multi), gid=f"{run.name}/u/{k}")
    _limit_lines(ax_t, u_min[2], u_max[2], "tab:red", "--", f"$u_3$ limits {u_min[2]:g} .. {u_max[2]:g} N m",
                 "limit/2")
    _limit_lines(ax_t, u_min[4], u_max[4], "tab:purple", ":", f"$u_5$ limits {u_min[4]:g} .. {u_max[4]:g} N m",
                 "limit/4")
    _limit_lines(ax_f, u_min[3], u_max[3], "tab:red", "--", f"$u_4$ limits {u_min[3]:g} .. {u_max[3]:g} N",
                 "limit/3")
    ax_t.set_ylabel("joint torque [N m]")
    ax_f.set_ylabel("prismatic force [N]")
    ax_f.set_xlabel("time t [s]")
    ax_t.set_title("Controls of the manipulator joints (paper Figs. 4b, 5b)")
    ax_t.legend(fontsize=8, loc="best")
    ax_f.legend(fontsize=8, loc="best")
    return fig


def _manipulability_figure(runs, derived, w_max):
    fig, (ax,) = _new_figure()
    colors = _colors()
    for r, (run, d) in enumerate(zip(runs, derived)):
        ax.plot(run.t, d.manipulability, color=colors[r % 10], lw=1.5, label=f"$w^r$ {run.name}" if len(runs) > 1
                else "$w^r(q(t))$", gid=f"{run.name}/manipulability")
    ax.axhline(w_max, color="0.3", ls="--", lw=1.2, label=f"$w^r_{{max}}$ = {w_max:.4f} m$^2$", gid="w_max")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("manipulability $w^r$ [m$^2$]")
    ax.set_title("Holonomic manipulability measure (paper Figs. 6, 10)")
    ax.legend(fontsize=8, loc="best")
    return fig


def _outline_every(t_end: float, every_s: float | None) -> float:
    if every_s is not None:
        return float(every_s)
    raw = max(t_end / 8.0, 0.5)
    nice = np.array([0.5, 1.0, 2.0, 2.5, 5.0, 10.0, 20.0, 30.0, 60.0])
    return float(nice[np.argmin(np.abs(nice - raw))])


def _top_view_figure(runs, derived, params, outline_every_s):
    from matplotlib.patches import Circle

    fig, (ax,) = _new_figure()
    colors = _colors()
    multi = len(runs) > 1
    (x0, x1), (y0, y1) = params.body_x_m, params.body_y_m
    body = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
    # obstacles and zones: the union of the runs' sets (usually the same scenario)
    drawn: list[tuple[ObstacleSpec, float | None]] = []
    for run in runs:
        for spec in run.obstacles:
            if (spec, run.safety_zone_m) not in drawn:
                drawn.append((spec, run.safety_zone_m))
    for i, (spec, zone) in enumerate(drawn):
        xy, _, _, radius = axis_segment(spec)
        ax.add_patch(Circle(tuple(xy), radius, facecolor="0.55", edgecolor="0.25", alpha=0.6, gid=f"obstacle/{i}",
                            label="obstacle" if i == 0 else None))
        if zone is not None:
            ax.add_patch(Circle(tuple(xy), zone, fill=False, edgecolor="0.35", ls="--", lw=1.0, gid=f"zone/{i}",
                                label="safety zone" if i == 0 else None))
    for r, (run, d) in enumerate(zip(runs, derived)):
        c_path, c_ee = (colors[r % 10], colors[r % 10]) if multi else (colors[0], colors[3])
        ax.plot(run.q[:, 0], run.q[:, 1], color=c_path, lw=1.6, label=_label(run, "platform $(x_c, y_c)$", multi),
                gid=f"{run.name}/platform_path")
        ax.plot(d.end_effector[:, 0], d.end_effector[:, 1], color=c_ee, ls="--", lw=1.4,
                label=_label(run, "end-effector $f_{x,y}(q)$", multi), gid=f"{run.name}/ee_path")
        every = _outline_every(float(run.t[-1]) if len(run.t) else 0.0, outline_every_s)
        times = np.arange(0.0, float(run.t[-1]) + 1e-9, every) if len(run.t) else np.zeros(0)
        times = np.append(times, run.t[-1]) if len(run.t) and run.t[-1] - times[-1] > 0.25 * every else times
        for n_out, ts in enumerate(times):
            i = min(int(np.searchsorted(run.t, ts)), len(run.t) - 1)
            x, y, th = run.q[i, :3]
            c, s = np.cos(th), np.sin(th)
            corners = body @ np.array([[c, s], [-s, c]]) + [x, y]
            ax.plot(corners[:, 0], corners[:, 1], color=c_path, lw=0.9, alpha=0.8, gid=f"{run.name}/outline",
                    label=_label(run, f"platform every {every:g} s", multi) if n_out == 0 else None)
            base = np.array([x + c * params.x_r - s * params.y_r, y + s * params.x_r + c * params.y_r])
            ee = d.end_effector[i, :2]
            ax.plot([base[0], ee[0]], [base[1], ee[1]], color=c_ee, lw=1.8, alpha=0.8, solid_capstyle="round",
                    gid=f"{run.name}/arm")
    goals = {tuple(np.round(run.goal, 9)) for run in runs if run.goal is not None}
    for k, g in enumerate(sorted(goals)):
        ax.plot([g[0]], [g[1]], marker="*", ms=14, ls="none", color="tab:green", markeredgecolor="k",
                label="goal $P_f$" if k == 0 else None, gid="goal")
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Robot motion, top view (paper Fig. 7)")
    ax.legend(fontsize=7, loc="best")
    return fig


def _positive_or_nan(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    return np.where(values > 0, values, np.nan)  # log axis: zeros leave a gap instead of a spike


def _errors_figure(runs, derived):
    fig, (ax_e, ax_r) = _new_figure(FIGSIZE_TALL, nrows=2)
    colors = _colors()
    for r, (run, d) in enumerate(zip(runs, derived)):
        label = run.name if len(runs) > 1 else None
        ax_e.plot(run.t, _positive_or_nan(d.error), color=colors[r % 10], lw=1.4,
                  label=label or "$|f(q) - P_f|$", gid=f"{run.name}/error")
        ax_r.plot(run.t, _positive_or_nan(d.residual), color=colors[r % 10], lw=1.2,
                  label=label or r"$|A(q)\,\dot q|$", gid=f"{run.name}/residual")
    has_error = any(np.any(np.isfinite(_positive_or_nan(d.error))) for d in derived)
    has_residual = any(np.any(np.isfinite(_positive_or_nan(d.residual))) for d in derived)
    for ax, drawn, why in ((ax_e, has_error, "no /goal recorded: no end-effector error"),
                           (ax_r, has_residual, "the constraint residual is exactly 0")):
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


def make_figures(runs: Iterable[RunData | str | Path], out_dir: str | Path | None = None, law: Any = None,
                 outline_every_s: float | None = None) -> dict[str, Any]:
    """The figures of :data:`FIGURE_NAMES` for one or more runs; saved as ``out_dir/<name>.png`` when given.

    ``runs`` are :class:`RunData` (or paths, read with :func:`load_run`). Returns
    ``{name: matplotlib.figure.Figure}``.
    """
    runs = [run if isinstance(run, RunData) else load_run(run) for run in runs]
    if not runs:
        raise ValueError("make_figures needs at least one run")
    _unique_names(runs)
    if law is None:
        from ..core.assemble import paper_robot_law

        law = paper_robot_law()
    model = law.model
    derived = [derive(run, law) for run in runs]
    gaps = figure_gaps(runs)
    makers = {
        "distances": lambda: _distances_figure(runs, derived),
        "controls_wheels": lambda: _controls_wheels_figure(runs, model.u_min, model.u_max),
        "controls_arm": lambda: _controls_arm_figure(runs, model.u_min, model.u_max),
        "manipulability": lambda: _manipulability_figure(runs, derived, model.manipulability_max()),
        "top_view": lambda: _top_view_figure(runs, derived, model.params, outline_every_s),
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


def _unique_names(runs: list[RunData]) -> None:
    """Runs with the same file stem get their parent folder in the label."""
    stems = [run.name for run in runs]
    for run in runs:
        if stems.count(run.name) > 1:
            run.name = f"{run.path.parent.name}/{run.name}"

