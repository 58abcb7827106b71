/* HPIPM's OCP QP solver called directly (not through CasADi's conic): the structures are created
 * once per QP structure, each solve copies the data in and solves.
 *
 * Everything about where a number comes from is decided in Python (wheelbot_cas/mpc/hpipm_direct.py)
 * and passed in as index maps: this file only gathers, clips and calls HPIPM.
 *
 *   dense[i] = fac[i] * in[src[i]][idx[i]]   (src[i] < 0: 0), then, where rowI[i] >= 0, times -1/I
 *            with I = in[2][i_idx[rowI[i]]] (the gap's diagonal block in the QP's A, as CasADi's
 *            interface divides by it);
 *   the bound entries (lg, ug, lbx, ubx, lbu, ubu of every stage) are clipped to [-inf, inf] and,
 *   with use_mask, an entry at or beyond +-inf is masked out of HPIPM's inequalities;
 *   after the solve z[i] = sol[z_map[i]] and
 *   lam[i] = lam_fac[i] * (sol[lam_pos[i]] - sol[lam_neg[i]]) (an index < 0 reads 0), times -1/I
 *   where lam_rowI[i] >= 0.
 *
 * Offsets: off_dense[16 k + j] is where field j of stage k starts in dense (A, B, b, Q, S, R, q, r,
 * C, D, lg, ug, lbx, ubx, lbu, ubu); off_sol[7 k + j] where field j of stage k starts in sol
 * (u, x, pi, lam_lb, lam_ub, lam_lg, lam_ug).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "blasfeo_d_aux.h"
#include "hpipm_d_ocp_qp.h"
#include "hpipm_d_ocp_qp_dim.h"
#include "hpipm_d_ocp_qp_ipm.h"
#include "hpipm_d_ocp_qp_sol.h"

#define WB_NF 16
#define WB_NS 7

typedef struct {
    int N, n_dense, n_sol, n_z, n_lam, n_chk, n_I, use_mask, n_in, nx0e, n_x0d, n_base, loaded;
    int *x0d; /* the dense entries read from stage 0's state bounds (lbx, ubx): the feedback's inputs */
    double *base; /* with nx0e: stage 0's b, r, lg, ug as loaded, before x0's elimination */
    int *nx, *nu, *nbx, *nbu, *ng, *ns, *idxbx, *idxbu, *off_dense, *off_sol;
    int *src, *idx, *rowI, *i_idx, *z_map, *lam_pos, *lam_neg, *lam_rowI, *chk_src, *chk_idx;
    double *fac, *lam_fac, *dense, *mask, *sol, *Ivals, inf;
    double **p[WB_NF], **ps[WB_NS], **mp[6];
    int **hidxbx, **hidxbu, **hnull_i;
    double **hnull;
    void *dim_mem, *qp_mem, *sol_mem, *arg_mem, *ws_mem;
    struct d_ocp_qp_dim dim;
    struct d_ocp_qp qp;
    struct d_ocp_qp_sol qp_sol;
    struct d_ocp_qp_ipm_arg arg;
    struct d_ocp_qp_ipm_ws ws;
} wb_hpipm;

static int *copy_int(const int *src, int n) {
    int *dst = malloc(sizeof(int) * (size_t)(n > 0 ? n : 1));
    if (dst && n > 0) memcpy(dst, src, sizeof(int) * (size_t)n);
    return dst;
}

static double *copy_double(const double *src, int n) {
    double *dst = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1));
    if (dst && n > 0) memcpy(dst, src, sizeof(double) * (size_t)n);
    return dst;
}

