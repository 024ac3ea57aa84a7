r"""Performance index (9)-(10): manipulability, joint-limit penalties and a posture term.

.. math::

    I(q) = -w(q) + \sum_i \kappa^I_i(c^I_i(q)) + I_{posture}(q)

* ``-w(q)`` is (9) with the model's manipulability (for the paper's robot the holonomic
  w^r of Sec. 4, the quantity the paper's figures track).
* ``c^I_i`` are the distances to the joint limits (5): q_i - q_min,i and q_max,i - q_i.
  Their penalty ``kappa^I(c) = rho_I (eps_I - c)^4`` for c < eps_I, 0 otherwise, is three
  times continuously differentiable: the law (26) differentiates I three times.
* ``I_posture`` is a small secondary term supplied by the model.

Why a posture term. For the paper's robot w^r depends on q3 alone; both transversality rows
(11) are then multiples of dI/dq3, so at the optimum (dI/dq3 = 0) their Jacobian has rank 1
and the matrix [E^I_q; A] of (26) is singular exactly at the goal (condition number ~1e16).
A small convex term in another self-motion coordinate (the arm yaw q1: ``0.01 q1^2 / 2``,
"arm in front of the platform") makes the final configuration a strict minimum, and
[E^I_q; A] stays well conditioned to the end. It changes the manipulability optimum not at
all (q3* = 1.1314 still), it only fixes the remaining redundancy.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .robot_model import RobotModel


@dataclass(frozen=True)
class JointLimitPenalty:
    """kappa^I of (10): ``weight * (margin - c)^4`` inside ``margin`` of a limit.

    The paper's q0 starts the prismatic joint at its lower limit (q2 = 0.5), so the penalty
    is active from t = 0. With weight 5 its gradient there (0.02) stays below that of the
    manipulability (0.09), and w^r rises monotonically from the start; with weight 50 it
    dominates the transversality rows and w^r first dips (measured: by 15 %).
    """

    weight: float = 5.0
    margin: float = 0.1

    def __call__(self, distance: ca.SX) -> ca.SX:
        return ca.if_else(distance < self.margin, self.weight * (self.margin - distance) ** 4, 0)


def performance_index(model: RobotModel, q: ca.SX, penalty: JointLimitPenalty = JointLimitPenalty()) -> ca.SX:
    """I(q) of (10) as a CasADi expression."""
    index = -model.manipulability(q) + model.posture_term(q)
    for i in range(model.n):
        if np.isfinite(model.q_min[i]):
            index += penalty(q[i] - model.q_min[i])
        if np.isfinite(model.q_max[i]):
            index += penalty(model.q_max[i] - q[i])
    return index
