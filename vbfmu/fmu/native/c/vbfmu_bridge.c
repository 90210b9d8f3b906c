/* vbfmu native FMUs: the Euler-Bernoulli bridge unit (models/vbfmu_bridge.py).
 *
 * w(x, t) = phi(x) q(t) by assumed modes; contacts enter through the generalized force
 * Q(tau) = -sum_j phi(x_j(tau))^T F_j(tau), x_j(tau) = x_j + v_j tau,
 * F_j(tau) = F_j + der_F_j tau + der2_F_j tau^2 / 2. In the mass-normalized modes
 * (q = V eta, V^T M V = I; modal damping zeta keeps them uncoupled) each mode is stepped
 * exactly for a modal force that is quadratic over a substep, through its samples at
 * 0, hs/2 and hs. Substeps split where a contact enters or leaves the span and keep the
 * fastest basis wave under SUBSTEP_PHASE rad per substep.
 *
 * Bases: clamped-clamped/cosine (the seed's 1 - cos(2 k pi x / L); its modal matrix is
 * dense: the normalized eigenpairs come from the table in model.c, scaled here by rho,
 * EI, L), clamped-clamped/eigen (exact beam eigenfunctions in the bounded form of
 * vbfmu.physics.basis.ClampedEigenBasis, eigenvalues by Newton as beam_eigenvalues) and
 * simply-supported/sine (= /eigen). For the two eigenfunction bases V is diagonal and a
 * step costs O(n nc); for the cosine basis O(n^2).
 *
 * No output depends directly on an input: the outputs are computed at the end of each
 * step from the state and the inputs advanced along their polynomials.
 * State: eta = [eta_1, eta_1', eta_2, eta_2', ...] (2 n).
 */
#include <math.h>
#include <string.h>

#include "vbfmu_runtime.h"

/* largest phase [rad] the fastest basis function moves under a contact in one substep */
#define SUBSTEP_PHASE 0.05
#define PI 3.141592653589793

typedef struct {
    double hs;
    double *P;    /* dense: (2n x 5n) on [eta; r0; r1; r2]; diagonal: per mode 10 doubles,
                     Phi (2x2) then the load weights (2x3) */
} bprop_t;

typedef struct {
    int n, nc, basis, dense;
    double L, rho, EI, zeta;
    int conv;
    double *kw;                       /* a_k, b_k or beta_k [1/m] */
    double *clam, *cA, *cB, *csig;    /* clamped-clamped eigen: lambda_k, A_k, B_k, s_k */
    double *lam, *cm, *V, *VVt, *Yq, *Yqd, *phi_mid;
    double kappa;
    bprop_t *cache;
    int cap, ncache, next, last;
    size_t psize;
    double aug[25 * 64];
    long double E[25 * 64], work[8 * 25];
    int ipiv[5];
    double *row, *r, *e, *enew, *ph, *q, *eta2;
} bridge_t;

#define BD(S) ((const vb_bridge_data_t *)(S)->model->unit)

static int b_nstate(const vb_model_t *m)
{
    return 2 * ((const vb_bridge_data_t *)m->unit)->n;
}

static int b_create(vb_instance_t *S)
{
    const vb_bridge_data_t *d = BD(S);
    bridge_t *B = (bridge_t *)vb_calloc(S, 1, sizeof(bridge_t));
    const int n = d->n, nc = d->nc;
    const size_t nn = (size_t)n * n;
    int i;
    if (!B) return 1;
    S->work = B;
    B->n = n;
    B->nc = nc;
    B->basis = d->basis;
    B->dense = d->basis == VB_BASIS_CC_COSINE;
#define ALLOC(p, k)                                                                        \
    do {                                                                                   \
        B->p = (double *)vb_calloc(S, (size_t)(k), sizeof(double));                        \
        if (!B->p) return 1;                                                               \
    } while (0)
    ALLOC(kw, n);
    ALLOC(clam, n);
    ALLOC(cA, n);
    ALLOC(cB, n);
    ALLOC(csig, n);
    ALLOC(lam, n);
    ALLOC(cm, n);
    ALLOC(V, B->dense ? nn : (size_t)n);
    ALLOC(VVt, B->dense ? nn : (size_t)n);
    ALLOC(Yq, B->dense ? nn : (size_t)n);
    ALLOC(Yqd, B->dense ? nn : (size_t)n);
    ALLOC(phi_mid, n);
    ALLOC(row, n);
    ALLOC(r, 3 * (size_t)n);
    ALLOC(e, 2 * (size_t)n);
    ALLOC(enew, 2 * (size_t)n);
    ALLOC(ph, 4 * (size_t)nc * n);
    ALLOC(q, 4 * (size_t)n);
    ALLOC(eta2, 4 * (size_t)n);
#undef ALLOC
    B->psize = B->dense ? (size_t)10 * nn : (size_t)10 * n;
    B->cap = (int)((size_t)(4u << 20) / (B->psize * sizeof(double)));
    if (B->cap > 64) B->cap = 64;
    if (B->cap < 8) B->cap = 8;
    B->cache = (bprop_t *)vb_calloc(S, (size_t)B->cap, sizeof(bprop_t));
    if (!B->cache) return 1;
    for (i = 0; i < B->cap; i++) {
        B->cache[i].P = (double *)vb_calloc(S, B->psize, sizeof(double));
        if (!B->cache[i].P) return 1;
    }
    return 0;
}

