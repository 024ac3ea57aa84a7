"""Compiled kernel of (20)-(22) over all point-obstacle pairs (spheres, cylinders and boxes).

numpy spends most of the perturbation (21) on the fixed cost of its ~35 small operations; this
loop in C visits every pair (97 x 6 in the paper's scene) in a few microseconds. It computes
the same exact signed distance as ``shapes.rounded_cylinder_distance`` (a core disc of radius
a and half-height b, grown by r; a sphere is a = b = 0, a cylinder r = 0) or, for a row of
kind box, ``box.rounded_box_distance`` (an oriented core box grown by r), their analytic
gradients, the clearance from the surface of each collision point's sphere c = S - r_l - delta
(20) (the radii r_l baked into the library as ``mm_radii``), the penalty of ``penalty.py``
(its C source and coefficient), and per point g_l = sum_j kappa'_lj grad S_lj, so that
sum_j dkappa/dq = sum_l J_l^T g_l is one matrix product. The table columns are the names of
``kernel_table.py``, as ``#define``s. Everything runs in one C call, :func:`build` (collision
points and the reverse-mode product J^T g are CasADi-generated code in the same file).
Without a C compiler ``build()`` returns None and the numpy ObstacleSet is used.
"""

from __future__ import annotations

import ctypes

import numpy as np

from ..base.codegen import compile_c_source, generate_c
from . import kernel_table, penalty

