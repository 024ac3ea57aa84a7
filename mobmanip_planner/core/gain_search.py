"""The paper's procedure for constant gains within the control limits (Sec. 3.3, simulation 2).

It runs whole offline plans at trial time scales c of the gains (``planning.scaling.scaled_gains``)
through the batch engine of ``mobmanip-sweep`` (``core/batch.py``), so it sits above the runner.
With ``workers`` = k each round runs k trial scales at once, evenly inside the bracket, and
shrinks it k + 1 times (k = 1: bisection).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from . import batch
from .base.errors import InputError


def _trial(case, c: float):
    """The case at time scale c: (31) scales lambda_v by c and lambda_l by c^2; no limits."""
    return replace(
        case,
        lambda_v=case.lambda_v * c,
        lambda_l=case.lambda_l * c * c,
        control_limits=False,
        online_scaling=False,
    )


def largest_constant_scale(
    scenario, case, tolerance: float = 0.01, law=None, workers: int = 1, ray_address: str | None = None
) -> tuple[float, float]:
    """The paper's procedure: the largest c in (0, 1] such that the planned controls of the
    whole motion with ``scaled_gains(case gains, c)`` stay within the limits.

    Returns (c, peak control ratio at c); (0.0, inf) when no c > ``tolerance`` keeps the
    limits (in the paper's scene the obstacle push of (21) alone exceeds them, whatever the
    gains). Each trial is a full kinematic offline run of the plan, a job of
    ``batch.run_jobs`` (``workers`` processes, or Ray; ``law`` only with one worker).
    """
    peaks: dict[float, float] = {}

    def measure(scales) -> None:
        jobs = []
        for c in scales:
            if c in peaks:
                continue
            try:
                trial = _trial(case, c)
            except InputError:  # gains below the allowed range: no usable time scale
                peaks[c] = np.inf
                continue
            jobs.append(batch.Job((c,), scenario, trial, kinematic=True, info={"c": c}, law=law))
        rows = batch.run_jobs(jobs, workers=workers, ray_address=ray_address, desc="gain search")
        for row in rows:
            if row["state"] == "error":
                raise RuntimeError(f"gain search: the trial at c = {row['c']:.4f} failed: {row['reason']}")
            ratio = row.get("max_control_ratio")
            peaks[row["c"]] = float(ratio) if row["reached"] and ratio is not None else np.inf

    lo, hi = 0.0, 1.0
    measure([hi])
    if peaks[hi] <= 1.0:
        return 1.0, peaks[hi]
    while hi - lo > tolerance:
        scales = [lo + (hi - lo) * (i + 1) / (workers + 1) for i in range(workers)]
        measure(scales)
        within = [c for c in scales if peaks[c] <= 1.0]
        lo = max(within, default=lo)
        hi = min((c for c in scales if c > lo and peaks[c] > 1.0), default=hi)
    return (lo, peaks[lo]) if lo > 0.0 else (0.0, float("inf"))