static void b_destroy(vb_instance_t *S)
{
    bridge_t *B = (bridge_t *)S->work;
    int i;
    if (!B) return;
    vb_free(S, B->kw);
    vb_free(S, B->clam);
    vb_free(S, B->cA);
    vb_free(S, B->cB);
    vb_free(S, B->csig);
    vb_free(S, B->lam);
    vb_free(S, B->cm);
    vb_free(S, B->V);
    vb_free(S, B->VVt);
    vb_free(S, B->Yq);
    vb_free(S, B->Yqd);
    vb_free(S, B->phi_mid);
    vb_free(S, B->row);
    vb_free(S, B->r);
    vb_free(S, B->e);
    vb_free(S, B->enew);
    vb_free(S, B->ph);
    vb_free(S, B->q);
    vb_free(S, B->eta2);
    if (B->cache) {
        for (i = 0; i < B->cap; i++) vb_free(S, B->cache[i].P);
        vb_free(S, B->cache);
    }
    vb_free(S, B);
    S->work = NULL;
}

/* ---------------------------------------------------------------------------------- */
/* bases                                                                               */
/* ---------------------------------------------------------------------------------- */

/* exact beta_k L of the clamped-clamped beam: Newton on cos l = sech l from (k + 1/2) pi,
 * all k together, as vbfmu.physics.basis.beam_eigenvalues */
static void clamped_eigenvalues(int n, double *lam)
{
    int k, it;
    for (k = 0; k < n; k++) lam[k] = ((double)(k + 1) + 0.5) * PI;
    for (it = 0; it < 50; it++) {
        int small = 1;
        for (k = 0; k < n; k++) {
            const double E = exp(-lam[k]);
            const double sech = 2.0 * E / (1.0 + E * E);
            const double th = (1.0 - E * E) / (1.0 + E * E);
            const double f = cos(lam[k]) - sech;
            const double df = -sin(lam[k]) + sech * th;
            const double step = f / df;
            lam[k] = lam[k] - step;
            if (!(fabs(step) <= 4e-16 * lam[k])) small = 0;
        }
        if (small) break;
    }
}

/* phi(x), the rows the step uses (ClampedEigenBasis.rows etc.) */
static void basis_row(const bridge_t *B, double x, double *row)
{
    const int n = B->n;
    int m;
    switch (B->basis) {
    case VB_BASIS_CC_COSINE:
        for (m = 0; m < n; m++) row[m] = 1.0 - cos(x * B->kw[m]);
        break;
    case VB_BASIS_SS_SINE:
        for (m = 0; m < n; m++) row[m] = sin(x * B->kw[m]);
        break;
    default:
        for (m = 0; m < n; m++) {
            const double bx = x * B->kw[m];
            row[m] = B->cA[m] * exp(bx - B->clam[m]) + B->cB[m] * exp(-bx) - cos(bx) +
                     B->csig[m] * sin(bx);
        }
        break;
    }
}

/* phi and its derivatives 1..nd (nd <= 3) at x, as Basis._eval (d3: for the output
 * derivatives only) */
