"""What one control step takes and gives (``Planner.step(StepInput) -> StepOutput``, as ruckig's
``update(input, output)``).

:class:`StepInput`: the time, the latest valid measurement with its age and the health of its
stream, and, when they change, a new goal and new obstacles. The offline runner fills it from
the simulated plant; the planner node from its messages (``ros/conversions.py``).

:class:`StepOutput`: the :class:`~.command.Command` (controls u for the next period, the
planned reference, the step's figures), the typed :class:`Status` and the diagnostics that
``/planner/status`` publishes (:func:`~.command.status_values` and the supervision's values).

:func:`input_problem` validates an input apart from the step: '' or what is wrong with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .command import STATE_LEVEL, Command, State, status_values


@dataclass(frozen=True)
class Measured:
    """The latest valid measurement: q, q_dot (the model's size) and how old it is now."""

    q: np.ndarray
    q_dot: np.ndarray
    age_s: float = 0.0  # since it arrived
    stamp_s: float | None = None  # the sender's stamp, when it has one


@dataclass(frozen=True)
class ObstacleUpdate:
    """New obstacles: their shapes (route planning), their ``ObstacleSet`` (the push of (21);
    None or empty: no avoidance) and the safety zone's radius. ``keys``: one key per spec (e.g.
    a marker's ``(ns, id)``) that tracks each obstacle across updates (None: the spec's ``id``,
    else its geometry; ``world_change.py``)."""

    specs: tuple = ()
    obstacle_set: object = None
    safety_zone_m: float | None = None
    keys: tuple | None = None


@dataclass(frozen=True)
class StepInput:
    """One control step's inputs (module docstring). ``refused`` is why the latest message of
    the stream was not used (implausible), ``refused_age_s`` how long ago; ``stream_period_s``
    the stream's median arrival interval (None: not known yet); ``late_s`` how late this step
    itself runs (a late loop never calls the stream stale). ``goal`` pre-empts the active
    goal; ``goal_error`` rejects it with that reason (a goal the caller could not read)."""

    t_s: float
    measured: Measured | None
    goal: np.ndarray | None = None
    goal_error: str = ""
    obstacles: ObstacleUpdate | None = None
    refused: str = ""
    refused_age_s: float = math.inf
    stream_period_s: float | None = None
    late_s: float = 0.0

    @classmethod
    def of(cls, t_s: float, q, q_dot, **inputs) -> "StepInput":
        """A fresh measurement (q, q_dot) at ``t_s`` (offline runs: the plant's, just taken)."""
        return cls(t_s, Measured(np.asarray(q, dtype=float), np.asarray(q_dot, dtype=float)), **inputs)


@dataclass(frozen=True)
class Status:
    """The planner's state and why (``reason`` for ``rejected``, ``stuck``, ``waiting``, ``fault``)."""

    state: State
    reason: str = ""

    @property
    def level(self) -> int:
        """DiagnosticStatus level: 0 OK, 1 WARN, 2 ERROR."""
        return STATE_LEVEL.get(self.state, 2)


@dataclass
class StepOutput:
    """One control step's outputs (module docstring): the command, the status, and what the
    diagnostics are made of (formatted on demand: :attr:`diagnostics`); ``goal`` is the last
    goal received, ``events`` are the decisions taken in this step."""

    command: Command
    status: Status
    goal: np.ndarray | None = None
    replans: int = 0
    measurement_age_s: float = math.inf
    measurement_timeout_s: float = math.nan
    events: tuple = ()

    @property
    def u(self) -> np.ndarray:
        return self.command.u

    @property
    def state(self) -> State:
        return self.status.state

    @property
    def reason(self) -> str:
        return self.status.reason

    @property
    def diagnostics(self) -> dict[str, str]:
        """The key/values of ``/planner/status`` that the core knows (contract keys first)."""
        age = self.measurement_age_s
        return {
            **status_values(self.command, self.goal),
            "measurement_age_s": f"{age:.3f}" if math.isfinite(age) else "inf",
            "measurement_timeout_s": f"{self.measurement_timeout_s:.3f}",
            "replans": str(self.replans),
        }


def input_problem(inp: StepInput, n: int) -> str:
    """What is wrong with ``inp`` for a model of ``n`` coordinates ('' when nothing)."""
    if not math.isfinite(inp.t_s):
        return f"step time must be finite, got {inp.t_s!r}"
    m = inp.measured
    if m is not None:
        q, q_dot = np.asarray(m.q), np.asarray(m.q_dot)
        if q.shape != (n,) or q_dot.shape != (n,):
            return f"measured state must be 2 x {n} values, got shapes {q.shape} and {q_dot.shape}"
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(q_dot))):
            return "measured state is not a finite vector of the model's size"
    return ""
