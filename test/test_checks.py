"""Argument checks: messages name the argument and the value."""

from __future__ import annotations

import numpy as np
import pytest

from mobmanip_planner.core.obstacles.checks import as_points, finite_float, per_obstacle, positive_float, vec3


def test_checks_accept_good_values():
    assert finite_float("x", "1.5") == 1.5 and positive_float("x", 2) == 2.0
    assert vec3("c", [1, 2, 3]) == (1.0, 2.0, 3.0)
    assert as_points([1, 2, 3]).shape == (1, 3)
    np.testing.assert_array_equal(per_obstacle("rho", 2.0, 3, positive=True), [2.0, 2.0, 2.0])


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: finite_float("rho", "big"), "rho must be a real number, got 'big'"),
        (lambda: finite_float("rho", np.inf), "rho must be finite"),
        (lambda: positive_float("radius_m", -1), "radius_m must be > 0, got -1"),
        (lambda: vec3("center", (0, 0)), r"center must be a 3-vector \(x, y, z\)"),
        (lambda: as_points(np.zeros((2, 2))), r"points must have shape \(L, 3\)"),
        (
            lambda: per_obstacle("rho", [1.0, 0.0], 2, positive=True),
            "rho must be > 0, got 0.0 for obstacle 1",
        ),
        (lambda: per_obstacle("rho", [1.0], 2, positive=True), r"one value per obstacle \(2\)"),
    ],
)
def test_checks_name_the_bad_value(call, match):
    with pytest.raises(ValueError, match=match):
        call()