static void basis_eval(const bridge_t *B, double x, int nd, double *p0, double *p1,
                       double *p2, double *p3)
{
    const int n = B->n;
    int m;
    for (m = 0; m < n; m++) {
        const double b = B->kw[m];
        if (B->basis == VB_BASIS_CC_COSINE) {
            const double ax = x * b, c = cos(ax), s = sin(ax);
            p0[m] = 1.0 - c;
            if (nd >= 1) p1[m] = b * s;
            if (nd >= 2) p2[m] = b * b * c;
            if (nd >= 3) p3[m] = -(b * b * b) * s;
        } else if (B->basis == VB_BASIS_SS_SINE) {
            const double bx = x * b, s = sin(bx), c = cos(bx);
            p0[m] = s;
            if (nd >= 1) p1[m] = b * c;
            if (nd >= 2) p2[m] = -b * b * s;
            if (nd >= 3) p3[m] = -(b * b * b) * c;
        } else {
            const double bx = x * b;
            const double e1 = exp((x - B->L) * b), e2 = exp(-bx);
            const double c = cos(bx), s = sin(bx);
            const double Ae1 = B->cA[m] * e1, Be2 = B->cB[m] * e2, sg = B->csig[m];
            p0[m] = Ae1 + Be2 - c + sg * s;
            if (nd >= 1) p1[m] = b * (Ae1 - Be2 + s + sg * c);
            if (nd >= 2) p2[m] = b * b * (Ae1 + Be2 + c - sg * s);
            if (nd >= 3) p3[m] = b * b * b * (Ae1 - Be2 - s - sg * c);
        }
    }
}

/* ---------------------------------------------------------------------------------- */
/* setup                                                                               */
/* ---------------------------------------------------------------------------------- */

static int b_setup(vb_instance_t *S)
{
    const vb_bridge_data_t *d = BD(S);
    bridge_t *B = (bridge_t *)S->work;
    const int n = B->n;
    double lam_max;
    int k, m, i, l;
    B->L = S->par[0];
    B->rho = S->par[1];
    B->EI = S->par[2];
    B->zeta = S->par[3];
    B->conv = S->par[4] != 0.0;
    /* the basis */
    if (B->basis == VB_BASIS_CC_COSINE) {
        for (k = 0; k < n; k++) B->kw[k] = 2.0 * PI * (double)(k + 1) / B->L;
    } else if (B->basis == VB_BASIS_SS_SINE) {
        for (k = 0; k < n; k++) B->kw[k] = PI * (double)(k + 1) / B->L;
    } else {
        clamped_eigenvalues(n, B->clam);
        for (k = 0; k < n; k++) {
            const double lk = B->clam[k], E = exp(-lk), s = sin(lk), c = cos(lk);
            const double D = 1.0 - E * E - 2.0 * E * s;
            B->csig[k] = (1.0 + E * E - 2.0 * E * c) / D;
            B->cA[k] = (c - s - E) / D;
            B->cB[k] = 0.5 * (1.0 + B->csig[k]);
            B->kw[k] = lk / B->L;
        }
    }
    /* the modes: q = V eta, V^T M V = I, K V = M V diag(lam) */
    if (B->dense) {
        const double scale = B->EI / (B->rho * pow(B->L, 4.0)), vs = sqrt(B->rho * B->L);
        for (i = 0; i < n; i++) B->lam[i] = d->lam_hat[i] * scale;
        for (k = 0; k < n * n; k++) B->V[k] = d->V_hat[k] / vs;
    } else {
        /* diagonal M and K: the generalized eigen-decomposition in closed form, with the
         * operations numpy performs on these diagonal matrices (Cholesky, inverse,
         * Li K Li^T) */
        for (i = 0; i < n; i++) {
            double Mii, Kii, Li;
            const double b = B->kw[i];
            if (B->basis == VB_BASIS_SS_SINE) {
                Mii = B->rho * (B->L / 2.0);
                Kii = B->EI * (pow(b, 4.0) * B->L / 2.0);
            } else {
                Mii = B->rho * B->L;
                Kii = B->EI * (pow(b, 4.0) * B->L);
            }
            Li = 1.0 / sqrt(Mii);
            B->lam[i] = Li * Kii * Li;
            B->V[i] = Li;
            B->cm[i] = Mii;   /* kept for the damping below */
        }
    }
    for (i = 0; i < n; i++)
        if (!(B->lam[i] > 0)) {
            vb_fail(S, "bridge stiffness matrix is not positive definite");
            return 1;
        }
    /* modal damping: C = M V diag(2 zeta omega) V^T M, cm = diag(V^T C V) */
    for (i = 0; i < n; i++) {
        const double omega = sqrt(B->lam[i] > 0.0 ? B->lam[i] : 0.0);
        if (B->zeta == 0.0) {
            B->cm[i] = 0.0;
        } else if (B->dense) {
            B->cm[i] = 2.0 * B->zeta * omega;
        } else {
            const double MV = B->cm[i] * B->V[i];
            const double Cii = MV * (2.0 * B->zeta * omega) * MV;
            B->cm[i] = B->V[i] * Cii * B->V[i];
        }
    }
    lam_max = B->lam[0];
    for (i = 1; i < n; i++)
        if (B->lam[i] > lam_max) lam_max = B->lam[i];
    /* fastest spatial wave number of the basis (beam: omega^2 = EI kappa^4 / rho) */
    B->kappa = pow(lam_max * B->rho / B->EI, 0.25);
    basis_eval(B, B->L / 2.0, 0, B->phi_mid, NULL, NULL, NULL);
    /* [q; qd; qdd] from [eta; r]: qdd = V (-lam eta - cm eta') - V V^T r */
    if (B->dense) {
        for (m = 0; m < n; m++)
            for (i = 0; i < n; i++) {
                const double v = B->V[(size_t)m * n + i];
                double s = 0.0;
                B->Yq[(size_t)m * n + i] = -v * B->lam[i];
                B->Yqd[(size_t)m * n + i] = -v * B->cm[i];
                for (l = 0; l < n; l++) s += B->V[(size_t)m * n + l] * B->V[(size_t)i * n + l];
                B->VVt[(size_t)m * n + i] = s;
            }
    } else {
        for (i = 0; i < n; i++) {
            B->Yq[i] = -B->V[i] * B->lam[i];
            B->Yqd[i] = -B->V[i] * B->cm[i];
            B->VVt[i] = B->V[i] * B->V[i];
        }
    }
    B->ncache = B->next = B->last = 0;
    return 0;
}

