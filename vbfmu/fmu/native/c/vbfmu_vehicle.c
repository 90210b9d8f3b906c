/* vbfmu native FMUs: the linear vehicle unit (models/vbfmu_linear_vehicle.py).
 *
 *   M u'' + (C + S^T c S) u' + (K + S^T k S) u = S^T (k w(tau) + c wd(tau))
 *
 * with every ground input inside a step reconstructed as value + rate tau + rate2 tau^2/2;
 * the step is the exact matrix-exponential discretization for such inputs (the first
 * 2 nv rows of expm of the augmented matrix, cached per step length). Inputs not set again
 * continue along their polynomial. An impulse_j set to a new non-zero value after
 * initialization acts at once, when it is set (vbfmu.fmu.core.vehicle.VehicleModel
 * .set_inputs): the velocities jump by M^-1 e_dj impulse_j and the outputs read next
 * show it. The matrices are checked as vbfmu.physics.vehicle.check_vehicle_matrices
 * does, with its words.
 * Outputs F, der_F, u, u' are one affine map of [u; u'; w; wd; der_w; der_wd]:
 *
 *   F     = preload + [gravity] weight - k (S u - w) - c (S u' - wd)
 *   u''   = M^-1 (-Kt u - Ct u' + S^T (k w + c wd))
 *   der_F = -k (S u' - der_w) - c (S u'' - der_wd)
 *
 * State: z = [u; u'] (2 nv) and the impulses already applied (nc).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "vbfmu_runtime.h"

#define VCACHE 64   /* propagators kept (master steps t_k+1 - t_k differ in the last bits) */

typedef struct {
    double h;
    double *PG;     /* m x N: z(h) = PG [z; p0; p1; p2] */
} vprop_t;

typedef struct {
    int nv, nc, m, N, ncol;   /* m = 2 nv, N = m + 6 nc, ncol = m + 4 nc */
    double *M, *Ci, *Ki, *off, *k, *c, *pre, *grav;
    double *Ct, *Kt, *Minv, *A, *B, *jump, *wts;
    double *U;      /* nv x ncol: u'' = U [z; w; wd; der_w; der_wd] */
    double *Y;      /* 2 nc x ncol: [F; der_F] = Y [...] + y0 */
    double *y0;
    vprop_t cache[VCACHE];
    int ncache, next, last;
    double *aug, *E, *lu, *zin, *tmp, *dscr;
    long double *work;   /* expm and solves: 8 N^2 (>= 2 nv^2 + nv) */
    int *ipiv;
} vehicle_t;

#define VD(S) ((const vb_vehicle_data_t *)(S)->model->unit)

static int v_nstate(const vb_model_t *m)
{
    const vb_vehicle_data_t *d = (const vb_vehicle_data_t *)m->unit;
    return 2 * d->nv + d->nc;
}

static int v_create(vb_instance_t *S)
{
    const vb_vehicle_data_t *d = VD(S);
    vehicle_t *V = (vehicle_t *)vb_calloc(S, 1, sizeof(vehicle_t));
    int nv = d->nv, nc = d->nc, i, N;
    size_t nn;
    if (!V) return 1;
    S->work = V;
    V->nv = nv;
    V->nc = nc;
    V->m = 2 * nv;
    V->N = N = V->m + 6 * nc;
    V->ncol = V->m + 4 * nc;
    nn = (size_t)nv * nv;
#define ALLOC(p, n)                                                                        \
    do {                                                                                   \
        V->p = (double *)vb_calloc(S, (size_t)(n), sizeof(double));                        \
        if (!V->p) return 1;                                                               \
    } while (0)
    ALLOC(M, nn);
    ALLOC(Ci, nn);
    ALLOC(Ki, nn);
    ALLOC(Ct, nn);
    ALLOC(Kt, nn);
    ALLOC(Minv, nn);
    ALLOC(lu, nn + 1);
    ALLOC(off, nc);
    ALLOC(k, nc);
    ALLOC(c, nc);
    ALLOC(pre, nc);
    ALLOC(wts, nc);
    ALLOC(grav, nv);
    ALLOC(A, (size_t)V->m * V->m);
    ALLOC(B, (size_t)V->m * 2 * nc);
    ALLOC(jump, (size_t)nv * nc);
    ALLOC(U, (size_t)nv * V->ncol);
    ALLOC(Y, (size_t)2 * nc * V->ncol);
    ALLOC(y0, 2 * nc);
    ALLOC(aug, (size_t)N * N);
    ALLOC(E, (size_t)N * N);
    V->work = (long double *)vb_calloc(S, (size_t)8 * N * N + 2 * nn + (size_t)nv + 1,
                                       sizeof(long double));
    if (!V->work) return 1;
    ALLOC(zin, N);
    ALLOC(tmp, 6 * (size_t)nv + 1);
    ALLOC(dscr, (size_t)V->ncol + 5 * (size_t)nv + 2 * (size_t)nc + 1);
    for (i = 0; i < VCACHE; i++) ALLOC(cache[i].PG, (size_t)V->m * N);
#undef ALLOC
    V->ipiv = (int *)vb_calloc(S, (size_t)N + 1, sizeof(int));
    return V->ipiv == NULL;
}

