"""SIMD lanes for the batch integrator: the RK4 step's SX tape as 4-wide vector C.

Each instruction of the step Function's tape (read by :meth:`wheelbot_cas.tape.interpreter.Tape.translate`,
the one walk over a tape) becomes one operation on a GCC vector
of 4 doubles (one lane per trajectory); the transcendental functions call glibc's vector
math library (libmvec, AVX2: ``_ZGVdN4v_sin`` …). The arithmetic is the tape's, in the
tape's order, so +, −, ×, ÷, √, comparisons and selections give the scalar results bit
for bit; libmvec's sin/cos/exp/tanh/atan2 are accurate to a few ulp but not identical to
the scalar libm, so trajectories differ from the ``vm`` backend at round-off level
(the tests bound it). This path needs x86-64 with AVX2, GCC or Clang (vector extensions)
and glibc's libmvec; :func:`simd_available` says whether this machine has them.
"""

from __future__ import annotations

import ctypes.util
import math
import platform
from functools import cache
from pathlib import Path

import casadi as ca

from wheelbot_cas.tape.interpreter import INFIX, Tape

LANES = 4
#: Extra flags of the SIMD build.
SIMD_FLAGS = ("-mavx2", "-fno-math-errno")

_VEC_HEADER = """\
typedef double wbv __attribute__((vector_size(32)));
typedef long long wbl __attribute__((vector_size(32)));
extern wbv _ZGVdN4v_sin(wbv);
extern wbv _ZGVdN4v_cos(wbv);
extern wbv _ZGVdN4v_tan(wbv);
extern wbv _ZGVdN4v_exp(wbv);
extern wbv _ZGVdN4v_log(wbv);
extern wbv _ZGVdN4v_tanh(wbv);
extern wbv _ZGVdN4v_atan(wbv);
extern wbv _ZGVdN4vv_atan2(wbv, wbv);
extern wbv _ZGVdN4vv_pow(wbv, wbv);
static inline wbv wbv_b2d(wbl m) { return __builtin_convertvector(-m, wbv); } /* -1/0 mask -> 1.0/0.0 */
static inline wbv wbv_sel(wbl m, wbv a, wbv b) { return (wbv)(((wbl)a & m) | ((wbl)b & ~m)); }
static inline wbv wbv_sqrt(wbv a) { wbv r; int l; for (l = 0; l < 4; ++l) r[l] = __builtin_sqrt(a[l]); return r; }
static inline wbv wbv_fabs(wbv a) { wbl s = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL, 0x7fffffffffffffffLL,
                                             0x7fffffffffffffffLL}; return (wbv)((wbl)a & s); }
"""

_TEMPLATES = {
    **INFIX,
    ca.OP_DIV: "{0} / {1}",
    ca.OP_ATAN2: "_ZGVdN4vv_atan2({0}, {1})",
    ca.OP_POW: "_ZGVdN4vv_pow({0}, {1})",
    ca.OP_FMIN: "wbv_sel(({0} < {1}) | ({1} != {1}), {0}, {1})",
    ca.OP_FMAX: "wbv_sel(({0} > {1}) | ({1} != {1}), {0}, {1})",
    ca.OP_LE: "wbv_b2d({0} <= {1})",
    ca.OP_LT: "wbv_b2d({0} < {1})",
    ca.OP_EQ: "wbv_b2d({0} == {1})",
    ca.OP_NE: "wbv_b2d({0} != {1})",
    ca.OP_AND: "wbv_b2d(({0} != 0) & ({1} != 0))",
    ca.OP_OR: "wbv_b2d(({0} != 0) | ({1} != 0))",
    ca.OP_IF_ELSE_ZERO: "wbv_sel({0} != 0, {1}, zero)",
    ca.OP_TWICE: "2. * {0}",
    ca.OP_INV: "1. / {0}",
    ca.OP_FABS: "wbv_fabs({0})",
    ca.OP_NOT: "wbv_b2d({0} == 0)",
    ca.OP_SQRT: "wbv_sqrt({0})",
    ca.OP_SIN: "_ZGVdN4v_sin({0})",
    ca.OP_COS: "_ZGVdN4v_cos({0})",
    ca.OP_TAN: "_ZGVdN4v_tan({0})",
    ca.OP_EXP: "_ZGVdN4v_exp({0})",
    ca.OP_LOG: "_ZGVdN4v_log({0})",
    ca.OP_TANH: "_ZGVdN4v_tanh({0})",
    ca.OP_ATAN: "_ZGVdN4v_atan({0})",
}


def vector_header() -> str:
    """Vector type, libmvec declarations and helpers shared by the lane functions."""
    return _VEC_HEADER


def _read(i: int, nz: int) -> str:
    """Input 0 (x) per lane, inputs 1 (p) and 2 (h) the same in every lane."""
    return ("x[{1}]", "zero + p[{1}]", "zero + h")[i].format(i, nz)