static void b_init_state(vb_instance_t *S)
{
    memset(S->st, 0, sizeof(double) * (size_t)S->nst);
}

/* ---------------------------------------------------------------------------------- */
/* the step                                                                            */
/* ---------------------------------------------------------------------------------- */

/* the map of one substep hs: eta(hs) = Phi eta + sum_k W[k] Q(tau_k), tau_k = 0, hs/2, hs
 * (exact for a quadratic modal force), with Q = -V^T r folded in (cached) */
static const double *propagator(vb_instance_t *S, double hs)
{
    bridge_t *B = (bridge_t *)S->work;
    const int n = B->n;
    bprop_t *e;
    long double T[3][3];
    double norm = 0.0;
    int i, k, s, m, sc, rc, chunk;
    if (B->ncache > 0 && B->cache[B->last].hs == hs) return B->cache[B->last].P;
    for (i = 0; i < B->ncache; i++)
        if (B->cache[i].hs == hs) {
            B->last = i;
            return B->cache[i].P;
        }
    if (hs == 0.0) {   /* Python: ZeroDivisionError in the rates of the quadratic */
        vb_fail(S, "float division by zero");
        return NULL;
    }
    /* one scaling for the whole stack of 5x5 augmented mode matrices (numpy's expm) */
    for (i = 0; i < n; i++) {
        const double col0 = fabs(-B->lam[i] * hs), col1 = fabs(1.0 * hs) + fabs(-B->cm[i] * hs);
        const double c = col0 > col1 ? col0 : col1;
        const double c2 = fabs(1.0 * hs);   /* columns 2..4: one entry hs */
        if (!isfinite(B->lam[i] * hs) || !isfinite(B->cm[i] * hs)) {
            vb_fail(S, "expm: matrix has non-finite entries");
            return NULL;
        }
        if (c > norm) norm = c;
        if (c2 > norm) norm = c2;
    }
    sc = vb_expm_scaling(norm);
    T[0][0] = 1.0, T[0][1] = 0.0, T[0][2] = 0.0;
    /* the rates of the quadratic through the three samples (quadratic_rates), applied
     * to the exact G in long double: the combination cancels for stiff modes */
    T[1][0] = -3.0L / hs, T[1][1] = 4.0L / hs, T[1][2] = -1.0L / hs;
    T[2][0] = 4.0L / ((long double)hs * hs), T[2][1] = -8.0L / ((long double)hs * hs);
    T[2][2] = 4.0L / ((long double)hs * hs);
    e = &B->cache[B->next];
    if (B->dense) memset(e->P, 0, sizeof(double) * B->psize);
    for (chunk = 0; chunk < n; chunk += 64) {
        const int nb = n - chunk < 64 ? n - chunk : 64;
        for (i = 0; i < nb; i++) {
            const int mi = chunk + i;
            double *a = B->aug + 25 * i;
            memset(a, 0, sizeof(double) * 25);
            a[0 * 5 + 1] = 1.0 * hs;
            a[1 * 5 + 0] = -B->lam[mi] * hs;
            a[1 * 5 + 1] = -B->cm[mi] * hs;
            a[1 * 5 + 2] = 1.0 * hs;
            a[2 * 5 + 3] = 1.0 * hs;
            a[3 * 5 + 4] = 1.0 * hs;
            rc = vb_expm_scaled_ld(5, a, sc, B->E + 25 * i, B->work, B->ipiv);
            if (rc) {
                vb_fail(S, "Singular matrix");
                return NULL;
            }
        }
        for (i = 0; i < nb; i++) {
            const int mi = chunk + i;
            const long double *E = B->E + 25 * i;
            double W[3][2];
            for (k = 0; k < 3; k++)
                for (s = 0; s < 2; s++)
                    W[k][s] = (double)(T[0][k] * E[s * 5 + 2] + T[1][k] * E[s * 5 + 3] +
                                       T[2][k] * E[s * 5 + 4]);
            if (B->dense) {
                for (s = 0; s < 2; s++) {
                    double *row = e->P + (size_t)(2 * mi + s) * 5 * n;
                    row[2 * mi] = (double)E[s * 5 + 0];
                    row[2 * mi + 1] = (double)E[s * 5 + 1];
                    for (k = 0; k < 3; k++)
                        for (m = 0; m < n; m++)
                            row[2 * n + k * n + m] = -(W[k][s] * B->V[(size_t)m * n + mi]);
                }
            } else {
                double *p = e->P + 10 * (size_t)mi;
                p[0] = (double)E[0], p[1] = (double)E[1];
                p[2] = (double)E[5], p[3] = (double)E[6];
                for (s = 0; s < 2; s++)
                    for (k = 0; k < 3; k++) p[4 + 3 * s + k] = -(W[k][s] * B->V[mi]);
            }
        }
    }
    e->hs = hs;
    B->last = B->next;
    B->next = (B->next + 1) % B->cap;
    if (B->ncache < B->cap) B->ncache++;
    return e->P;
}