void wb_hpipm_free(wb_hpipm *h) {
    int j;
    if (!h) return;
    free(h->nx); free(h->nu); free(h->nbx); free(h->nbu); free(h->ng); free(h->ns);
    free(h->idxbx); free(h->idxbu); free(h->off_dense); free(h->off_sol);
    free(h->src); free(h->idx); free(h->rowI); free(h->i_idx); free(h->z_map);
    free(h->lam_pos); free(h->lam_neg); free(h->lam_rowI); free(h->chk_src); free(h->chk_idx);
    free(h->x0d); free(h->base);
    free(h->fac); free(h->lam_fac); free(h->dense); free(h->mask); free(h->sol); free(h->Ivals);
    for (j = 0; j < WB_NF; ++j) free(h->p[j]);
    for (j = 0; j < WB_NS; ++j) free(h->ps[j]);
    for (j = 0; j < 6; ++j) free(h->mp[j]);
    free(h->hidxbx); free(h->hidxbu); free(h->hnull_i); free(h->hnull);
    free(h->dim_mem); free(h->qp_mem); free(h->sol_mem); free(h->arg_mem); free(h->ws_mem);
    free(h);
}

/* ints: N, n_dense, n_sol, n_z, n_lam, n_chk, n_I, use_mask, mode, iter_max, warm_start, n_in, ric_alg (< 0: mode's),
 * nbxe0 (stage 0's first nbxe0 state bounds are equalities, HPIPM's idxe), nx0e (> 0: stage 0's fixed state
 * of this size eliminated; after the last stage's fields dense holds its A0, S0, C0 columns, then x0 from lbx and
 * from ubx).
 * tol: res_g, res_b, res_d, res_m, inf.  Returns NULL when out of memory. */
