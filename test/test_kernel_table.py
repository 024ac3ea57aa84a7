"""The per-obstacle parameter table: one layout, the same in numpy and in C."""

from __future__ import annotations

import re

import numpy as np
import pytest
from obstacle_helpers import vase

from mobmanip_planner.core.obstacles import kernel_table as col
from mobmanip_planner.core.obstacles import pair_kernel
from mobmanip_planner.core.obstacles.penalty import penalty_coefficient
from mobmanip_planner.core.obstacles.shapes import Cylinder, Sphere


def test_c_defines_name_every_column_at_its_index():
    defines = dict(re.findall(r"#define MM_COL_(\w+) (\d+)", col.c_defines()))
    assert {name: int(index) for name, index in defines.items()} == {
        **{name: i for i, name in enumerate(col.COLUMNS)},
        "COUNT": col.N_COLUMNS,
    }
    assert col.c_defines() in pair_kernel.KERNEL
    # the kernel reads the table only through these names
    assert not re.search(r"\bt\[\d", pair_kernel.KERNEL) and "MM_COL_COUNT * j" in pair_kernel.KERNEL


def test_table_rows_hold_each_obstacles_parameters():
    obstacles = [Sphere((0.5, 1.3, 0.7), 0.25), Cylinder((0.7, 0.4, 0.1), 0.25, 0.2), vase()]
    eps, rho = np.array([0.245, 0.2, 0.1]), np.array([3000.0, 10.0, 1.0])
    T = col.parameter_table(obstacles, eps, rho, delta_m=0.005)
    assert T.shape == (3, col.N_COLUMNS)
    np.testing.assert_allclose(
        T[0, [col.CORE_RADIUS, col.CORE_HALF_HEIGHT, col.SURFACE_OFFSET]], [0, 0, 0.255]
    )
    np.testing.assert_allclose(
        T[1, [col.CORE_RADIUS, col.CORE_HALF_HEIGHT, col.SURFACE_OFFSET]], [0.25, 0.1, 0.005]
    )
    assert T[2, col.KIND] == col.KIND_OTHER  # a revolution solid: no shape columns
    np.testing.assert_array_equal(T[2, col.CORE_RADIUS : col.ZONE_EPS], 0.0)
    np.testing.assert_array_equal(T[:2, col.KIND], col.KIND_ROUNDED_CYLINDER)
    np.testing.assert_array_equal(T[:, col.ZONE_EPS], eps)
    np.testing.assert_array_equal(T[:, col.RHO], rho)
    np.testing.assert_allclose(T[:, col.PENALTY_COEFFICIENT], penalty_coefficient(eps, rho))
    np.testing.assert_allclose(T[:, col.REFERENCE], [(0.5, 1.3, 0.7), (0.7, 0.4, 0.1), (1.5, 0.5, 0.35)])
    assert col.parameter_table([], np.zeros(0), np.zeros(0), 0.005).shape == (0, col.N_COLUMNS)


@pytest.mark.parametrize("name", col.COLUMNS)
def test_column_constants_match_their_names(name):
    assert getattr(col, name) == col.COLUMNS.index(name)