/* one substep [a, a + hs] of the step from the inputs in[]: e <- map(e) */
static int substep(vb_instance_t *S, const double *in, double a, double hs)
{
    bridge_t *B = (bridge_t *)S->work;
    const int n = B->n, nc = B->nc;
    const double *x = in, *v = in + nc, *F = in + 2 * nc, *dF = in + 3 * nc, *d2F = in + 4 * nc;
    const double am = a + 0.5 * hs;
    const double tau[3] = {a, a + 0.5 * hs, a + hs};
    const double *P;
    double *r = B->r, *e = B->e, *en = B->enew;
    int k, j, m, i, s, all_on = 1;
    for (j = 0; j < nc; j++) {
        const double xm = x[j] + v[j] * am;
        if (!(0.0 <= xm && xm <= B->L)) all_on = 0;
    }
    memset(r, 0, sizeof(double) * 3 * (size_t)n);
    for (k = 0; k < 3; k++)
        for (j = 0; j < nc; j++) {
            const double xs = x[j] + tau[k] * v[j];
            double Fs = F[j] + tau[k] * dF[j] + 0.5 * tau[k] * tau[k] * d2F[j];
            if (!all_on) {   /* off the span for the whole substep: masked */
                const double xm = x[j] + v[j] * am;
                Fs = Fs * ((0.0 <= xm && xm <= B->L) ? 1.0 : 0.0);
            }
            /* phi is 0 at both supports, so the samples need no mask of their own */
            basis_row(B, xs, B->row);
            for (m = 0; m < n; m++) r[k * n + m] += Fs * B->row[m];
        }
    P = propagator(S, hs);
    if (!P) return 1;
    if (B->dense) {
        for (i = 0; i < 2 * n; i++) {
            const double *row = P + (size_t)i * 5 * n;
            double acc = row[2 * (i / 2)] * e[2 * (i / 2)] + row[2 * (i / 2) + 1] * e[2 * (i / 2) + 1];
            for (m = 0; m < 3 * n; m++) acc += row[2 * n + m] * r[m];
            en[i] = acc;
        }
    } else {
        for (i = 0; i < n; i++) {
            const double *p = P + 10 * (size_t)i;
            const double e0 = e[2 * i], e1 = e[2 * i + 1];
            for (s = 0; s < 2; s++)
                en[2 * i + s] = p[2 * s] * e0 + p[2 * s + 1] * e1 + p[4 + 3 * s] * r[i] +
                                p[5 + 3 * s] * r[n + i] + p[6 + 3 * s] * r[2 * n + i];
        }
    }
    memcpy(e, en, sizeof(double) * 2 * (size_t)n);
    return 0;
}