wb_hpipm *wb_hpipm_create(const int *ints, const double *tol, const int *nx, const int *nu, const int *nbx,
                          const int *nbu, const int *ng, const int *idxbx, const int *idxbu, const int *off_dense,
                          const int *off_sol, const int *src, const int *idx, const double *fac, const int *rowI,
                          const int *i_idx, const int *z_map, const int *lam_pos, const int *lam_neg,
                          const double *lam_fac, const int *lam_rowI, const int *chk_src, const int *chk_idx) {
    int k, j, nb_x = 0, nb_u = 0, mode_i, iter_max, warm;
    double r;
    enum hpipm_mode mode;
    wb_hpipm *h = calloc(1, sizeof(wb_hpipm));
    if (!h) return NULL;
    h->N = ints[0]; h->n_dense = ints[1]; h->n_sol = ints[2]; h->n_z = ints[3]; h->n_lam = ints[4];
    h->n_chk = ints[5]; h->n_I = ints[6]; h->use_mask = ints[7]; mode_i = ints[8]; iter_max = ints[9];
    warm = ints[10]; h->n_in = ints[11]; h->nx0e = ints[14]; h->inf = tol[4];
    mode = mode_i == 0 ? SPEED_ABS : mode_i == 1 ? SPEED : mode_i == 2 ? BALANCE : ROBUST;
    for (k = 0; k <= h->N; ++k) { nb_x += nbx[k]; nb_u += nbu[k]; }
    h->nx = copy_int(nx, h->N + 1); h->nu = copy_int(nu, h->N + 1); h->nbx = copy_int(nbx, h->N + 1);
    h->nbu = copy_int(nbu, h->N + 1); h->ng = copy_int(ng, h->N + 1); h->ns = calloc((size_t)h->N + 1, sizeof(int));
    h->idxbx = copy_int(idxbx, nb_x); h->idxbu = copy_int(idxbu, nb_u);
    h->off_dense = copy_int(off_dense, WB_NF * (h->N + 1) + 1); h->off_sol = copy_int(off_sol, WB_NS * (h->N + 1) + 1);
    h->src = copy_int(src, h->n_dense); h->idx = copy_int(idx, h->n_dense); h->fac = copy_double(fac, h->n_dense);
    h->rowI = copy_int(rowI, h->n_dense); h->i_idx = copy_int(i_idx, h->n_I); h->z_map = copy_int(z_map, h->n_z);
    h->lam_pos = copy_int(lam_pos, h->n_lam); h->lam_neg = copy_int(lam_neg, h->n_lam);
    h->lam_fac = copy_double(lam_fac, h->n_lam); h->lam_rowI = copy_int(lam_rowI, h->n_lam);
    h->chk_src = copy_int(chk_src, h->n_chk); h->chk_idx = copy_int(chk_idx, h->n_chk);
    h->dense = calloc((size_t)h->n_dense + 1, sizeof(double));
    h->mask = calloc((size_t)h->n_dense + 1, sizeof(double));
    h->sol = calloc((size_t)h->n_sol + 1, sizeof(double));
    h->Ivals = calloc((size_t)h->n_I + 1, sizeof(double));
    for (j = 0; j < WB_NF; ++j) h->p[j] = calloc((size_t)h->N + 1, sizeof(double *));
    for (j = 0; j < WB_NS; ++j) h->ps[j] = calloc((size_t)h->N + 1, sizeof(double *));
    for (j = 0; j < 6; ++j) h->mp[j] = calloc((size_t)h->N + 1, sizeof(double *));
    h->hidxbx = calloc((size_t)h->N + 1, sizeof(int *)); h->hidxbu = calloc((size_t)h->N + 1, sizeof(int *));
    h->hnull_i = calloc((size_t)h->N + 1, sizeof(int *)); h->hnull = calloc((size_t)h->N + 1, sizeof(double *));
    if (!h->nx || !h->nu || !h->nbx || !h->nbu || !h->ng || !h->ns || !h->idxbx || !h->idxbu || !h->off_dense ||
        !h->off_sol || !h->src || !h->idx || !h->fac || !h->rowI || !h->i_idx || !h->z_map || !h->lam_pos ||
        !h->lam_neg || !h->lam_fac || !h->lam_rowI || !h->chk_src || !h->chk_idx || !h->dense || !h->mask ||
        !h->sol || !h->Ivals || !h->hidxbx || !h->hidxbu || !h->hnull_i || !h->hnull) {
        wb_hpipm_free(h);
        return NULL;
    }
    for (j = 0; j < WB_NF; ++j) if (!h->p[j]) { wb_hpipm_free(h); return NULL; }
    for (j = 0; j < WB_NS; ++j) if (!h->ps[j]) { wb_hpipm_free(h); return NULL; }
    for (j = 0; j < 6; ++j) if (!h->mp[j]) { wb_hpipm_free(h); return NULL; }
    nb_x = nb_u = 0;
    for (k = 0; k <= h->N; ++k) {
        for (j = 0; j < WB_NF; ++j) h->p[j][k] = h->dense + h->off_dense[WB_NF * k + j];
        for (j = 0; j < 6; ++j) h->mp[j][k] = h->mask + h->off_dense[WB_NF * k + 10 + j];
        for (j = 0; j < WB_NS; ++j) h->ps[j][k] = h->sol + h->off_sol[WB_NS * k + j];
        h->hidxbx[k] = h->idxbx + nb_x; nb_x += nbx[k];
        h->hidxbu[k] = h->idxbu + nb_u; nb_u += nbu[k];
    }
    for (j = 0; j < h->n_dense; ++j) h->mask[j] = 1.0;
    { /* the entries of stage 0's state bounds: the columns 0 ... nx0 - 1 of lbx (in[5]) and ubx (in[6]) */
        int nx0 = h->nx0e ? h->nx0e : h->nx[0], n = 0;
        for (j = 0; j < h->n_dense; ++j) n += (h->src[j] == 5 || h->src[j] == 6) && h->idx[j] < nx0;
        h->x0d = malloc(sizeof(int) * (size_t)(n > 0 ? n : 1));
        h->n_base = h->nx0e ? (h->N ? h->nx[1] : 0) + h->nu[0] + 2 * h->ng[0] : 0;
        h->base = malloc(sizeof(double) * (size_t)(h->n_base > 0 ? h->n_base : 1));
        if (!h->x0d || !h->base) { wb_hpipm_free(h); return NULL; }
        for (j = 0; j < h->n_dense; ++j)
            if ((h->src[j] == 5 || h->src[j] == 6) && h->idx[j] < nx0) h->x0d[h->n_x0d++] = j;
    }

    h->dim_mem = malloc(d_ocp_qp_dim_memsize(h->N));
    if (!h->dim_mem) { wb_hpipm_free(h); return NULL; }
    d_ocp_qp_dim_create(h->N, &h->dim, h->dim_mem);
    d_ocp_qp_dim_set_all(h->nx, h->nu, h->nbx, h->nbu, h->ng, h->ns, &h->dim);
    if (ints[13] > 0) d_ocp_qp_dim_set_nbxe(0, ints[13], &h->dim); /* stage 0's first state bounds: equalities */
    h->qp_mem = malloc(d_ocp_qp_memsize(&h->dim));
    h->sol_mem = malloc(d_ocp_qp_sol_memsize(&h->dim));
    h->arg_mem = malloc(d_ocp_qp_ipm_arg_memsize(&h->dim));
    if (!h->qp_mem || !h->sol_mem || !h->arg_mem) { wb_hpipm_free(h); return NULL; }
    d_ocp_qp_create(&h->dim, &h->qp, h->qp_mem);
    for (k = 0; k <= h->N; ++k) {
        if (h->nbx[k]) d_ocp_qp_set_idxbx(k, h->hidxbx[k], &h->qp);
        if (h->nbu[k]) d_ocp_qp_set_idxbu(k, h->hidxbu[k], &h->qp);
    }
    if (ints[13] > 0) {
        int *idxe = malloc(sizeof(int) * (size_t)ints[13]);
        if (!idxe) { wb_hpipm_free(h); return NULL; }
        for (j = 0; j < ints[13]; ++j) idxe[j] = h->nbu[0] + j;  /* within [bu, bx, g] */
        d_ocp_qp_set_idxe(0, idxe, &h->qp);
        free(idxe);
    }
    d_ocp_qp_sol_create(&h->dim, &h->qp_sol, h->sol_mem);
    d_ocp_qp_ipm_arg_create(&h->dim, &h->arg, h->arg_mem);
    d_ocp_qp_ipm_arg_set_default(mode, &h->arg);
    d_ocp_qp_ipm_arg_set_iter_max(&iter_max, &h->arg);
    r = tol[0]; d_ocp_qp_ipm_arg_set_tol_stat(&r, &h->arg);
    r = tol[1]; d_ocp_qp_ipm_arg_set_tol_eq(&r, &h->arg);
    r = tol[2]; d_ocp_qp_ipm_arg_set_tol_ineq(&r, &h->arg);
    r = tol[3]; d_ocp_qp_ipm_arg_set_tol_comp(&r, &h->arg);
    d_ocp_qp_ipm_arg_set_warm_start(&warm, &h->arg);
    if (ints[12] >= 0) {
        int ric_alg = ints[12];
        d_ocp_qp_ipm_arg_set_ric_alg(&ric_alg, &h->arg);
    }
    h->ws_mem = malloc(d_ocp_qp_ipm_ws_memsize(&h->dim, &h->arg));
    if (!h->ws_mem) { wb_hpipm_free(h); return NULL; }
    d_ocp_qp_ipm_ws_create(&h->dim, &h->arg, &h->ws, h->ws_mem);
    return h;
}

