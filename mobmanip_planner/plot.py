"""``mobmanip-plot``: the paper's figures (Sec. 4, Figs. 3-10) from recorded runs (MCAP).

::

    mobmanip-plot RUN.mcap [RUN2.mcap ...] --out DIR

writes into DIR (PNG, 120 dpi):

``distances.png``        Fig. 3: distance from the robot to each obstacle vs time, obstacle radius
                         (dashed) and safety-zone radius (dotted)
``controls_wheels.png``  Figs. 4a/5a/8a/9a: u1, u2 (wheel torques) with their limits
``controls_arm.png``     Figs. 4b/5b/8b/9b: the arm's controls with their limits, torques (top) and
                         prismatic forces (bottom); the paper robot: u3, u5 and u4
``manipulability.png``   Figs. 6/10: holonomic manipulability w^r(t) and w^r_max (when the model knows it)
``top_view.png``         Fig. 7: platform and end-effector paths in the x-y plane, obstacles and
                         safety zones, platform outline every few seconds, goal
``errors.png``           end-effector error |f(q) - P_f| and constraint residual |A(q) q_dot| (log)

The robot is the one whose joints ``/joint_states`` names (the paper robot, TIAGo, or another
robot of ``config/robots/``): its actuator names label the controls, its control limits and
platform box are drawn, and f(q), w^r and the collision points are recomputed with its law.

Several recordings (of one robot) give the same figures with one labelled series per run (label = file stem).
A figure whose data no run holds is not drawn (no empty figures): :func:`figure_gaps` says
which and why, and ``mobmanip-plot`` prints it (``controls_*`` need ``/effort_controller/commands``
or the efforts of ``/planner/reference``; ``distances`` needs ``/obstacles``). A recording that
was not closed (a crashed or killed writer, a truncated file) is read as far as it goes and
the command says what was lost; an empty or non-MCAP file is one line and exit status 2.
Which topics are read and what is recomputed from q (also the distance to an obstacle of
Fig. 3): ``plotting/run_data.py``; the figures are drawn by ``plotting/figures.py``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

from .core.io.scenario_error import one_line
from .plotting.figures import FIGURE_NAMES, figure_gaps, make_figures
from .plotting.run_data import load_run

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    parser = _OneLineParser(
        prog="mobmanip-plot",
        description="Draw the paper's figures (distances, controls, manipulability, top view, errors) "
        "from recorded runs (MCAP). Several runs are drawn as labelled series.",
    )
    parser.add_argument("runs", nargs="+", type=Path, metavar="RUN.mcap", help="recorded run(s)")
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default: <first run's folder>/<its stem>_figures)",
    )
    parser.add_argument(
        "--outline-every",
        type=float,
        default=None,
        metavar="S",
        help="top view: platform outline every S seconds (default: about 8 outlines)",
    )
    try:
        args = parser.parse_args(argv)
        if args.outline_every is not None and not 0 < args.outline_every < float("inf"):
            parser.error(f"--outline-every must be a positive number of seconds, got {args.outline_every}")
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 2
    out = args.out or args.runs[0].with_name(f"{args.runs[0].stem}_figures")
    try:
        runs = [load_run(p) for p in args.runs]
    except (OSError, ValueError, KeyError, IndexError, TypeError) as exc:
        print(f"mobmanip-plot: {one_line(exc)}", file=sys.stderr)
        return 2
    for run in runs:
        if run.lost:
            print(f"mobmanip-plot: {one_line(run.lost)}", file=sys.stderr)
    try:
        figures = make_figures(runs, out, outline_every_s=args.outline_every)
    except OSError as exc:
        print(f"mobmanip-plot: cannot write the figures in {out}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except ValueError as exc:  # e.g. runs of different robots
        print(f"mobmanip-plot: {one_line(exc)}", file=sys.stderr)
        return 2
    for name, why in figure_gaps(runs).items():
        print(f"mobmanip-plot: {name}.png not drawn: {why}", file=sys.stderr)
    print(f"figures of {', '.join(r.name for r in runs)} in {out}/:")
    for name in FIGURE_NAMES:
        if name in figures:
            print(f"  {out / (name + '.png')}")
    return 0


class _OneLineParser(argparse.ArgumentParser):
    """argparse with one line (no usage block) and exit 2 for a bad argument."""

    def error(self, message):
        self.exit(2, f"{self.prog}: {one_line(message)} (see --help)\n")


if __name__ == "__main__":
    sys.exit(main())