static int b_step(vb_instance_t *S, double h)
{
    bridge_t *B = (bridge_t *)S->work;
    const int n = B->n, nc = B->nc;
    double *in = S->in, cuts[2 + 2 * 64], vmax = 0.0, hs_max;
    const double lo = 1e-12 * h, hi = h * (1.0 - 1e-12);
    int ncuts = 0, j, a, b, xe;
    if (nc > 64) {
        vb_fail(S, "too many contacts");
        return 1;
    }
    /* substeps: split where a contact enters or leaves the span, then short enough for
     * SUBSTEP_PHASE */
    cuts[ncuts++] = 0.0;
    cuts[ncuts++] = h;
    for (j = 0; j < nc; j++) {
        const double xj = in[j], vj = in[nc + j];
        if (vj != 0.0)
            for (xe = 0; xe < 2; xe++) {
                const double tc = ((xe ? B->L : 0.0) - xj) / vj;
                if (lo < tc && tc < hi) cuts[ncuts++] = tc;
            }
        if (fabs(vj) > vmax) vmax = fabs(vj);
    }
    hs_max = vmax > 0 ? SUBSTEP_PHASE / (B->kappa * vmax) : INFINITY;
    for (a = 1; a < ncuts; a++)   /* sort */
        for (b = a; b > 0 && cuts[b - 1] > cuts[b]; b--) {
            const double t = cuts[b];
            cuts[b] = cuts[b - 1];
            cuts[b - 1] = t;
        }
    memcpy(B->e, S->st, sizeof(double) * 2 * (size_t)n);
    if (ncuts == 2 && h <= hs_max) {   /* the usual case: one substep */
        if (substep(S, in, 0.0, h)) return 1;
    } else {
        for (a = 0; a + 1 < ncuts; a++) {
            const double ca = cuts[a], cb = cuts[a + 1];
            double mm = ceil((cb - ca) / hs_max), hs;
            long i, mi;
            if (mm < 1.0) mm = 1.0;
            mi = (long)mm;
            hs = (cb - ca) / mm;
            for (i = 0; i < mi; i++)
                if (substep(S, in, ca + (double)i * hs, hs)) return 1;
        }
    }
    memcpy(S->st, B->e, sizeof(double) * 2 * (size_t)n);
    /* inputs not set again continue along their polynomial */
    for (j = 0; j < nc; j++) {
        in[j] = in[j] + h * in[nc + j];
        in[2 * nc + j] = in[2 * nc + j] + h * in[3 * nc + j] + 0.5 * h * h * in[4 * nc + j];
        in[3 * nc + j] = in[3 * nc + j] + h * in[4 * nc + j];
    }
    return 0;
}

/* ---------------------------------------------------------------------------------- */
/* outputs                                                                             */
/* ---------------------------------------------------------------------------------- */

/* phi^(l) (l = 0..nd) at the contacts x[], zero off the span: ph[(l nc + j) n + m] */
static void contact_rows(bridge_t *B, const double *x, int nd)
{
    const int n = B->n, nc = B->nc;
    int j, l;
    for (j = 0; j < nc; j++) {
        double *p[4];
        for (l = 0; l < 4; l++) p[l] = B->ph + ((size_t)l * nc + j) * n;
        basis_eval(B, x[j], nd, p[0], p[1], p[2], p[3]);
        if (!(0.0 <= x[j] && x[j] <= B->L))
            for (l = 0; l <= nd; l++) memset(p[l], 0, sizeof(double) * (size_t)n);
    }
}

static double dot(int n, const double *a, const double *b)
{
    double s = 0.0;
    int i;
    for (i = 0; i < n; i++) s += a[i] * b[i];
    return s;
}