static void v_destroy(vb_instance_t *S)
{
    vehicle_t *V = (vehicle_t *)S->work;
    int i;
    if (!V) return;
    vb_free(S, V->M);
    vb_free(S, V->Ci);
    vb_free(S, V->Ki);
    vb_free(S, V->Ct);
    vb_free(S, V->Kt);
    vb_free(S, V->Minv);
    vb_free(S, V->lu);
    vb_free(S, V->off);
    vb_free(S, V->k);
    vb_free(S, V->c);
    vb_free(S, V->pre);
    vb_free(S, V->wts);
    vb_free(S, V->grav);
    vb_free(S, V->A);
    vb_free(S, V->B);
    vb_free(S, V->jump);
    vb_free(S, V->U);
    vb_free(S, V->Y);
    vb_free(S, V->y0);
    vb_free(S, V->aug);
    vb_free(S, V->E);
    vb_free(S, V->work);
    vb_free(S, V->zin);
    vb_free(S, V->tmp);
    vb_free(S, V->dscr);
    for (i = 0; i < VCACHE; i++) vb_free(S, V->cache[i].PG);
    vb_free(S, V->ipiv);
    vb_free(S, V);
    S->work = NULL;
}

/* check_symmetric: the largest |a_ij - a_ji| against rtol max|a| (names the first) */
static int check_symmetric(vb_instance_t *S, const char *who, const char *key, int n,
                           const double *A)
{
    double scale = 2.2250738585072014e-308, big = -1.0;
    int i, j, bi = 0, bj = 0;
    for (i = 0; i < n * n; i++)
        if (fabs(A[i]) > scale) scale = fabs(A[i]);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            const double d = fabs(A[(size_t)i * n + j] - A[(size_t)j * n + i]);
            if (d > big) {
                big = d;
                bi = i;
                bj = j;
            }
        }
    if (big > 1e-9 * scale) {
        char a[64], b[64];
        vb_g(A[(size_t)bi * n + bj], a, sizeof a);
        vb_g(A[(size_t)bj * n + bi], b, sizeof b);
        vb_fail(S, "%s: %s must be symmetric: %s[%d][%d] = %s but %s[%d][%d] = %s", who, key,
                key, bi, bj, a, key, bj, bi, b);
        return 1;
    }
    return 0;
}

/* check_definite: the smallest eigenvalue against rtol max|eigenvalue| */
static int check_definite(vb_instance_t *S, const char *who, const char *key, int n,
                          const double *A, int strict, double *ev, double *work)
{
    double scale = 2.2250738585072014e-308, lo;
    int i;
    char val[64];
    vb_symmetric_eigenvalues(n, A, ev, work);
    lo = ev[0];
    for (i = 0; i < n; i++) {
        if (fabs(ev[i]) > scale) scale = fabs(ev[i]);
        if (ev[i] < lo) lo = ev[i];
    }
    vb_g(lo, val, sizeof val);
    if (strict && !(lo > 1e-10 * scale)) {
        vb_fail(S, "%s: %s must be positive definite: smallest eigenvalue %s", who, key, val);
        return 1;
    }
    if (!strict && lo < -1e-10 * scale) {
        vb_fail(S, "%s: %s must be positive semidefinite: smallest eigenvalue %s", who, key,
                val);
        return 1;
    }
    return 0;
}