/* Clip entry i of dense to [-inf, inf] (its mask 0 where it was beyond, with use_mask). */
static void clip(wb_hpipm *h, int i) {
    double v = h->dense[i], inf = h->inf;
    if (v >= inf || v <= -inf) {
        h->dense[i] = v > 0 ? inf : -inf;
        h->mask[i] = h->use_mask ? 0.0 : 1.0;
    } else {
        h->mask[i] = 1.0;
    }
}

/* Entry i of dense from the bound inputs, as the header says: fac[i] * in[src[i]][idx[i]] (src[i] < 0: 0), then,
 * where rowI[i] >= 0, times -1/I (load and feedback fill dense with it). */
static double dense_value(const wb_hpipm *h, const double *const *in, int i) {
    double v = h->src[i] < 0 ? 0.0 : h->fac[i] * in[h->src[i]][h->idx[i]];
    if (h->rowI[i] >= 0) v *= -1.0 / h->Ivals[h->rowI[i]];
    return v;
}

/* The preparation's part (RTI): every number of the QP except those of stage 0's state bounds is gathered, clipped
 * and set into HPIPM's QP, and the entries undeclared to HPIPM are checked.  in: the n_in arrays of the QP (CasADi's
 * conic inputs h, g, a, lba, uba, lbx, ubx).  Returns 0, or -1 where an entry declared unbounded is finite (then
 * wb_hpipm_feedback returns -1 too, until the next load). */
