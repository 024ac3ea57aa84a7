"""Compiled kernel of (20)-(22) over all point-obstacle pairs (spheres and finite cylinders).

numpy spends most of the perturbation (21) on the fixed cost of its ~35 small operations; this
loop in C visits every pair (97 x 6 in the paper's scene) in a few microseconds. It computes
the same exact signed distance as ``shapes.rounded_cylinder_distance`` (a core disc of radius
a and half-height b, grown by r; a sphere is a = b = 0, a cylinder r = 0) and its analytic
gradient, the penalty of ``penalty.py`` (its C source and coefficient), and per point
g_l = sum_j kappa'_lj grad S_lj, so that sum_j dkappa/dq = sum_l J_l^T g_l is one matrix
product. The table columns are the names of ``kernel_table.py``, as ``#define``s. Everything
runs in one C call, :func:`build` (collision points and the reverse-mode product J^T g are
CasADi-generated code in the same file). Without a C compiler ``build()`` returns None and
the numpy ObstacleSet is used.
"""

from __future__ import annotations

import ctypes

import numpy as np

from ..base.codegen import compile_c_source, generate_c
from . import kernel_table, penalty

PAIRS_SOURCE = r"""
/* P: L points, column-major (x of all points, then y, then z), as CasADi returns an (L,3)
   matrix; tab (J, MM_COL_COUNT) rows, columns MM_COL_* (kernel_table.py).
   out: g (L,3) row-major = sum_j kappa' grad S, cmin (J) min clearance per obstacle,
        sums[0] = sum kappa, sums[1] = number of pairs with kappa' != 0, sums[2] = min clearance */
static void mm_pairs(const double *P, int L, const double *tab, int J, double *g, double *cmin, double *sums)
{
    double ksum = 0.0, active = 0.0;
    for (int j = 0; j < J; ++j) cmin[j] = INFINITY;
    for (int l = 0; l < L; ++l) {
        double gx = 0.0, gy = 0.0, gz = 0.0;
        for (int j = 0; j < J; ++j) {
            const double *t = tab + MM_COL_COUNT * j;
            double dx = P[l] - t[MM_COL_REFERENCE_X], dy = P[L + l] - t[MM_COL_REFERENCE_Y],
                   dz = P[2 * L + l] - t[MM_COL_REFERENCE_Z];
            double rho = sqrt(dx * dx + dy * dy);
            double a = rho - t[MM_COL_CORE_RADIUS], b = fabs(dz) - t[MM_COL_CORE_HALF_HEIGHT];
            double c, da, db;               /* clearance and its derivatives along e_rho, e_z */
            if (a > 0.0 || b > 0.0) {
                double ap = a > 0.0 ? a : 0.0, bp = b > 0.0 ? b : 0.0, n = sqrt(ap * ap + bp * bp);
                c = n - t[MM_COL_SURFACE_OFFSET];
                da = ap / n; db = bp / n;
            } else if (a >= b) {               /* inside the core: nearest face */
                c = a - t[MM_COL_SURFACE_OFFSET]; da = 1.0; db = 0.0;
            } else {
                c = b - t[MM_COL_SURFACE_OFFSET]; da = 0.0; db = 1.0;
            }
            if (c < cmin[j]) cmin[j] = c;
            double depth = t[MM_COL_ZONE_EPS] - c;
            if (depth > 0.0) {
                double k1;                  /* kappa' of (22) */
                ksum += mm_penalty(depth, t[MM_COL_PENALTY_COEFFICIENT], &k1);
                active += 1.0;
                if (rho > 0.0) { gx += k1 * da * dx / rho; gy += k1 * da * dy / rho; }
                else if (da > 0.0) { gx += k1 * da; }   /* on the axis: any horizontal direction */
                gz += k1 * db * (dz >= 0.0 ? 1.0 : -1.0);
            }
        }
        g[3 * l] = gx; g[3 * l + 1] = gy; g[3 * l + 2] = gz;
    }
    double lowest = INFINITY;
    for (int j = 0; j < J; ++j) if (cmin[j] < lowest) lowest = cmin[j];
    sums[0] = ksum; sums[1] = active; sums[2] = lowest;
}

/* the whole obstacle term in one call: P(q), the pairs, then J(q)^T g by reverse-mode AD */
int mm_avoid(const double *q, const double *tab, int J, double *dkappa_dq, double *cmin, double *sums)
{
    double P[3 * MM_L], g[3 * MM_L], w[MM_W];
    casadi_int iw[MM_IW];
    const casadi_real *arg_points[MM_ARG] = {q};
    casadi_real *res_points[MM_RES] = {P};
    if (mm_points(arg_points, res_points, iw, w, 0)) return 1;
    mm_pairs(P, MM_L, tab, J, g, cmin, sums);
    const casadi_real *arg_vjp[MM_ARG] = {q, g};
    casadi_real *res_vjp[MM_RES] = {dkappa_dq};
    return mm_points_vjp(arg_vjp, res_vjp, iw, w, 0);
}
"""

KERNEL = "#include <math.h>\n" + kernel_table.c_defines() + penalty.C_SOURCE + PAIRS_SOURCE


class FusedAvoidance:
    """``avoid(q, table) -> (sum dkappa/dq (n,), sum kappa, min clearance per obstacle (J,),
    min clearance)``. Returned arrays are fresh copies."""

    def __init__(self, library, n: int):
        self._fn = ctypes.CDLL(str(library)).mm_avoid
        self._fn.restype = ctypes.c_int
        self._fn.argtypes = [
            ctypes.c_void_p,
            ctypes.c_void_p,
            ctypes.c_int,
            ctypes.c_void_p,
            ctypes.c_void_p,
            ctypes.c_void_p,
        ]
        self._q = np.zeros(n)
        self._dk = np.zeros(n)
        self._sums = np.zeros(3)
        self._cmin = {}
        self._ptrs = (self._q.ctypes.data, self._dk.ctypes.data, self._sums.ctypes.data)

    def __call__(self, q: np.ndarray, table: np.ndarray):
        J = table.shape[0]
        cmin = self._cmin.get(J)
        if cmin is None:
            cmin = self._cmin[J] = np.zeros(J)
        self._q[:] = q
        q_ptr, dk_ptr, sums_ptr = self._ptrs
        if self._fn(q_ptr, table.ctypes.data, J, dk_ptr, cmin.ctypes.data, sums_ptr) != 0:
            raise FloatingPointError("mm_avoid: generated code reported an error")
        ksum, _, lowest = self._sums.tolist()
        return self._dk.copy(), ksum, cmin.copy(), lowest


def build(law) -> FusedAvoidance | None:
    """Compile the fused obstacle term for a law's collision points (cached on disk), or None
    without a C compiler (the numpy ObstacleSet is used then)."""
    points, vjp = law.collision_points_only.function, law.collision_vjp.function
    generated = generate_c("mm_avoid", points, vjp)
    sizes = (
        f"#define MM_L {law.n_collision_points}\n"
        f"#define MM_W {max(points.sz_w(), vjp.sz_w(), 1)}\n"
        f"#define MM_IW {max(points.sz_iw(), vjp.sz_iw(), 1)}\n"
        f"#define MM_ARG {max(points.sz_arg(), vjp.sz_arg(), 2)}\n"
        f"#define MM_RES {max(points.sz_res(), vjp.sz_res(), 1)}\n"
    )
    library = compile_c_source("mm_avoid", (generated + sizes + KERNEL).encode())
    return FusedAvoidance(library, law.model.n) if library is not None else None