/* vbfmu.physics.vehicle.check_vehicle_matrices, what the physics of every vehicle needs */
static int check_vehicle(vb_instance_t *S)
{
    const vb_vehicle_data_t *d = VD(S);
    vehicle_t *V = (vehicle_t *)S->work;
    const int nv = V->nv, nc = V->nc;
    const size_t nn = (size_t)nv * nv;
    const char *keys[3] = {"M", "C", "K"};
    const double *mats[3];
    char who[256];
    double *ev = V->tmp, *work = V->Minv, big = 1.0, lo;
    int i, j, m;
    snprintf(who, sizeof who, "vehicle %s", d->type_name);
    for (j = 0; j < nc; j++) {
        if (!(isfinite(V->off[j]) && isfinite(V->k[j]) && isfinite(V->c[j]) &&
              isfinite(V->pre[j]))) {
            vb_fail(S, "%s: contact '%s': offset, k, c, preload must be finite", who,
                    d->contact_names[j]);
            return 1;
        }
        if (V->k[j] < 0 || V->c[j] < 0) {
            char a[64], b[64];
            vb_g(V->k[j], a, sizeof a);
            vb_g(V->c[j], b, sizeof b);
            vb_fail(S, "%s: contact '%s': tire k and c must be >= 0, got k = %s, c = %s", who,
                    d->contact_names[j], a, b);
            return 1;
        }
    }
    if (nv == 0) return 0;
    mats[0] = V->M, mats[1] = V->Ci, mats[2] = V->Ki;
    for (m = 0; m < 3; m++)
        for (i = 0; i < (int)nn; i++)
            if (!isfinite(mats[m][i])) {
                vb_fail(S, "%s: %s must hold finite numbers", who, keys[m]);
                return 1;
            }
    for (m = 0; m < 3; m++)
        if (check_symmetric(S, who, keys[m], nv, mats[m])) return 1;
    for (m = 0; m < 3; m++)
        if (check_definite(S, who, keys[m], nv, mats[m], m == 0, ev, work)) return 1;
    /* K plus the tire springs singular (numpy's matrix_rank: a singular value <= tol) */
    for (i = 0; i < (int)nn; i++)
        if (fabs(V->Kt[i]) > big) big = fabs(V->Kt[i]);
    vb_symmetric_eigenvalues(nv, V->Kt, ev, work);
    lo = fabs(ev[0]);
    for (i = 1; i < nv; i++)
        if (fabs(ev[i]) < lo) lo = fabs(ev[i]);
    if (!(lo > 1e-12 * big)) {
        vb_fail(S, "%s: K plus the tire springs is singular: the vehicle has a free "
                   "rigid-body motion on rigid ground (add tire springs or suspension "
                   "stiffness)", who);
        return 1;
    }
    return 0;
}