PAIRS_SOURCE = r"""
/* P: L points, column-major (x of all points, then y, then z), as CasADi returns an (L,3)
   matrix; radii (L) the collision points' radii r_l of (20); tab (J, MM_COL_COUNT) rows,
   columns MM_COL_* (kernel_table.py).
   out: g (L,3) row-major = sum_j kappa' grad S, cmin (J) min clearance per obstacle,
        sums[0] = sum kappa, sums[1] = number of pairs with kappa' != 0, sums[2] = min clearance.
   prune: skip the pairs whose point lies beyond the obstacle zone's bounding sphere (ZONE_REACH
        + r_l); their kappa is 0, so g and sums[0..1] are unchanged, but cmin and sums[2] then
        count only the pairs within reach (INFINITY when none is) */
static void mm_pairs(const double *P, int L, const double *radii, const double *tab, int J, int prune,
                     double *g, double *cmin, double *sums)
{
    double ksum = 0.0, active = 0.0;
    for (int j = 0; j < J; ++j) cmin[j] = INFINITY;
    for (int l = 0; l < L; ++l) {
        double gx = 0.0, gy = 0.0, gz = 0.0, rl = radii[l];
        for (int j = 0; j < J; ++j) {
            const double *t = tab + MM_COL_COUNT * j;
            double dx = P[l] - t[MM_COL_REFERENCE_X], dy = P[L + l] - t[MM_COL_REFERENCE_Y],
                   dz = P[2 * L + l] - t[MM_COL_REFERENCE_Z];
            if (prune) {                    /* beyond the zone's bounding sphere: kappa = 0 (22) */
                double reach = t[MM_COL_ZONE_REACH] + rl;
                if (dx * dx + dy * dy + dz * dz > reach * reach) continue;
            }
            double c, ex = 0.0, ey = 0.0, ez = 0.0;  /* clearance; dS/dP of a box */
            double rho = 0.0, da = 0.0, db = 0.0;    /* a cylinder's: e_rho, e_z components */
            int box = t[MM_COL_KIND] > 0.5;
            if (box) {                      /* rounded box (box.rounded_box_distance) */
                double cs = t[MM_COL_YAW_COS], sn = t[MM_COL_YAW_SIN];
                double lx = cs * dx + sn * dy, ly = cs * dy - sn * dx;
                double qx = fabs(lx) - t[MM_COL_BOX_HALF_X], qy = fabs(ly) - t[MM_COL_BOX_HALF_Y],
                       qz = fabs(dz) - t[MM_COL_CORE_HALF_HEIGHT];
                double ox = qx > 0.0 ? qx : 0.0, oy = qy > 0.0 ? qy : 0.0, oz = qz > 0.0 ? qz : 0.0;
                double n = sqrt(ox * ox + oy * oy + oz * oz), ux, uy, uz;
                if (n > 0.0) {
                    c = n - t[MM_COL_SURFACE_OFFSET]; ux = ox / n; uy = oy / n; uz = oz / n;
                } else {                    /* inside the core: nearest face (x, then y, then z) */
                    double m = qy > qz ? qy : qz;
                    ux = qx >= m; uy = !(qx >= m) && qy >= qz; uz = !(qx >= m) && !(qy >= qz);
                    c = (qx >= m ? qx : m) - t[MM_COL_SURFACE_OFFSET];
                }
                if (lx < 0.0) ux = -ux;
                if (ly < 0.0) uy = -uy;
                if (dz < 0.0) uz = -uz;
                ex = cs * ux - sn * uy; ey = sn * ux + cs * uy; ez = uz;
            } else {                        /* rounded cylinder (shapes.rounded_cylinder_distance) */
                rho = sqrt(dx * dx + dy * dy);
                double a = rho - t[MM_COL_CORE_RADIUS], b = fabs(dz) - t[MM_COL_CORE_HALF_HEIGHT];
                if (a > 0.0 || b > 0.0) {
                    double ap = a > 0.0 ? a : 0.0, bp = b > 0.0 ? b : 0.0, n = sqrt(ap * ap + bp * bp);
                    c = n - t[MM_COL_SURFACE_OFFSET];
                    da = ap / n; db = bp / n;
                } else if (a >= b) {           /* inside the core: nearest face */
                    c = a - t[MM_COL_SURFACE_OFFSET]; da = 1.0; db = 0.0;
                } else {
                    c = b - t[MM_COL_SURFACE_OFFSET]; da = 0.0; db = 1.0;
                }
            }
            c -= rl;                        /* from the surface of the point's sphere (20) */
            if (c < cmin[j]) cmin[j] = c;
            double depth = t[MM_COL_ZONE_EPS] - c;
            if (depth > 0.0) {
                double k1;                  /* kappa' of (22) */
                ksum += mm_penalty(depth, t[MM_COL_PENALTY_COEFFICIENT], &k1);
                active += 1.0;
                if (box) { gx += k1 * ex; gy += k1 * ey; gz += k1 * ez; }
                else {
                    if (rho > 0.0) { gx += k1 * da * dx / rho; gy += k1 * da * dy / rho; }
                    else if (da > 0.0) { gx += k1 * da; }   /* on the axis: any horizontal direction */
                    gz += k1 * db * (dz >= 0.0 ? 1.0 : -1.0);
                }
            }
        }
        g[3 * l] = gx; g[3 * l + 1] = gy; g[3 * l + 2] = gz;
    }
    double lowest = INFINITY;
    for (int j = 0; j < J; ++j) if (cmin[j] < lowest) lowest = cmin[j];
    sums[0] = ksum; sums[1] = active; sums[2] = lowest;
}

/* the whole obstacle term in one call: P(q), the pairs, then J(q)^T g by reverse-mode AD.
   points_out (3 L, column-major) receives P(q); with anchor (3 L) not NULL, sums[3] is the largest
   squared distance of a point from its anchor (the obstacle selection's hysteresis). */
int mm_avoid(const double *q, const double *tab, int J, int prune, double *dkappa_dq, double *cmin,
             double *sums, const double *anchor, double *points_out)
{
    double g[3 * MM_L], w[MM_W];
    casadi_int iw[MM_IW];
    const casadi_real *arg_points[MM_ARG] = {q};
    casadi_real *res_points[MM_RES] = {points_out};
    if (mm_points(arg_points, res_points, iw, w, 0)) return 1;
    mm_pairs(points_out, MM_L, mm_radii, tab, J, prune, g, cmin, sums);
    double moved = 0.0;
    if (anchor) {
        for (int l = 0; l < MM_L; ++l) {
            double ax = points_out[l] - anchor[l], ay = points_out[MM_L + l] - anchor[MM_L + l],
                   az = points_out[2 * MM_L + l] - anchor[2 * MM_L + l], d2 = ax * ax + ay * ay + az * az;
            if (d2 > moved) moved = d2;
        }
    }
    sums[3] = moved;
    const casadi_real *arg_vjp[MM_ARG] = {q, g};
    casadi_real *res_vjp[MM_RES] = {dkappa_dq};
    return mm_points_vjp(arg_vjp, res_vjp, iw, w, 0);
}
"""

KERNEL = "#include <math.h>\n" + kernel_table.c_defines() + penalty.C_SOURCE + PAIRS_SOURCE