def _literal(k: int, c: float) -> str:
    if math.isnan(c):
        return 'zero + __builtin_nan("")'
    if math.isinf(c):
        return "zero + __builtin_inf()" if c > 0 else "zero + -__builtin_inf()"
    return f"zero + {c!r}"


def lane_function(fn: ca.Function, name: str) -> str:
    """C of ``static void name(const wbv *x, const double *p, double h, wbv *o0, wbv *o1, wbv *o2)``.

    ``fn`` is a step Function ``(x, p, dt) -> (x_next, u, omega)``: input 0 is per lane,
    inputs 1 and 2 are the same for every lane.
    """
    if not fn.is_a("SXFunction") or fn.n_in() != 3 or fn.n_out() != 3:
        raise TypeError(f"{fn.name()}: expected an SX step Function (x, p, dt) -> (x_next, u, omega)")
    lines = [
        f"static void {name}(const wbv *x, const double *p, double h, wbv *o0, wbv *o1, wbv *o2)",
        "{",
        "    const wbv zero = {0, 0, 0, 0};",
        f"    wbv {', '.join(f'w{i}' for i in range(fn.sz_w()))};",
        "    (void)h; (void)p;",
    ]
    lines += Tape(fn).translate(_TEMPLATES, _read, "o{0}[{1}]".format, _literal, "    {0} = {1};", "SIMD")
    lines.append("}")
    return "\n".join(lines) + "\n"


@cache
def simd_available() -> bool:
    """x86-64 with AVX2 and glibc's libmvec present (the SIMD path can run here)."""
    if platform.machine() not in ("x86_64", "AMD64"):
        return False
    try:
        flags = Path("/proc/cpuinfo").read_text()
    except OSError:
        return False
    return " avx2" in flags and ctypes.util.find_library("mvec") is not None