static int v_setup(vb_instance_t *S)
{
    const vb_vehicle_data_t *d = VD(S);
    vehicle_t *V = (vehicle_t *)S->work;
    const int nv = V->nv, nc = V->nc, m = V->m, ncol = V->ncol;
    const size_t nn = (size_t)nv * nv;
    const int gravity = S->par[d->nphys + 2] != 0.0;
    double *tire_c = V->tmp, *tire_k = V->tmp + nv;
    int i, j, l, r;

    memset(V->M, 0, sizeof(double) * nn);
    memset(V->Ci, 0, sizeof(double) * nn);
    memset(V->Ki, 0, sizeof(double) * nn);
    memset(V->grav, 0, sizeof(double) * (size_t)nv);
    for (j = 0; j < nc; j++) V->off[j] = V->k[j] = V->c[j] = V->pre[j] = 0.0;
    d->matrices(S->par, V->M, V->Ci, V->Ki, V->off, V->k, V->c, V->pre, V->grav);
    /* rigid-ground matrices: internal plus the tires (S^T diag(k) S summed per DOF first) */
    for (i = 0; i < nv; i++) tire_c[i] = tire_k[i] = 0.0;
    for (j = 0; j < nc; j++)
        if (d->contact_dof[j] >= 0) {
            tire_c[d->contact_dof[j]] += V->c[j];
            tire_k[d->contact_dof[j]] += V->k[j];
        }
    memcpy(V->Ct, V->Ci, sizeof(double) * nn);
    memcpy(V->Kt, V->Ki, sizeof(double) * nn);
    for (i = 0; i < nv; i++) {
        V->Ct[(size_t)i * nv + i] += tire_c[i];
        V->Kt[(size_t)i * nv + i] += tire_k[i];
    }
    if (check_vehicle(S)) return 1;
    if (nv > 0 && vb_inverse(nv, V->M, V->Minv, V->work, V->ipiv)) {
        vb_fail(S, "Singular matrix");
        return 1;
    }
    /* A = [[0, I], [-M^-1 Kt, -M^-1 Ct]] */
    memset(V->A, 0, sizeof(double) * (size_t)m * m);
    for (i = 0; i < nv; i++) {
        V->A[(size_t)i * m + nv + i] = 1.0;
        for (l = 0; l < nv; l++) {
            double sk = 0.0, sc = 0.0;
            for (r = 0; r < nv; r++) {
                sk += -V->Minv[(size_t)i * nv + r] * V->Kt[(size_t)r * nv + l];
                sc += -V->Minv[(size_t)i * nv + r] * V->Ct[(size_t)r * nv + l];
            }
            V->A[(size_t)(nv + i) * m + l] = sk;
            V->A[(size_t)(nv + i) * m + nv + l] = sc;
        }
    }
    /* B = [0; M^-1 S^T diag(k), M^-1 S^T diag(c)], jump = M^-1 S^T */
    memset(V->B, 0, sizeof(double) * (size_t)m * 2 * nc);
    memset(V->jump, 0, sizeof(double) * (size_t)nv * nc);
    for (j = 0; j < nc; j++) {
        const int dj = d->contact_dof[j];
        if (dj < 0) continue;
        for (i = 0; i < nv; i++) {
            const double mi = V->Minv[(size_t)i * nv + dj];
            V->B[(size_t)(nv + i) * 2 * nc + j] = mi * V->k[j];
            V->B[(size_t)(nv + i) * 2 * nc + nc + j] = mi * V->c[j];
            V->jump[(size_t)i * nc + j] = mi;
        }
    }
    /* static weight shares: Kt u_s = gravity_load, weight_j = -k_j u_s[d_j] */
    for (j = 0; j < nc; j++) V->wts[j] = 0.0;
    if (nv > 0) {
        double *us = V->tmp + 2 * nv;
        memcpy(us, V->grav, sizeof(double) * (size_t)nv);
        if (vb_solve(nv, V->Kt, us, 1, V->work, V->ipiv)) {
            vb_fail(S, "Singular matrix");
            return 1;
        }
        for (j = 0; j < nc; j++)
            V->wts[j] = -V->k[j] * (d->contact_dof[j] >= 0 ? us[d->contact_dof[j]] : 0.0);
    }
    /* the output map */
    memset(V->U, 0, sizeof(double) * (size_t)nv * ncol);
    for (i = 0; i < nv; i++) {
        for (l = 0; l < nv; l++) {
            V->U[(size_t)i * ncol + l] = V->A[(size_t)(nv + i) * m + l];
            V->U[(size_t)i * ncol + nv + l] = V->A[(size_t)(nv + i) * m + nv + l];
        }
        for (j = 0; j < nc; j++) {
            V->U[(size_t)i * ncol + m + j] = V->B[(size_t)(nv + i) * 2 * nc + j];
            V->U[(size_t)i * ncol + m + nc + j] = V->B[(size_t)(nv + i) * 2 * nc + nc + j];
        }
    }
    memset(V->Y, 0, sizeof(double) * (size_t)2 * nc * ncol);
    for (j = 0; j < nc; j++) {
        const int dj = d->contact_dof[j];
        double *F = V->Y + (size_t)j * ncol, *dF = V->Y + (size_t)(nc + j) * ncol;
        if (dj >= 0) {
            F[dj] = -V->k[j];
            F[nv + dj] = -V->c[j];
            for (l = 0; l < ncol; l++) dF[l] = -V->c[j] * V->U[(size_t)dj * ncol + l];
            dF[nv + dj] -= V->k[j];
        }
        F[m + j] = V->k[j];
        F[m + nc + j] = V->c[j];
        dF[m + 2 * nc + j] += V->k[j];
        dF[m + 3 * nc + j] += V->c[j];
        V->y0[j] = V->pre[j] + (gravity ? V->wts[j] : 0.0);
        V->y0[nc + j] = 0.0;
    }
    V->ncache = V->next = V->last = 0;
    return 0;
}

static void v_init_state(vb_instance_t *S)
{
    const vb_vehicle_data_t *d = VD(S);
    const int nv = d->nv, p0 = d->nphys + 3;
    int i;
    for (i = 0; i < nv; i++) {
        S->st[i] = S->par[p0 + i];
        S->st[nv + i] = S->par[p0 + nv + i];
    }
    /* impulses set before initialization are not applied */
    for (i = 0; i < d->nc; i++) S->st[2 * nv + i] = S->in[6 * d->nc + i];
}

