"""Penalty (22): the paper's quadratic, and the cubic one the planner uses (C^1 push across c = eps)."""

from __future__ import annotations

import numpy as np
import pytest

from mobmanip_planner.core.obstacles.penalty import (
    COMPILED_PENALTY,
    cubic_penalty,
    penalty_coefficient,
    quadratic_penalty,
)

EPS = 0.245  # the paper's scene: 0.5 - 0.25 - 0.005
RHO = 3000.0


def _push_slope(penalty, c, h=1e-6):
    """d/dc of the push dkappa/dc by central differences."""
    return (penalty(c + h, EPS, RHO)[1] - penalty(c - h, EPS, RHO)[1]) / (2 * h)


@pytest.mark.parametrize("penalty", [quadratic_penalty, cubic_penalty])
def test_penalty_meets_the_requirements_of_sec_3_2(penalty):
    c = np.linspace(-0.1, 0.5, 601)
    k, dk = penalty(c, EPS, 3.0)
    assert np.all(k >= 0) and np.all(k[c >= EPS] == 0) and np.all(dk[c >= EPS] == 0)
    assert np.all(np.diff(k[c <= EPS]) < 0)  # increasing towards the obstacle
    h = 1e-7
    fd = (penalty(c + h, EPS, 3.0)[0] - penalty(c - h, EPS, 3.0)[0]) / (2 * h)
    np.testing.assert_allclose(dk, fd, atol=1e-6)


def test_quadratic_penalty_is_the_papers_22():
    c = np.linspace(-0.1, 0.5, 61)
    k, dk = quadratic_penalty(c, EPS, 3.0)
    np.testing.assert_allclose(k, np.where(c <= EPS, 3.0 * (c - EPS) ** 2, 0.0))
    np.testing.assert_allclose(dk, np.where(c <= EPS, 6.0 * (c - EPS), 0.0))


def test_cubic_penalty_formula_and_its_surface_push_equals_the_quadratic_one():
    c = np.linspace(-0.1, 0.5, 61)
    k, dk = cubic_penalty(c, EPS, RHO)
    depth = np.maximum(EPS - c, 0.0)
    np.testing.assert_allclose(k, 2 * RHO / (3 * EPS) * depth**3, rtol=1e-14)
    np.testing.assert_allclose(dk, -2 * RHO / EPS * depth**2, rtol=1e-14)
    np.testing.assert_allclose(penalty_coefficient(EPS, RHO), 2 * RHO / (3 * EPS))
    # at the enlarged surface c = 0 the push is the paper's: 2 rho eps = 1470 for the paper's scene
    for eps in (0.1, EPS, 0.4):
        assert cubic_penalty(0.0, eps, RHO)[1] == pytest.approx(
            quadratic_penalty(0.0, eps, RHO)[1], rel=1e-14
        )
    assert cubic_penalty(0.0, EPS, RHO)[1] == pytest.approx(-1470.0)
    assert cubic_penalty(0.0, EPS, RHO)[0] == pytest.approx(2 / 3 * RHO * EPS**2)


def test_cubic_push_is_continuous_with_a_continuous_slope_across_the_zone_boundary():
    """Finite differences on both sides of c = eps: the push and its slope tend to 0 from inside."""
    for h in (1e-2, 1e-3, 1e-4):
        inside, outside = EPS - h, EPS + h
        push_in, push_out = cubic_penalty(inside, EPS, RHO)[1], cubic_penalty(outside, EPS, RHO)[1]
        assert abs(push_in - push_out) <= 2 * RHO / EPS * h**2 * (1 + 1e-9)  # O(h^2): continuous
        slope_in, slope_out = (
            _push_slope(cubic_penalty, inside, 1e-3 * h),
            _push_slope(cubic_penalty, outside, 1e-3 * h),
        )
        assert slope_out == 0.0
        assert abs(slope_in) == pytest.approx(4 * RHO / EPS * h, rel=1e-4)  # -> 0 with h: C^1


def test_the_check_above_fails_for_the_quadratic_22():
    """The paper's (22) has a continuous push but a slope jump of 2 rho at c = eps."""
    h = 1e-4
    slope_in = _push_slope(quadratic_penalty, EPS - h, 1e-7)
    slope_out = _push_slope(quadratic_penalty, EPS + h, 1e-7)
    assert slope_in - slope_out == pytest.approx(2 * RHO, rel=1e-6)


def test_the_compiled_kernel_uses_the_cubic_penalty():
    assert COMPILED_PENALTY is cubic_penalty
