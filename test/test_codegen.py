"""Generated C code evaluates exactly what CasADi evaluates."""

import casadi as ca
import numpy as np
import pytest

from mobmanip_planner.core.base.codegen import CompiledFunction


def test_compiled_function_matches_casadi_and_handles_sparse_outputs(rng):
    x, y = ca.SX.sym("x", 3), ca.SX.sym("y", 2, 2)
    f = ca.Function("cg_test", [x, y], [ca.sin(x) * x[0], ca.jacobian(ca.sin(x) * x[0], x), y @ y])
    compiled = CompiledFunction(f)
    assert compiled.compiled
    for _ in range(3):
        xv, yv = rng.normal(size=3), rng.normal(size=(2, 2))
        expected = [np.array(o.full()) for o in f(xv, yv)]
        got = compiled(xv, yv)
        np.testing.assert_allclose(got[0], expected[0].ravel(), atol=1e-15)
        np.testing.assert_allclose(got[1], expected[1], atol=1e-15)  # sparse Jacobian densified
        np.testing.assert_allclose(got[2], yv @ yv, atol=1e-14)
    fallback = CompiledFunction(f, compile_c=False)
    np.testing.assert_allclose(fallback(xv, yv)[1], got[1], atol=1e-15)


def test_wrong_input_size_is_a_clear_error():
    x = ca.SX.sym("x", 3)
    compiled = CompiledFunction(ca.Function("cg_size", [x], [2 * x]))
    with pytest.raises(ValueError, match="3 are expected"):
        compiled(np.ones(4))
    with pytest.raises(TypeError, match="takes 1 inputs"):
        compiled(np.ones(3), np.ones(3))
