r"""One control period of the planned motion by law (26): the paper's controller.

:class:`LawController` integrates (26) with RK4 over one control period from the planned state,
with the target (P, dP/dt, d2P/dt2), the gains and the push of (21) held over the period, and

* the damping term -(sum kappa) q_dot of (21) integrated exactly (the velocity decays by
  exp(-h sum kappa)): it is stiff, sum kappa reaches hundreds of 1/s deep in a zone;
* where [E^I_q; A] is nearly singular (cond > ``COND_LIMIT``), a damped least-squares inverse;
* the acceleration scaled beyond q_ddot_c = N_dot eta (the part that only keeps the
  constraints) so that the planned controls (29) stay within the limits less a feedback margin
  (:meth:`acceleration_scale`): the trajectory-scaling idea of Sec. 3.3 applied at this instant;
* with a ``platform_target`` (a route's platform pose X_r, X_r_dot, X_r_ddot), the route's
  heading in the index (10), its transversality conditions (11) in E^I
  (:class:`~..law.platform_task.PlatformTaskLaw`): the platform reverses and spins as the route
  does; without one, exactly (26).

:class:`~.galicki.GalickiController` offers the same :meth:`advance` for controller (32).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..base.integrator import rk4_step
from ..law.planning_law import Gains, PlanningLaw
from ..law.platform_task import PlatformTaskLaw, weights_of
from ..sim.dynamics import Dynamics
from .tracking import largest_scale_within


@dataclass
class Advance:
    """The planned motion over one period: the state at its end and the acceleration at its start."""

    q_next: np.ndarray
    q_dot_next: np.ndarray
    q_ddot: np.ndarray
    acceleration_scale: float = 1.0


class LawController:
    """Law (26) over one control period (see the module docstring)."""

    #: condition number of [E^I_q; A] above which the law is solved by damped least squares
    COND_LIMIT = 1e5
    #: control steps between two checks of the conditioning (it changes over seconds, not steps)
    COND_CHECK_EVERY = 5
    #: fraction of each control range kept free for the tracking feedback
    FEEDBACK_MARGIN = 0.03
    #: how fast the acceleration scale may recover per period (it may drop at once)
    SCALE_RISE_PER_STEP = 0.02

    def __init__(
        self, law: PlanningLaw, clip_controls: bool = True, platform_task: PlatformTaskLaw | None = None
    ):
        self.law = law
        self.clip_controls = clip_controls
        self._platform_task = platform_task
        self._near_singular = False
        self._countdown = 0
        self._scale = 1.0

    @property
    def platform_task(self) -> PlatformTaskLaw:
        """The law with a platform target, built on first use (~0.2 s with its C code cached on
        disk; the planner should touch this property at start-up, not in a control step)."""
        if self._platform_task is None:
            self._platform_task = PlatformTaskLaw(self.law.model, self.law.constraint_acceleration.function)
        return self._platform_task

    def reset(self) -> None:
        self._near_singular, self._countdown, self._scale = False, 0, 1.0

    def _check_conditioning(self, q, q_dot, laws, law_inputs) -> None:
        self._countdown -= 1
        if self._countdown > 0:
            return
        self._countdown = self.COND_CHECK_EVERY
        K = laws.acceleration_damped(q, q_dot, *law_inputs)[1]
        self._near_singular = bool(np.linalg.cond(K) > self.COND_LIMIT)

    def acceleration_scale(self, q, q_dot, q_ddot, control_map, u_min, u_max) -> float:
        """Largest s in [0, 1] for which the planned controls of q_ddot_c + s (q_ddot - q_ddot_c)
        stay within the limits less ``FEEDBACK_MARGIN``; u is affine in s by (29), and scaling
        N eta_dot keeps A q_dot = 0 exactly."""
        u_full = Dynamics.affine_controls(control_map, q_ddot)
        span = u_max - u_min
        lo, hi = u_min + self.FEEDBACK_MARGIN * span, u_max - self.FEEDBACK_MARGIN * span
        if np.all(u_full >= lo) and np.all(u_full <= hi):
            return 1.0
        u_c = Dynamics.affine_controls(control_map, self.law.constraint_acceleration(q, q_dot)[0])
        return largest_scale_within(u_c, u_full - u_c, lo, hi)

    def advance(
        self,
        q,
        q_dot,
        target,
        gains: Gains,
        push,
        damping: float,
        control_map,
        model,
        h: float,
        avoidance=None,
        platform_target=None,
    ) -> Advance:
        """Integrate (26) over one period of length ``h`` from (q, q_dot) (``avoidance`` enters
        only through ``push`` and ``damping``, the two terms of (21)). ``platform_target``:
        (X_r, X_r_dot, X_r_ddot[, weights]) of the route's platform pose (x, y, theta), or None."""
        P, P_dot, P_ddot = target
        gain_inputs = (gains.lambda_v, gains.lambda_l, gains.lambda_ll, push)
        if platform_target is None:
            laws, law_inputs = self.law, (P, P_dot, P_ddot, *gain_inputs)
        else:
            X, X_dot, X_ddot = platform_target[:3]
            laws = self.platform_task
            law_inputs = (P, P_dot, P_ddot, X, X_dot, X_ddot, weights_of(platform_target), *gain_inputs)
        self._check_conditioning(q, q_dot, laws, law_inputs)
        law = laws.acceleration_damped if self._near_singular else laws.acceleration
        q_ddot = law(q, q_dot, *law_inputs)[0]
        scale = 1.0
        if self.clip_controls and control_map is not None:
            damping_accel = -(1.0 - np.exp(-h * damping)) / h * q_dot
            wanted = self.acceleration_scale(
                q, q_dot, q_ddot + damping_accel, control_map, model.u_min, model.u_max
            )
            scale = min(wanted, self._scale + self.SCALE_RISE_PER_STEP)
        self._scale = scale
        if self._near_singular:

            def accel(qq, vv):
                base = self.law.constraint_acceleration(qq, vv)[0]
                return base + scale * (laws.acceleration_damped(qq, vv, *law_inputs)[0] - base)

            q_next, q_dot_next, q_ddot = rk4_step(accel, q, q_dot, h)
        else:
            q_next, q_dot_next, q_ddot = laws.rk4(q, q_dot, *law_inputs, h, scale)
        decay = float(np.exp(-h * scale * damping))
        return Advance(q_next, q_dot_next * decay, q_ddot - (1.0 - decay) / h * q_dot, scale)
