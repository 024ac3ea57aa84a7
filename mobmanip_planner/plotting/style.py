"""Figure style shared by the paper's figures: sizes, the Agg canvas, colours, run labels."""

from __future__ import annotations

from .run_data import RunData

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