/* q, qd, qdd (B->q[0..3n)) from eta and r = sum_j F_j phi_j */
static void coordinates(bridge_t *B, const double *eta, const double *r)
{
    const int n = B->n;
    double *q = B->q, *qd = q + n, *qdd = q + 2 * n;
    int m, i;
    if (B->dense) {
        for (m = 0; m < n; m++) {
            double s0 = 0.0, s1 = 0.0, s2 = 0.0;
            const double *V = B->V + (size_t)m * n, *Yq = B->Yq + (size_t)m * n;
            const double *Yqd = B->Yqd + (size_t)m * n, *W = B->VVt + (size_t)m * n;
            for (i = 0; i < n; i++) {
                s0 += V[i] * eta[2 * i];
                s1 += V[i] * eta[2 * i + 1];
                s2 += Yq[i] * eta[2 * i] + Yqd[i] * eta[2 * i + 1];
            }
            for (i = 0; i < n; i++) s2 += -W[i] * r[i];
            q[m] = s0;
            qd[m] = s1;
            qdd[m] = s2;
        }
    } else {
        for (i = 0; i < n; i++) {
            q[i] = B->V[i] * eta[2 * i];
            qd[i] = B->V[i] * eta[2 * i + 1];
            qdd[i] = B->Yq[i] * eta[2 * i] + B->Yqd[i] * eta[2 * i + 1] + -B->VVt[i] * r[i];
        }
    }
}

static void b_outputs(vb_instance_t *S)
{
    bridge_t *B = (bridge_t *)S->work;
    const int n = B->n, nc = B->nc;
    const double *x = S->in, *v = S->in + nc, *F = S->in + 2 * nc;
    double *out = S->out, *r = B->r, *q = B->q;
    int j, m;
    contact_rows(B, x, 2);
    for (m = 0; m < n; m++) {
        double s = 0.0;
        for (j = 0; j < nc; j++) s += F[j] * B->ph[(size_t)j * n + m];
        r[m] = s;
    }
    coordinates(B, S->st, r);
    for (j = 0; j < nc; j++) {
        const double *p0 = B->ph + (size_t)j * n, *p1 = B->ph + (size_t)(nc + j) * n;
        const double *p2 = B->ph + (size_t)(2 * nc + j) * n;
        const double vj = v[j];
        const double wj = dot(n, p0, q), dwj = dot(n, p0, q + n), accj = dot(n, p0, q + 2 * n);
        const double sj = dot(n, p1, q), sdj = dot(n, p1, q + n);
        const double dw = dwj + vj * sj;
        out[j] = wj;
        out[2 * nc + j] = dw;
        if (B->conv) {
            out[nc + j] = dw;
            out[3 * nc + j] = accj + 2.0 * vj * sdj + vj * vj * dot(n, p2, q);
        } else {
            out[nc + j] = dwj;
            out[3 * nc + j] = accj + vj * sdj;
        }
    }
    out[4 * nc] = dot(n, B->phi_mid, q);
    memcpy(out + 4 * nc + 1, q, sizeof(double) * 2 * (size_t)n);
}

/* d^m/dt^m of phi(x_j(t)) . q^(o)(t) summed by Leibniz: sum_l C(m,l) v^l phi^(l) q^(m+o-l) */
static double along(const bridge_t *B, int j, double v, int m, int o, const double *qs)
{
    static const double binom[4][4] = {{1, 0, 0, 0}, {1, 1, 0, 0}, {1, 2, 1, 0}, {1, 3, 3, 1}};
    const int n = B->n, nc = B->nc;
    double s = 0.0, vl = 1.0;
    int l;
    for (l = 0; l <= m; l++) {
        s += binom[m][l] * vl * dot(n, B->ph + ((size_t)l * nc + j) * n, qs + (size_t)(m + o - l) * n);
        vl *= v;
    }
    return s;
}