class FusedAvoidance:
    """``avoid(q, table, anchor=None, prune=False) -> (sum dkappa/dq (n,), sum kappa, min
    clearance per obstacle (J,), min clearance)``. Returned arrays are fresh copies. With
    ``prune`` the pairs beyond each zone's bounding sphere are skipped (the push and kappa are
    the same; the clearances then count only the pairs within reach, inf for the others). After a call,
    :attr:`points` (L, 3) holds P(q) (a view, overwritten by the next call) and
    :attr:`moved_sq` the largest squared distance of a point from ``anchor`` (L, 3 as
    :attr:`points`; 0 without one)."""

    def __init__(self, library, n: int, n_points: int):
        self._fn = ctypes.CDLL(str(library)).mm_avoid
        self._fn.restype = ctypes.c_int
        self._fn.argtypes = [
            ctypes.c_void_p,
            ctypes.c_void_p,
            ctypes.c_int,
            ctypes.c_int,
            ctypes.c_void_p,
            ctypes.c_void_p,
            ctypes.c_void_p,
            ctypes.c_void_p,
            ctypes.c_void_p,
        ]
        self._q = np.zeros(n)
        self._dk = np.zeros(n)
        self._sums = np.zeros(4)
        self._points = np.zeros((3, n_points))  # column-major (L, 3) as CasADi writes it
        self.points = self._points.T
        self._cmin = {}
        self._ptrs = (self._q.ctypes.data, self._dk.ctypes.data, self._sums.ctypes.data)

    @property
    def moved_sq(self) -> float:
        return float(self._sums[3])

    def __call__(self, q: np.ndarray, table: np.ndarray, anchor: np.ndarray | None = None, prune=False):
        J = table.shape[0]
        cmin = self._cmin.get(J)
        if cmin is None:
            if len(self._cmin) > 16:
                self._cmin.clear()
            cmin = self._cmin[J] = np.zeros(max(J, 1))
        self._q[:] = q
        q_ptr, dk_ptr, sums_ptr = self._ptrs
        anchor_ptr = None if anchor is None else anchor.T.ctypes.data
        if anchor is not None and not anchor.T.flags.c_contiguous:
            raise ValueError("anchor must be the transpose of a C-contiguous (3, L) array (as .points)")
        status = self._fn(
            q_ptr,
            table.ctypes.data,
            J,
            int(bool(prune)),
            dk_ptr,
            cmin.ctypes.data,
            sums_ptr,
            anchor_ptr,
            self._points.ctypes.data,
        )
        if status != 0:
            raise FloatingPointError("mm_avoid: generated code reported an error")
        ksum, _, lowest, _ = self._sums.tolist()
        return self._dk.copy(), ksum, cmin[:J].copy(), lowest


def build(law) -> FusedAvoidance | None:
    """Compile the fused obstacle term for a law's collision points and their radii (baked in;
    cached on disk), or None without a C compiler (the numpy ObstacleSet is used then)."""
    points, vjp = law.collision_points_only.function, law.collision_vjp.function
    generated = generate_c("mm_avoid", points, vjp)
    radii = np.asarray(collision_radii(law), dtype=float).reshape(law.n_collision_points)
    sizes = (
        f"#define MM_L {law.n_collision_points}\n"
        f"#define MM_W {max(points.sz_w(), vjp.sz_w(), 1)}\n"
        f"#define MM_IW {max(points.sz_iw(), vjp.sz_iw(), 1)}\n"
        f"#define MM_ARG {max(points.sz_arg(), vjp.sz_arg(), 2)}\n"
        f"#define MM_RES {max(points.sz_res(), vjp.sz_res(), 1)}\n"
        f"static const double mm_radii[MM_L] = {{{', '.join(repr(float(r)) for r in radii)}}};\n"
    )
    library = compile_c_source("mm_avoid", (generated + sizes + KERNEL).encode())
    return FusedAvoidance(library, law.model.n, law.n_collision_points) if library is not None else None


def collision_radii(law) -> np.ndarray:
    """The radii r_l (L,) of a law's collision points (``PlanningLaw.collision_radii``; 0 for a
    law or model that gives none)."""
    radii = getattr(law, "collision_radii", None)
    if radii is None:
        model_radii = getattr(law.model, "collision_radii", None)
        radii = model_radii() if callable(model_radii) else np.zeros(law.n_collision_points)
    return np.asarray(radii, dtype=float).reshape(-1)