DRIVER_SIMD_C = """\
/* SIMD driver: blocks of 4 trajectories, one per vector lane; per-lane bookkeeping as in the
 * scalar driver (wb_batch.c), the step itself in the lane functions above. */
#define NX {nx}
#define WB_SKIP {skip}
#define WB_M {m}
#define WB_NTAIL {ntail}
#define WB_IDX_CHI_A {idx_chi_a}
#define WB_IDX_U_MAX {idx_u_max}
#define WB_NP {np}
typedef void (*wb_lanes_fn)(const wbv *x, const double *p, double h, wbv *o0, wbv *o1, wbv *o2);
typedef int (*wb_step_fn)(const double **arg, double **res, int *iw, double *w, int mem);
static const wb_lanes_fn wb_lanes_tab[] = {{ {lanes_table} }};
static const wb_step_fn wb_steps_tab[] = {{ {steps_table} }};

/* Parameters of the law restricted to the obstacles near any active lane (all of them without WB_SKIP). */
static int wb_select(const wbv *xv, const int *act, const double *pf, double reach2, double *pk)
{{
    int j, t, l, k = 0;
#if WB_SKIP
    int sel[WB_M + 1];
    for (j = 0; j < WB_M; ++j) {{
        int near = 0;
        for (l = 0; l < 4; ++l) {{
            double dx = xv[0][l] - pf[2 + 2 * j], dy = xv[1][l] - pf[3 + 2 * j];
            if (act[l] && !(dx * dx + dy * dy >= reach2)) near = 1;
        }}
        if (near) sel[k++] = j;
    }}
{pack_selected}
#else
    (void)xv; (void)act; (void)reach2; (void)l; (void)t;
    for (j = 0; j < WB_NP; ++j) pk[j] = pf[j];
#endif
    return k;
}}

/* u, omega of the law at one lane's state (the scalar step with dt = 0). */
static void wb_law_at(const double *x, const double *pf, double reach2, double *u, double *w)
{{
    double pk[WB_NP + 1], xn[NX], zero = 0;
    const double *arg[3];
    double *res[3];
    wbv xv[NX];
    int c, act[4] = {{1, 0, 0, 0}}, k;
    for (c = 0; c < NX; ++c) {{ wbv v = {{x[c], x[c], x[c], x[c]}}; xv[c] = v; }}
    k = wb_select(xv, act, pf, reach2, pk);
    arg[0] = x; arg[1] = pk; arg[2] = &zero;
    res[0] = xn; res[1] = u; res[2] = w;
    wb_steps_tab[k](arg, res, 0, 0, 0);
}}

static void wb_run_block(int i0, int nl, int M, int N, double dt, const double *p, double *X, double tol, double tx,
                         double ty, int n_obs, const double *obs, double r_col, int early_exit, int stride,
                         double *traj, int n_samples, int *status, int *steps, double *t_reach, double *final_d,
                         double *min_clear, double *max_u, double *max_w, double *path)
{{
    wbv xv[NX], xn[NX], uv[1], wv[1];
    double pk[WB_NP + 1], reach2 = 0, tr[4], clear[4], mu[4], mw[4], len[4], dcur[4];
    int act[4], st[4], nst[4], c, j, l, k, kq, nact;
#if WB_SKIP
    double reach = p[WB_IDX_CHI_A] + dt * p[WB_IDX_U_MAX];
    reach2 = reach * reach * 1.00001;
#endif
    for (l = 0; l < 4; ++l) {{
        int src = l < nl ? l : 0;
        for (c = 0; c < NX; ++c) xv[c][l] = X[(size_t)c * M + i0 + src];
        act[l] = l < nl; st[l] = 0; nst[l] = 0; tr[l] = NAN; clear[l] = INFINITY;
        mu[l] = mw[l] = len[l] = 0; dcur[l] = 0;
    }}
    for (k = 0;; ++k) {{
        nact = 0;
        for (l = 0; l < nl; ++l) {{
            double d, chi = INFINITY, x0, x1;
            int last;
            if (!act[l]) continue;
            x0 = xv[0][l]; x1 = xv[1][l];
            d = hypot(x0 - tx, x1 - ty);
            dcur[l] = d;
            if (isnan(tr[l]) && d <= tol) tr[l] = k * dt;
            for (j = 0; j < n_obs; ++j) {{
                double cj = hypot(x0 - obs[2 * j], x1 - obs[2 * j + 1]);
                if (cj < chi) chi = cj;
            }}
            if (chi < clear[l]) clear[l] = chi;
            if (traj && k % stride == 0 && k / stride < n_samples)
                for (c = 0; c < NX; ++c) traj[((size_t)(k / stride) * NX + c) * M + i0 + l] = xv[c][l];
            last = k == N;
            if (early_exit && d <= tol) {{ st[l] = 1; last = 1; }}
            if (early_exit && chi <= r_col) {{ st[l] = 2; last = 1; }}
            if (last) {{
                double xs[NX], u, w;
                for (c = 0; c < NX; ++c) xs[c] = xv[c][l];
                wb_law_at(xs, p, reach2, &u, &w);
                if (fabs(u) > mu[l]) mu[l] = fabs(u);
                if (fabs(w) > mw[l]) mw[l] = fabs(w);
                act[l] = 0;
                nst[l] = k;
            }} else {{
                ++nact;
            }}
        }}
        if (nact == 0) break;
        kq = wb_select(xv, act, p, reach2, pk);
        wb_lanes_tab[kq](xv, pk, dt, xn, uv, wv);
        for (l = 0; l < nl; ++l) {{
            int bad = 0;
            if (!act[l]) continue;
            if (fabs(uv[0][l]) > mu[l]) mu[l] = fabs(uv[0][l]);
            if (fabs(wv[0][l]) > mw[l]) mw[l] = fabs(wv[0][l]);
            for (c = 0; c < NX; ++c) if (!isfinite(xn[c][l])) bad = 1;
            if (bad) {{ st[l] = 3; act[l] = 0; nst[l] = k; continue; }}
            len[l] += hypot(xn[0][l] - xv[0][l], xn[1][l] - xv[1][l]);
            for (c = 0; c < NX; ++c) xv[c][l] = xn[c][l];
        }}
    }}
    for (l = 0; l < nl; ++l) {{
        int i = i0 + l;
        for (c = 0; c < NX; ++c) X[(size_t)c * M + i] = xv[c][l];
        status[i] = st[l]; steps[i] = nst[l]; t_reach[i] = tr[l]; final_d[i] = dcur[l];
        min_clear[i] = n_obs ? clear[l] : NAN; max_u[i] = mu[l]; max_w[i] = mw[l]; path[i] = len[l];
    }}
}}

int wb_batch_run(int M, int N, double dt, const double *P, int p_stride, double *X, double tol, double tx,
                 double ty, int n_obs, const double *obs, double r_col, int early_exit, int stride, double *traj,
                 int n_samples, int *status, int *steps, double *t_reach, double *final_d, double *min_clear,
                 double *max_u, double *max_w, double *path, int n_threads)
{{
    int b, nb = (M + 3) / 4;
    (void)n_threads; (void)p_stride;
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1) num_threads(n_threads)
#endif
    for (b = 0; b < nb; ++b) {{
        int i0 = 4 * b, nl = M - i0 < 4 ? M - i0 : 4;
        wb_run_block(i0, nl, M, N, dt, P, X, tol, tx, ty, n_obs, obs, r_col, early_exit, stride, traj, n_samples,
                     status, steps, t_reach, final_d, min_clear, max_u, max_w, path);
    }}
    return 0;
}}
"""