static int b_output_derivative(vb_instance_t *S, int slot, int order, double *value)
{
    bridge_t *B = (bridge_t *)S->work;
    const int n = B->n, nc = B->nc;
    const double *in = S->snap, *x = in, *v = in + nc, *F = in + 2 * nc, *dF = in + 3 * nc;
    const double *eta = S->st;
    double *q = B->q, *r = B->r, *r1 = B->r + n, *e2 = B->eta2, *e3 = B->eta2 + n;
    int j, m, i, need;
    /* derivatives the FMU has as outputs */
    if (order == 1 && slot < 2 * nc) {           /* w_j -> der_w_j, wd_j -> der_wd_j */
        *value = S->out[slot + 2 * nc];
        return 0;
    }
    if (order == 1 && slot >= 4 * nc + 1 && slot < 4 * nc + 1 + n) {   /* q_i -> qd_i */
        *value = S->out[slot + n];
        return 0;
    }
    /* the highest derivative of q needed */
    if (slot < nc) need = 2;                                  /* w_j, order 2 */
    else if (slot < 2 * nc) need = 3;                         /* wd_j, order 2 */
    else if (slot < 3 * nc) need = order + 1;                 /* der_w_j */
    else if (slot < 4 * nc) need = order + 2;                 /* der_wd_j */
    else if (slot == 4 * nc) need = order;                    /* w_mid */
    else if (slot < 4 * nc + 1 + n) need = order;             /* q_i */
    else need = order + 1;                                    /* qd_i */
    if (need > 3) {
        vb_fail(S, "not available: it needs the fourth time derivative of the bridge "
                   "coordinates, which the FMU does not compute");
        return 1;
    }
    /* q, q', q'' (as the outputs), q''' = V eta''' with
     * eta'' = -lam eta - cm eta' - V^T r,  eta''' = -lam eta' - cm eta'' - V^T r',
     * r = sum_j phi_j F_j,  r' = sum_j (v_j phi'_j F_j + phi_j der_F_j) */
    contact_rows(B, x, 3);
    for (m = 0; m < n; m++) {
        double s = 0.0, s1 = 0.0;
        for (j = 0; j < nc; j++) {
            const double p0 = B->ph[(size_t)j * n + m], p1 = B->ph[(size_t)(nc + j) * n + m];
            s += F[j] * p0;
            s1 += v[j] * p1 * F[j] + p0 * dF[j];
        }
        r[m] = s;
        r1[m] = s1;
    }
    coordinates(B, eta, r);
    for (i = 0; i < n; i++) {
        double vr = 0.0, vr1 = 0.0;
        if (B->dense) {
            for (m = 0; m < n; m++) {
                vr += B->V[(size_t)m * n + i] * r[m];
                vr1 += B->V[(size_t)m * n + i] * r1[m];
            }
        } else {
            vr = B->V[i] * r[i];
            vr1 = B->V[i] * r1[i];
        }
        e2[i] = -B->lam[i] * eta[2 * i] - B->cm[i] * eta[2 * i + 1] - vr;
        e3[i] = -B->lam[i] * eta[2 * i + 1] - B->cm[i] * e2[i] - vr1;
    }
    for (m = 0; m < n; m++) {
        double s = 0.0;
        if (B->dense)
            for (i = 0; i < n; i++) s += B->V[(size_t)m * n + i] * e3[i];
        else
            s = B->V[m] * e3[m];
        q[3 * n + m] = s;
    }
    if (slot < nc) {                                          /* w_j, order 2 */
        *value = along(B, slot, v[slot], 2, 0, q);
    } else if (slot < 2 * nc) {                               /* wd_j, order 2 */
        j = slot - nc;
        *value = B->conv ? along(B, j, v[j], 3, 0, q) : along(B, j, v[j], 2, 1, q);
    } else if (slot < 3 * nc) {                               /* der_w_j */
        j = slot - 2 * nc;
        *value = along(B, j, v[j], order + 1, 0, q);
    } else if (slot < 4 * nc) {                               /* der_wd_j, order 1 */
        j = slot - 3 * nc;
        *value = B->conv ? along(B, j, v[j], 3, 0, q) : along(B, j, v[j], 2, 1, q);
    } else if (slot == 4 * nc) {                              /* w_mid */
        *value = dot(n, B->phi_mid, q + (size_t)order * n);
    } else if (slot < 4 * nc + 1 + n) {                       /* q_i, order 2 */
        *value = q[2 * n + slot - 4 * nc - 1];
    } else {                                                  /* qd_i */
        *value = q[(size_t)(order + 1) * n + slot - 4 * nc - 1 - n];
    }
    return 0;
}

const vb_unit_ops_t vb_bridge_ops = {
    0, b_nstate, b_create, b_destroy, b_setup, b_init_state, b_step, b_outputs,
    b_output_derivative};
