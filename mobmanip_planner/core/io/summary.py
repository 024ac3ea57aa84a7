"""Run statistics and the summary of ``--summary-json`` (contract: "Summary JSON")."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np


def control_ratio(u: np.ndarray, u_min: np.ndarray, u_max: np.ndarray) -> np.ndarray:
    """u_i / its limit on the side it is on (> 1 is a violation); 0 for u = 0.

    For a one-sided range (e.g. 0..450 N) a value beyond the bound 0 counts from 1 on, in
    units of the range width: -9 N on a 0..450 N actuator is 1 + 9/450 = 1.02."""
    ratio = []
    for value, lo, hi in zip(np.asarray(u, dtype=float).tolist(), u_min.tolist(), u_max.tolist()):
        if value > 0:
            ratio.append(value / hi if hi > 0 else 1.0 + value / (hi - lo))
        elif value < 0:
            ratio.append(value / lo if lo < 0 else 1.0 - value / (hi - lo))
        else:
            ratio.append(0.0)
    return np.array(ratio)


def control_smoothness(
    u: np.ndarray, u_min: np.ndarray, u_max: np.ndarray, period_s: float, window_s: float = 0.5
) -> tuple[float, float]:
    """(largest change of a control in one period, RMS left after a ``window_s`` moving average
    is removed), both as shares of the control's range (u_max - u_min), worst actuator.
    ``u`` is (steps, n - k), one row per control period."""
    u = np.asarray(u, dtype=float)
    if len(u) < 2:
        return 0.0, 0.0
    span = np.asarray(u_max, dtype=float) - np.asarray(u_min, dtype=float)
    jump = float(np.max(np.abs(np.diff(u, axis=0)) / span))
    width = max(int(round(window_s / period_s)), 1)
    if len(u) <= width:
        return jump, 0.0
    kernel = np.ones(width) / width
    smooth = np.column_stack([np.convolve(u[:, i], kernel, mode="valid") for i in range(u.shape[1])])
    centred = u[width // 2 : width // 2 + len(smooth)]
    ripple = float(np.max(np.sqrt(np.mean((centred - smooth) ** 2, axis=0)) / span))
    return jump, ripple


@dataclass
class RunStatistics:
    """Accumulates what the summary reports, one call of :meth:`add` per control step."""

    u_min: np.ndarray
    u_max: np.ndarray
    min_clearance: float = float("inf")
    min_clearance_time_s: float = float("nan")
    max_constraint_residual: float = 0.0
    peak_control_ratio: np.ndarray | None = None
    peak_abs_control: np.ndarray | None = None
    manipulability_initial: float = float("nan")
    manipulability_final: float = float("nan")
    manipulability_max: float = -float("inf")
    max_joint_limit_violation: float = 0.0
    collided_obstacles: set = field(default_factory=set)
    steps: int = 0

    def add(
        self,
        t_s: float,
        u: np.ndarray,
        clearance_per_obstacle: np.ndarray | None,
        residual: float,
        manipulability: float,
        joint_limit_violation: float,
    ) -> None:
        # once per control step: plain floats, numpy's per-call cost would dominate
        ratio = control_ratio(u, self.u_min, self.u_max).tolist()
        magnitude = [abs(x) for x in u.tolist()]
        if self.peak_control_ratio is None:
            self._peak_ratio, self._peak_abs = ratio, magnitude
        else:
            self._peak_ratio = [max(a, b) for a, b in zip(self._peak_ratio, ratio)]
            self._peak_abs = [max(a, b) for a, b in zip(self._peak_abs, magnitude)]
        self.peak_control_ratio, self.peak_abs_control = np.array(self._peak_ratio), np.array(self._peak_abs)
        if clearance_per_obstacle is not None and len(clearance_per_obstacle):
            values = clearance_per_obstacle.tolist()
            lowest = min(values)
            if lowest < self.min_clearance:
                self.min_clearance, self.min_clearance_time_s = lowest, t_s
            if lowest < 0:
                self.collided_obstacles.update(j for j, c in enumerate(values) if c < 0)
        self.max_constraint_residual = max(self.max_constraint_residual, float(residual))
        if self.steps == 0:
            self.manipulability_initial = manipulability
        self.manipulability_final = manipulability
        self.manipulability_max = max(self.manipulability_max, manipulability)
        self.max_joint_limit_violation = max(self.max_joint_limit_violation, joint_limit_violation)
        self.steps += 1


@dataclass
class RunSummary:
    """The contract's summary, plus details (all SI units)."""

    reached: bool
    state: str
    reason: str
    case: str
    scenario: str
    goal: list
    final_time: float
    final_error: float
    min_clearance: float
    max_constraint_residual: float
    max_control_ratio: float
    peak_control_ratio: list
    peak_abs_control: list
    manipulability_initial: float
    manipulability_final: float
    manipulability_max: float
    manipulability_max_possible: float
    max_joint_limit_violation: float
    collided_obstacles: list
    steps: int
    wall_time_s: float
    real_time_factor: float
    max_planned_control_ratio: float = 0.0  # of (29) of the plan alone (limits kept by plan: <= 1)
    clipped_steps: int = 0  # control periods in which the clip engaged
    max_control_jump: float = 0.0  # largest change of a control in one period / its range
    control_ripple_rms: float = 0.0  # RMS after a 0.5 s moving average is removed / range
    events: list = field(default_factory=list)  # (t, what the planner decided)
    bag: str | None = None

    def to_json_dict(self) -> dict:
        def clean(value):
            if isinstance(value, float) and not np.isfinite(value):
                return None if np.isnan(value) else (1e308 if value > 0 else -1e308)
            if isinstance(value, (list, tuple)):
                return [clean(v) for v in value]
            return value

        return {key: clean(value) for key, value in asdict(self).items()}

    def text(self) -> str:
        verdict = "REACHED" if self.reached else self.state.upper()
        lines = [
            f"case {self.case}: {verdict}" + (f" ({self.reason})" if self.reason else ""),
            f"  task time T          {self.final_time:9.2f} s   ({self.steps} control steps, wall "
            f"{self.wall_time_s:.2f} s, "
            f"{self.real_time_factor:.0f}x real time)",
            f"  final error          {self.final_error * 1000:9.2f} mm",
            f"  min clearance        {self.min_clearance:9.3f} m"
            + (f"   COLLIDED with obstacles {self.collided_obstacles}" if self.collided_obstacles else ""),
            f"  max |A q_dot|        {self.max_constraint_residual:9.1e}",
            f"  max control ratio    {self.max_control_ratio:9.2f}   per actuator "
            + " ".join(f"{r:.2f}" for r in self.peak_control_ratio),
            f"  manipulability       {self.manipulability_initial:.4f} -> {self.manipulability_final:.4f} "
            f"(max {self.manipulability_max:.4f}, possible {self.manipulability_max_possible:.4f})",
            f"  joint-limit excess   {self.max_joint_limit_violation:9.1e}",
        ]
        if self.bag:
            lines.append(f"  recording            {self.bag}")
        return "\n".join(lines)