int wb_hpipm_load(wb_hpipm *h, const double *const *in) {
    int i, k;
    double v, inf = h->inf;
    h->loaded = -1;
    for (i = 0; i < h->n_chk; ++i) {
        v = in[h->chk_src[i]][h->chk_idx[i]];
        if (v > -inf && v < inf) return -1;
    }
    for (i = 0; i < h->n_I; ++i) h->Ivals[i] = in[2][h->i_idx[i]];
    for (i = 0; i < h->n_dense; ++i) h->dense[i] = dense_value(h, in, i);
    for (k = 0; k <= h->N; ++k) {
        int a = h->off_dense[WB_NF * k + 10], b = h->off_dense[WB_NF * k + 16];  /* lg ... ubu of stage k */
        for (i = a; i < b; ++i) clip(h, i);
    }
    if (h->nx0e) { /* stage 0's b, r, lg, ug before the elimination of x0, which the feedback adds */
        int nx1 = h->N ? h->nx[1] : 0, nu0 = h->nu[0], ng0 = h->ng[0];
        memcpy(h->base, h->p[2][0], sizeof(double) * (size_t)nx1);
        memcpy(h->base + nx1, h->p[7][0], sizeof(double) * (size_t)nu0);
        memcpy(h->base + nx1 + nu0, h->p[10][0], sizeof(double) * (size_t)ng0);
        memcpy(h->base + nx1 + nu0 + ng0, h->p[11][0], sizeof(double) * (size_t)ng0);
    }
    for (k = 0; k <= h->N; ++k) {
        if (k < h->N) {
            d_ocp_qp_set_A(k, h->p[0][k], &h->qp);
            d_ocp_qp_set_B(k, h->p[1][k], &h->qp);
            d_ocp_qp_set_b(k, h->p[2][k], &h->qp);
        }
        d_ocp_qp_set_Q(k, h->p[3][k], &h->qp);
        d_ocp_qp_set_S(k, h->p[4][k], &h->qp);
        d_ocp_qp_set_R(k, h->p[5][k], &h->qp);
        d_ocp_qp_set_q(k, h->p[6][k], &h->qp);
        d_ocp_qp_set_r(k, h->p[7][k], &h->qp);
        if (h->ng[k]) {
            d_ocp_qp_set_C(k, h->p[8][k], &h->qp);
            d_ocp_qp_set_D(k, h->p[9][k], &h->qp);
            d_ocp_qp_set_lg(k, h->p[10][k], &h->qp);
            d_ocp_qp_set_ug(k, h->p[11][k], &h->qp);
        }
        if (h->nbx[k]) {
            d_ocp_qp_set_lbx(k, h->p[12][k], &h->qp);
            d_ocp_qp_set_ubx(k, h->p[13][k], &h->qp);
        }
        if (h->nbu[k]) {
            d_ocp_qp_set_lbu(k, h->p[14][k], &h->qp);
            d_ocp_qp_set_ubu(k, h->p[15][k], &h->qp);
        }
    }
    if (h->use_mask) {
        for (k = 0; k <= h->N; ++k) {
            if (h->ng[k]) {
                d_ocp_qp_set_lg_mask(k, h->mp[0][k], &h->qp);
                d_ocp_qp_set_ug_mask(k, h->mp[1][k], &h->qp);
            }
            if (h->nbx[k]) {
                d_ocp_qp_set_lbx_mask(k, h->mp[2][k], &h->qp);
                d_ocp_qp_set_ubx_mask(k, h->mp[3][k], &h->qp);
            }
            if (h->nbu[k]) {
                d_ocp_qp_set_lbu_mask(k, h->mp[4][k], &h->qp);
                d_ocp_qp_set_ubu_mask(k, h->mp[5][k], &h->qp);
            }
        }
    }
    h->loaded = 0;
    return 0;
}