/* (Phi, G0, G1, G2) of one step h, cached */
static const double *propagator(vb_instance_t *S, double h)
{
    vehicle_t *V = (vehicle_t *)S->work;
    vprop_t *e;
    int i, rc;
    if (V->ncache > 0 && V->cache[V->last].h == h) return V->cache[V->last].PG;
    for (i = 0; i < V->ncache; i++)
        if (V->cache[i].h == h) {
            V->last = i;
            return V->cache[i].PG;
        }
    e = &V->cache[V->next];
    rc = vb_poly_input_propagator(V->m, 2 * V->nc, 2, V->A, V->B, h, e->PG, V->aug, V->E,
                                  V->work, V->ipiv);
    if (rc) {
        vb_fail(S, rc < 0 ? "expm: matrix has non-finite entries" : "Singular matrix");
        return NULL;
    }
    e->h = h;
    V->last = V->next;
    V->next = (V->next + 1) % VCACHE;
    if (V->ncache < VCACHE) V->ncache++;
    return e->PG;
}

static int v_step(vb_instance_t *S, double h)
{
    vehicle_t *V = (vehicle_t *)S->work;
    const int nc = V->nc, m = V->m, N = V->N;
    double *z = S->st, *in = S->in, *zin = V->zin;
    double *zn = V->tmp;   /* 6 nv >= m doubles */
    int i, j;
    if (m > 0) {
        const double *PG = propagator(S, h);
        if (!PG) return 1;
        memcpy(zin, z, sizeof(double) * (size_t)m);
        memcpy(zin + m, in, sizeof(double) * 6 * (size_t)nc);
        for (i = 0; i < m; i++) {
            double s = 0.0;
            const double *row = PG + (size_t)i * N;
            for (j = 0; j < N; j++) s += row[j] * zin[j];
            zn[i] = s;
        }
        memcpy(z, zn, sizeof(double) * (size_t)m);
    }
    /* inputs not set again continue along their polynomial */
    for (j = 0; j < 2 * nc; j++) {
        const double p0 = in[j], p1 = in[2 * nc + j], p2 = in[4 * nc + j];
        in[j] = p0 + h * p1 + 0.5 * h * h * p2;
        in[2 * nc + j] = p1 + h * p2;
    }
    return 0;
}

/* an impulse set to a new non-zero value acts at once: u' += M^-1 S^T impulse */
static int v_inputs_set(vb_instance_t *S, int hi)
{
    vehicle_t *V = (vehicle_t *)S->work;
    const int nv = V->nv, nc = V->nc;
    const double *imp = S->in + 6 * nc;
    double *seen = S->st + 2 * nv;
    int i, j, changed = 0, fresh = 0;
    if (hi < 6 * nc) return 0;   /* no impulse input among those set */
    for (j = 0; j < nc; j++)
        if (imp[j] != seen[j]) {
            changed = 1;
            if (imp[j] != 0.0) fresh = 1;
        }
    if (!changed) return 0;
    if (fresh)
        for (i = 0; i < nv; i++) {
            double s = 0.0;
            for (j = 0; j < nc; j++) {
                const int now = imp[j] != seen[j] && imp[j] != 0.0;
                s += V->jump[(size_t)i * nc + j] * (now ? imp[j] : 0.0);
            }
            S->st[nv + i] += s;
        }
    memcpy(seen, imp, sizeof(double) * (size_t)nc);
    return 1;
}

static void v_outputs(vb_instance_t *S)
{
    const vb_vehicle_data_t *d = VD(S);
    vehicle_t *V = (vehicle_t *)S->work;
    const int nv = V->nv, nc = V->nc, m = V->m, ncol = V->ncol;
    const double *z = S->st, speed = S->par[d->nphys], x0 = S->par[d->nphys + 1];
    const double st = speed * S->core.t;
    double *y = V->zin, *out = S->out;
    int r, l, j;
    memcpy(y, z, sizeof(double) * (size_t)m);
    memcpy(y + m, S->in, sizeof(double) * 4 * (size_t)nc);
    for (r = 0; r < 2 * nc; r++) {
        const double *row = V->Y + (size_t)r * ncol;
        double s = 0.0;
        for (l = 0; l < ncol; l++) s += row[l] * y[l];
        out[2 * nc + r] = s + V->y0[r];
    }
    for (l = 0; l < m; l++) out[4 * nc + l] = z[l];
    for (j = 0; j < nc; j++) {
        out[j] = x0 + V->off[j] + st;
        out[nc + j] = speed;
    }
    (void)nv;
}

