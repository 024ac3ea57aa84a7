"""The paper's procedure for constant gains within the control limits (Sec. 3.3, simulation 2).

It runs whole offline plans (``runner.run_case``) at trial time scales c of the gains
(``planning.scaling.scaled_gains``), so it sits above the runner.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .base.errors import InputError
from .runner import run_case


def largest_constant_scale(scenario, case, tolerance: float = 0.01, law=None) -> tuple[float, float]:
    """The paper's procedure: the largest c in (0, 1] such that the planned controls of the
    whole motion with ``scaled_gains(case gains, c)`` stay within the limits.

    Returns (c, peak control ratio at c); (0.0, inf) when no c > ``tolerance`` keeps the
    limits (in the paper's scene the obstacle push of (21) alone exceeds them, whatever the
    gains). Each trial is a full offline run of the plan.
    """

    def peak(c):
        try:
            trial = replace(
                case,
                lambda_v=case.lambda_v * c,
                lambda_l=case.lambda_l * c * c,
                control_limits=False,
                online_scaling=False,
            )
        except InputError:  # gains below the allowed range: no usable time scale
            return np.inf
        summary = run_case(scenario, trial, law=law, kinematic=True)
        return summary.max_control_ratio if summary.reached else np.inf

    lo, hi = 0.0, 1.0
    at_one = peak(hi)
    if at_one <= 1.0:
        return 1.0, at_one
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        if peak(mid) <= 1.0:
            lo = mid
        else:
            hi = mid
    return (lo, peak(lo)) if lo > 0.0 else (0.0, float("inf"))