/* The feedback's part (RTI), after wb_hpipm_load of the same QP: stage 0's state bounds read again from in (the
 * measured state; the other numbers as loaded), x0 eliminated where nx0e > 0, solved.  The arithmetic of every
 * number is that of the load-and-solve in one (wb_hpipm_solve).  stats: status, iterations, res_stat, res_eq,
 * res_ineq, res_comp.  Returns 0 after a solve (HPIPM's status in stats[0]), -1 where the load found an entry
 * declared unbounded finite (or no QP was loaded), -2 where an eliminated x0 is not fixed (lbx != ubx). */
int wb_hpipm_feedback(wb_hpipm *h, const double *const *in, double *z, double *lam, double *stats) {
    int i, j, st, it, n;
    double v;
    if (h->loaded) return -1;
    for (n = 0; n < h->n_x0d; ++n) {
        i = h->x0d[n];
        h->dense[i] = dense_value(h, in, i);
        if (i >= h->off_dense[10] && i < h->off_dense[16]) clip(h, i);  /* within stage 0's lg ... ubu */
    }
    if (h->nx0e) { /* x0 fixed: b0 += A0 x0, r0 += S0 x0, lg0 -= C0 x0, ug0 -= C0 x0 */
        int nx0 = h->nx0e, nx1 = h->N ? h->nx[1] : 0, nu0 = h->nu[0], ng0 = h->ng[0];
        const double *A0 = h->dense + h->off_dense[WB_NF * (h->N + 1)], *S0 = A0 + nx1 * nx0, *C0 = S0 + nu0 * nx0;
        const double *xl = C0 + ng0 * nx0, *xu = xl + nx0;
        for (j = 0; j < nx0; ++j) if (xl[j] != xu[j]) return -2;
        memcpy(h->p[2][0], h->base, sizeof(double) * (size_t)nx1);
        memcpy(h->p[7][0], h->base + nx1, sizeof(double) * (size_t)nu0);
        memcpy(h->p[10][0], h->base + nx1 + nu0, sizeof(double) * (size_t)ng0);
        memcpy(h->p[11][0], h->base + nx1 + nu0 + ng0, sizeof(double) * (size_t)ng0);
        for (j = 0; j < nx0; ++j) {
            for (i = 0; i < nx1; ++i) h->p[2][0][i] += A0[i + j * nx1] * xl[j];
            for (i = 0; i < nu0; ++i) h->p[7][0][i] += S0[i + j * nu0] * xl[j];
            for (i = 0; i < ng0; ++i) {
                h->p[10][0][i] -= C0[i + j * ng0] * xl[j];
                h->p[11][0][i] -= C0[i + j * ng0] * xl[j];
            }
        }
        if (h->N) d_ocp_qp_set_b(0, h->p[2][0], &h->qp);
        d_ocp_qp_set_r(0, h->p[7][0], &h->qp);
        if (h->ng[0]) {
            d_ocp_qp_set_lg(0, h->p[10][0], &h->qp);
            d_ocp_qp_set_ug(0, h->p[11][0], &h->qp);
        }
    }
    if (h->nbx[0]) {
        d_ocp_qp_set_lbx(0, h->p[12][0], &h->qp);
        d_ocp_qp_set_ubx(0, h->p[13][0], &h->qp);
        if (h->use_mask) {
            d_ocp_qp_set_lbx_mask(0, h->mp[2][0], &h->qp);
            d_ocp_qp_set_ubx_mask(0, h->mp[3][0], &h->qp);
        }
    }
    d_ocp_qp_ipm_solve(&h->qp, &h->qp_sol, &h->arg, &h->ws);
    d_ocp_qp_ipm_get_status(&h->ws, &st);
    d_ocp_qp_ipm_get_iter(&h->ws, &it);
    stats[0] = st;
    stats[1] = it;
    d_ocp_qp_ipm_get_max_res_stat(&h->ws, stats + 2);
    d_ocp_qp_ipm_get_max_res_eq(&h->ws, stats + 3);
    d_ocp_qp_ipm_get_max_res_ineq(&h->ws, stats + 4);
    d_ocp_qp_ipm_get_max_res_comp(&h->ws, stats + 5);
    d_ocp_qp_sol_get_all(&h->qp_sol, h->ps[0], h->ps[1], h->hnull, h->hnull, h->ps[2], h->ps[3], h->ps[4], h->ps[5],
                         h->ps[6], h->hnull, h->hnull);
    for (i = 0; i < h->n_z; ++i) z[i] = h->sol[h->z_map[i]];
    if (h->nx0e) {
        const double *xl = h->dense + h->off_dense[WB_NF * (h->N + 1)] +
                           (size_t)h->nx0e * ((h->N ? h->nx[1] : 0) + h->nu[0] + h->ng[0]);
        for (i = 0; i < h->nx0e; ++i) z[i] = xl[i];  /* stage 0 starts the variables */
    }
    for (i = 0; i < h->n_lam; ++i) {
        v = (h->lam_pos[i] < 0 ? 0.0 : h->sol[h->lam_pos[i]]) - (h->lam_neg[i] < 0 ? 0.0 : h->sol[h->lam_neg[i]]);
        v *= h->lam_fac[i];
        if (h->lam_rowI[i] >= 0) v *= -1.0 / h->Ivals[h->lam_rowI[i]];
        lam[i] = v;
    }
    return 0;
}