/* u_next = M^-1 (-Kt u0 - Ct u1 + S^T (k g + c gd)) */
static void accel(const vb_vehicle_data_t *d, const vehicle_t *V, const double *u0,
                  const double *u1, const double *g, const double *gd, double *f,
                  double *u_next)
{
    const int nv = V->nv, nc = V->nc;
    int i, r, j;
    for (i = 0; i < nv; i++) {
        double s = 0.0;
        for (r = 0; r < nv; r++)
            s += -V->Kt[(size_t)i * nv + r] * u0[r] - V->Ct[(size_t)i * nv + r] * u1[r];
        for (j = 0; j < nc; j++)
            if (d->contact_dof[j] == i) s += V->k[j] * g[j] + V->c[j] * gd[j];
        f[i] = s;
    }
    for (i = 0; i < nv; i++) {
        double s = 0.0;
        for (r = 0; r < nv; r++) s += V->Minv[(size_t)i * nv + r] * f[r];
        u_next[i] = s;
    }
}

static int v_output_derivative(vb_instance_t *S, int slot, int order, double *value)
{
    const vb_vehicle_data_t *d = VD(S);
    const vehicle_t *V = (const vehicle_t *)S->work;
    const int nv = V->nv, nc = V->nc, ncol = V->ncol;
    const double *z = S->st, *in = S->snap;
    double *y = V->dscr, *u2 = y + ncol, *u3 = u2 + nv, *u4 = u3 + nv, *f = u4 + nv;
    double *zero = f + nv;   /* nc zeros: the inputs' third rates */
    int i, l;
    for (i = 0; i < nc; i++) zero[i] = 0.0;
    if (slot < nc) {                 /* x_j */
        *value = order == 1 ? S->par[d->nphys] : 0.0;
        return 0;
    }
    if (slot < 2 * nc) {             /* v_j: constant speed */
        *value = 0.0;
        return 0;
    }
    if (slot < 3 * nc && order == 1) {   /* F_j: its rate is the output der_F_j */
        *value = S->out[slot + nc];
        return 0;
    }
    /* u'' from the output map (as der_F), u''' and u'''' from the equations of motion with
     * the input polynomials (w, der_w, der2_w; their third rates are 0) */
    memcpy(y, z, sizeof(double) * 2 * (size_t)nv);
    memcpy(y + 2 * nv, in, sizeof(double) * 4 * (size_t)nc);
    for (i = 0; i < nv; i++) {
        double s = 0.0;
        for (l = 0; l < ncol; l++) s += V->U[(size_t)i * ncol + l] * y[l];
        u2[i] = s;
    }
    accel(d, V, z + nv, u2, in + 2 * nc, in + 3 * nc, f, u3);
    accel(d, V, u2, u3, in + 4 * nc, in + 5 * nc, f, u4);
    if (slot < 4 * nc) {             /* F_j (order 2) or der_F_j (orders 1, 2) */
        const int j = slot < 3 * nc ? slot - 2 * nc : slot - 3 * nc;
        const int k = (slot < 3 * nc ? 0 : 1) + order;   /* derivative of F_j wanted */
        const int dj = d->contact_dof[j];
        const double *a = k == 2 ? u2 : u3, *b = k == 2 ? u3 : u4;
        const double *g = k == 2 ? in + 4 * nc : zero, *gd = k == 2 ? in + 5 * nc : zero;
        const double sa = dj >= 0 ? a[dj] : 0.0, sb = dj >= 0 ? b[dj] : 0.0;
        *value = -V->k[j] * (sa - g[j]) - V->c[j] * (sb - gd[j]);
        return 0;
    }
    if (slot < 4 * nc + nv) {        /* <dof> */
        i = slot - 4 * nc;
        *value = order == 1 ? S->out[slot + nv] : u2[i];
        return 0;
    }
    i = slot - 4 * nc - nv;          /* <dof>_dot */
    *value = order == 1 ? u2[i] : u3[i];
    return 0;
}

const vb_unit_ops_t vb_vehicle_ops = {
    1, v_nstate, v_create, v_destroy, v_setup, v_init_state, v_step, v_outputs,
    v_inputs_set, v_output_derivative};