/* Load and solve in one: wb_hpipm_load, then wb_hpipm_feedback (returns theirs). */
int wb_hpipm_solve(wb_hpipm *h, const double *const *in, double *z, double *lam, double *stats) {
    int code = wb_hpipm_load(h, in);
    return code ? code : wb_hpipm_feedback(h, in, z, lam, stats);
}

/* The dual warm start of the next solve (HPIPM's warm_start = 2): the primal guess the zero step, and
 * stage k's multipliers and slacks those of stage src[k] of the last solution (src[k] < 0 or of another
 * size: stage k's own), floored at lam_min and t_min. */
void wb_hpipm_shift(wb_hpipm *h, const int *src, double lam_min, double t_min) {
    int k, i, s, nk, ns_;
    struct d_ocp_qp_sol *sol = &h->qp_sol;
    for (k = 0; k <= h->N; ++k) {
        s = src[k];
        nk = 2 * (h->nbx[k] + h->nbu[k] + h->ng[k]);
        if (s >= 0 && s <= h->N && s != k && 2 * (h->nbx[s] + h->nbu[s] + h->ng[s]) == nk &&
            h->nbx[s] == h->nbx[k] && h->ng[s] == h->ng[k]) {
            blasfeo_dveccp(nk, sol->lam + s, 0, sol->lam + k, 0);
            blasfeo_dveccp(nk, sol->t + s, 0, sol->t + k, 0);
            if (k < h->N && s < h->N && h->nx[s + 1] == h->nx[k + 1])
                blasfeo_dveccp(h->nx[k + 1], sol->pi + s, 0, sol->pi + k, 0);
        }
    }
    for (k = 0; k <= h->N; ++k) {
        nk = 2 * (h->nbx[k] + h->nbu[k] + h->ng[k]);
        ns_ = h->nu[k] + h->nx[k];
        for (i = 0; i < ns_; ++i) BLASFEO_DVECEL(sol->ux + k, i) = 0.0;
        for (i = 0; i < nk; ++i) {
            if (BLASFEO_DVECEL(sol->lam + k, i) < lam_min) BLASFEO_DVECEL(sol->lam + k, i) = lam_min;
            if (BLASFEO_DVECEL(sol->t + k, i) < t_min) BLASFEO_DVECEL(sol->t + k, i) = t_min;
        }
    }
}

/* HPIPM's warm_start of the next solves (0 none, 1 primal guess, 2 primal and dual). */
void wb_hpipm_set_warm_start(wb_hpipm *h, int warm) { d_ocp_qp_ipm_arg_set_warm_start(&warm, &h->arg); }
