#include "model/elastic.h"

#include <gsl/gsl_math.h> /* M_PI */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model/roots.h"

/* Tolerances and bounds of the anchor model (angles in rad, lengths in mm); the table's
 * interpolation tolerances are its header's (elastic.h, "Node placement"). */
/* The foam of a face pressed along its whole length with end strains p, q closer than 1e-4:
 * the series in d = q - p to d^2 (its first omitted term is of order d^3 = 1e-12). */
#define FOAM_SERIES_D 1e-4
/* start_shape tells the side that lifts the face off the wall by a trial arc of 1e-3 rad at
 * the tip (a small rotation, beyond the rounding of the face's strains). */
#define SIDE_PROBE_RAD 1e-3
/* The shape's Newton solve: a Hessian that is not positive definite is shifted by mu, from
 * 1e-10 of the stiffness scale (kb + Kf / T), 10 times more each try, failing beyond 1e12 of
 * it (the Hessian is then of no use). Converged at a step below 1e-12 rad
 * (the solver's tolerance, elastic.h), or when the predicted decrease is within 1e-13
 * (1 + |U|) (the energy's rounding: a line search cannot see it). Backtracking: the Armijo
 * test at 1e-4 of the predicted decrease, full steps below 1e-6 rad (near the minimum the
 * decrease drowns in rounding), failing at a step fraction of 1e-12. At most 200 Newton
 * iterations (a converging solve takes a few). */
#define SHIFT_START 1e-10
#define SHIFT_MAX 1e12
#define SOLVE_STEP_TOL 1e-12
#define SOLVE_DECREASE_TOL 1e-13
#define SOLVE_ARMIJO 1e-4
#define SOLVE_FULL_STEP 1e-6
#define SOLVE_MIN_T 1e-12
#define SOLVE_MAX_ITER 200
/* An onset node's fields come from 1e-6 mm inside contact and its stiffness U'' from 1e-9 mm
 * inside (elastic.h, "Onset nodes": closer, the face strain is below the solver's
 * resolution). */
#define ONSET_FIELDS_IN 1e-6
#define ONSET_STIFF_IN 1e-9
/* The table's bisection stops at depth 60 (a panel of 2^-60 of the first, below any length's
 * resolution), at kinks at 1e-9 mm ("Kinks"), and next to an onset at 1e-3 KC_TABLE_HMIN =
 * 1e-7 mm ("Node placement"). A scale of 0 gets the tolerance 1e-300 (a field that is 0
 * everywhere: any error splits, none is made). A design the model resolves coarsely gets its
 * tolerances relaxed 100 times, up to 1e4 times (kc_elastic_table's relax). */
#define TABLE_MAX_DEPTH 60
#define TABLE_KINK_H 1e-9
#define TABLE_EDGE_HMIN_REL 1e-3
#define TABLE_TOL_FLOOR 1e-300
#define TABLE_RELAX_STEP 100.0
#define TABLE_RELAX_MAX 1e4
/* Contact onsets (kc_elastic_onset) by Brent to 1e-12 mm (about a hundred ulps of lengths
 * of tens of mm); 200 iterations only stop a bracket that never closes. */
static const kc_root_tol onset_root_tol = {1e-12, 0.0, 200};

kc_elastic_params kc_elastic_defaults(void)
{
    return (kc_elastic_params){KC_ELASTIC_SHEET_MODULUS, KC_ELASTIC_SHEET_THICKNESS, 0.0,
                               KC_ELASTIC_FOAM_MODULUS, KC_ELASTIC_LINKS};
}

static double sheet_width(const kc_anchor_params *a, const kc_elastic_params *e)
{
    return e->sheet_width > 0.0 ? e->sheet_width : a->foam_width;
}

double kc_elastic_sheet_EI(const kc_anchor_params *a, const kc_elastic_params *e)
{
    double t = e->sheet_thickness;
    return e->sheet_modulus * sheet_width(a, e) * t * t * t / 12.0;
}

double kc_elastic_foam_stiffness(const kc_anchor_params *a, const kc_elastic_params *e)
{
    return e->foam_modulus * a->foam_width * a->foam_length / a->foam_thick;
}

static int pos_finite(double x)
{
    return isfinite(x) && x > 0.0;
}

int kc_elastic_check(const kc_segment *s, const kc_anchor_params *a, const kc_elastic_params *e,
                     double pipe_radius, const char **bad)
{
    const char *b = NULL;
    if (!pos_finite(e->sheet_modulus))
        b = "sheet_modulus";
    else if (!pos_finite(e->sheet_thickness))
        b = "sheet_thickness";
    else if (!(isfinite(e->sheet_width) && e->sheet_width >= 0.0))
        b = "sheet_width";
    else if (!pos_finite(e->foam_modulus))
        b = "foam_modulus";
    else if (e->links < 4 || e->links > KC_ELASTIC_MAX_LINKS)
        b = "links";
    else if (!pos_finite(a->sheet_length))
        b = "sheet_length";
    else if (!pos_finite(a->foam_length))
        b = "foam_length";
    else if (!pos_finite(a->foam_width))
        b = "foam_width";
    else if (!pos_finite(a->foam_thick))
        b = "foam_thickness";
    else if (!isfinite(a->bend))
        b = "bend";
    else if (!(isfinite(pipe_radius) && pipe_radius > 0.5 * a->foam_width &&
               sqrt(pipe_radius * pipe_radius - 0.25 * a->foam_width * a->foam_width) >
                   s->R * cos(M_PI / s->p.N)))
        b = "pipe_radius";
    if (bad)
        *bad = b;
    return b ? KC_EDOM : KC_OK;
}

/* +1 for a bottom-edge anchor (sheet towards -z), -1 for a top edge (towards +z). */
static double side_sign(const kc_anchor_params *a)
{
    return a->top ? -1.0 : 1.0;
}

double kc_elastic_clamp_angle(const kc_segment *s, const kc_anchor_params *a, double l, double *d1,
                              double *d2)
{
    /* cos(theta), theta = alpha + 2 phi, from the kinematics (kresling.c half_angles):
     * cos theta = cos theta0 + (l^2 - L0^2) / (2 R^2); the facet's direction u (away from
     * its apex, normal to the hinge) in the bending plane is
     * (R (cos phi - cos(theta - phi)), -+ l) (anchor.h). */
    double R = s->R, R2 = R * R, L0 = s->p.L0, sg = side_sign(a);
    double C = s->c0 + (l - L0) * (l + L0) / (2.0 * R2), C1 = l / R2, C2 = 1.0 / R2;
    double S2 = fmax(1.0 - C * C, 0.0), S = sqrt(S2);
    double S1 = S > 0.0 ? -C * C1 / S : 0.0;
    double Sd2 = S > 0.0 ? -(C1 * C1 + C * C2) / S - C * C * C1 * C1 / (S2 * S) : 0.0;
    double X = R * (s->cphi - (C * s->cphi + S * s->sphi)), X1 = -R * (C1 * s->cphi + S1 * s->sphi),
           X2 = -R * (C2 * s->cphi + Sd2 * s->sphi);
    double Y = -sg * l, Y1 = -sg, r2 = X * X + Y * Y;
    double num = X * Y1 - Y * X1; /* (r^2) psi' */
    if (d1)
        *d1 = num / r2;
    if (d2)
        *d2 = (-Y * X2) / r2 - num * 2.0 * (X * X1 + Y * Y1) / (r2 * r2);
    return atan2(Y, X) - sg * a->bend;
}

/* ---- the foam face: a Winkler layer with sigma = E e / (1 - e) ----------------------------
 * The face's strain e(s) = p + (q - p) s along it (s in [0, 1], p at the sheet tip, q at the
 * far end; unclamped, negative off the wall). F(p, q) = int_0^1 phi(e+) ds with
 * phi(e) = -e - ln(1 - e); the face energy is E_f T_f W_f L_f F. Out: F, F_p, F_q, F_pp,
 * F_pq, F_qq. Returns 0, or -1 when some strain reaches 1 (infinite energy). */

static const double GL8[8][2] = {
    {-0.96028985649753629, 0.10122853629037626}, {-0.79666647741362673, 0.22238103445337448},
    {-0.52553240991632899, 0.31370664587788727}, {-0.18343464249564981, 0.36268378337836199},
    {0.18343464249564981, 0.36268378337836199},  {0.52553240991632899, 0.31370664587788727},
    {0.79666647741362673, 0.22238103445337448},  {0.96028985649753629, 0.10122853629037626}};

static double phi_of(double e)
{
    if (fabs(e) < 0.05) { /* -e - ln(1 - e) = sum_{k>=2} e^k / k, without cancellation */
        double sum = 0.0, pw = e * e;
        for (int k = 2; k <= 16; k++) {
            sum += pw / k;
            pw *= e;
        }
        return sum;
    }
    return -e - log1p(-e);
}

/* phi at e = 1 - exp(-v): v - e, by its series where that cancels */
static double phi_of_v(double v, double e)
{
    if (v < 0.25) { /* sum_{k>=2} (-1)^k v^k / k! */
        double sum = 0.0, term = 0.5 * v * v;
        for (int k = 2; k <= 14; k++) {
            sum += term;
            term *= -v / (k + 1);
        }
        return sum;
    }
    return v - e;
}

static int foam_F(double p, double q, double F[6])
{
    double hi = fmax(p, q), lo = fmin(p, q), d = q - p;
    memset(F, 0, 6 * sizeof *F);
    if (!(hi < 1.0))
        return -1;
    if (hi <= 0.0)
        return 0;
    if (lo > 0.0 && fabs(d) < FOAM_SERIES_D) { /* whole face pressed and nearly parallel: series */
        double m = 0.5 * (p + q), u = 1.0 - m, f1 = m / u, f2 = 1.0 / (u * u), f3 = 2.0 * f2 / u,
               f4 = 3.0 * f3 / u, d2 = d * d;
        F[0] = phi_of(m) + f2 * d2 / 24.0;
        F[1] = 0.5 * f1 - f2 * d / 12.0 + f3 * d2 / 48.0;
        F[2] = 0.5 * f1 + f2 * d / 12.0 + f3 * d2 / 48.0;
        F[3] = f2 / 3.0 - f3 * d / 12.0 + f4 * d2 / 60.0;
        F[4] = f2 / 6.0 + f4 * d2 / 240.0;
        F[5] = f2 / 3.0 + f3 * d / 12.0 + f4 * d2 / 60.0;
        return 0;
    }
    /* integrate over the pressed strains [max(lo, 0), hi] in v = -ln(1 - e), where every
     * integrand is entire (de = (1 - e) dv): composite 8-point Gauss, panels <= 2 long */
    double e0 = fmax(lo, 0.0), v0 = -log1p(-e0), v1 = -log1p(-hi);
    int panels = (int)ceil((v1 - v0) / 2.0);
    if (panels < 1)
        panels = 1;
    double hv = (v1 - v0) / panels, I[6] = {0, 0, 0, 0, 0, 0};
    for (int k = 0; k < panels; k++) {
        double c = v0 + (k + 0.5) * hv;
        for (int g = 0; g < 8; g++) {
            double v = c + 0.5 * hv * GL8[g][0], w = 0.5 * hv * GL8[g][1];
            double em = expm1(-v), om = v < 0.5 ? 1.0 + em : exp(-v), e = -em;
            double a = q - e, b = e - p, ev = 1.0 / om;
            I[0] += w * phi_of_v(v, e) * om;
            I[1] += w * a * e;
            I[2] += w * b * e;
            I[3] += w * a * a * ev;
            I[4] += w * a * b * ev;
            I[5] += w * b * b * ev;
        }
    }
    double ad = fabs(d), sd = d > 0.0 ? 1.0 : -1.0;
    F[0] = I[0] / ad;
    F[1] = sd * I[1] / (d * d);
    F[2] = sd * I[2] / (d * d);
    F[3] = I[3] / (ad * d * d);
    F[4] = I[4] / (ad * d * d);
    F[5] = I[5] / (ad * d * d);
    return 0;
}

/* ---- the chain in the bending plane --------------------------------------------------- */

typedef struct {
    int n;         /* springs; unknown link angles th[1..n], th[0] = clamp */
    double h;      /* mm, spring spacing L_s / n */
    double kb;     /* N mm, EI / h */
    double T, Lf;  /* mm, foam thickness and length */
    double Kf;     /* N mm, E_f T_f W_f L_f */
    double sg;     /* side sign (+1 bottom, -1 top) */
    double Xc, Yc; /* mm, clamp point */
    double Xw;     /* mm, wall line */
} chain2d;

/* Face strains p, q of shape th (th[0..n]) and their gradients/diagonal second derivatives
 * in th[1..n] (arrays indexed 1..n; NULL: values only). */
static void face_pq(const chain2d *c, const double *th, double *p, double *q, double *dp,
                    double *dq, double *d2p, double *d2q)
{
    int n = c->n;
    double h = c->h, T = c->T, X = c->Xc + 0.5 * h * cos(th[0]);
    double sn = sin(th[n]), cn = cos(th[n]);
    for (int i = 1; i < n; i++) {
        double ci = cos(th[i]);
        X += h * ci;
        if (dp) {
            double si = sin(th[i]);
            dp[i] = dq[i] = -h * si / T;
            d2p[i] = d2q[i] = -h * ci / T;
        }
    }
    X += 0.5 * h * cn;
    *p = (X - c->sg * 0.5 * T * sn - c->Xw) / T;
    *q = *p + c->Lf * cn / T;
    if (dp) {
        dp[n] = (-0.5 * h * sn - c->sg * 0.5 * T * cn) / T;
        d2p[n] = (-0.5 * h * cn + c->sg * 0.5 * T * sn) / T;
        dq[n] = dp[n] - c->Lf * sn / T;
        d2q[n] = d2p[n] - c->Lf * cn / T;
    }
}

/* Total energy (N mm); +inf when the foam is fully compressed somewhere. */
static double energy(const chain2d *c, const double *th)
{
    double U = 0.0, p, q, F[6];
    for (int i = 1; i <= c->n; i++)
        U += (th[i] - th[i - 1]) * (th[i] - th[i - 1]);
    U *= 0.5 * c->kb;
    face_pq(c, th, &p, &q, NULL, NULL, NULL, NULL);
    if (foam_F(p, q, F))
        return INFINITY;
    return U + c->Kf * F[0];
}

/* Energy, gradient g[1..n] and Hessian H (row-major n x n over th[1..n]). */
static double energy_full(const chain2d *c, const double *th, double *g, double *H, double F[6],
                          double *pq, double *dp, double *dq)
{
    int n = c->n;
    double d2p[KC_ELASTIC_MAX_LINKS + 1], d2q[KC_ELASTIC_MAX_LINKS + 1], p, q;
    face_pq(c, th, &p, &q, dp, dq, d2p, d2q);
    if (foam_F(p, q, F))
        return INFINITY;
    pq[0] = p;
    pq[1] = q;
    double U = 0.0, K = c->Kf, kb = c->kb;
    memset(H, 0, (size_t)(n * n) * sizeof *H);
    for (int i = 1; i <= n; i++) {
        double di = th[i] - th[i - 1];
        U += 0.5 * kb * di * di;
        g[i] = kb * di - (i < n ? kb * (th[i + 1] - th[i]) : 0.0);
        g[i] += K * (F[1] * dp[i] + F[2] * dq[i]);
    }
    for (int i = 1; i <= n; i++) {
        double *row = H + (i - 1) * n;
        row[i - 1] += (i < n ? 2.0 : 1.0) * kb + K * (F[1] * d2p[i] + F[2] * d2q[i]);
        if (i > 1)
            row[i - 2] -= kb;
        if (i < n)
            row[i] -= kb;
        for (int j = 1; j <= n; j++)
            row[j - 1] += K * (F[3] * dp[i] * dp[j] + F[4] * (dp[i] * dq[j] + dq[i] * dp[j]) +
                               F[5] * dq[i] * dq[j]);
    }
    return U + K * F[0];
}

/* Cholesky of H + mu I in place (lower triangle); 0 on success. */
static int cholesky(double *A, int n)
{
    for (int j = 0; j < n; j++) {
        double d = A[j * n + j];
        for (int k = 0; k < j; k++)
            d -= A[j * n + k] * A[j * n + k];
        if (!(d > 0.0))
            return -1;
        d = sqrt(d);
        A[j * n + j] = d;
        for (int i = j + 1; i < n; i++) {
            double v = A[i * n + j];
            for (int k = 0; k < j; k++)
                v -= A[i * n + k] * A[j * n + k];
            A[i * n + j] = v / d;
        }
    }
    return 0;
}

static void chol_solve(const double *L, int n, const double *b, double *x)
{
    for (int i = 0; i < n; i++) {
        double v = b[i];
        for (int k = 0; k < i; k++)
            v -= L[i * n + k] * x[k];
        x[i] = v / L[i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) {
        double v = x[i];
        for (int k = i + 1; k < n; k++)
            v -= L[k * n + i] * x[k];
        x[i] = v / L[i * n + i];
    }
}

/* A feasible start close to the equilibrium: the circular arc (uniform curvature, tip
 * rotation tau) of least energy, scanned from the free shape towards the side that lifts
 * the face off the wall. */
static void start_shape(const chain2d *c, double *th)
{
    int n = c->n;
    double best_tau = 0.0, best = INFINITY, tmp[KC_ELASTIC_MAX_LINKS + 1];
    double p, q, pm, qm;
    tmp[0] = th[0];
    for (int i = 1; i <= n; i++)
        tmp[i] = th[0] + SIDE_PROBE_RAD * i / n;
    face_pq(c, tmp, &p, &q, NULL, NULL, NULL, NULL);
    for (int i = 1; i <= n; i++)
        tmp[i] = th[0] - SIDE_PROBE_RAD * i / n;
    face_pq(c, tmp, &pm, &qm, NULL, NULL, NULL, NULL);
    double dir = fmax(p, q) < fmax(pm, qm) ? 1.0 : -1.0, dt = 0.1, Uk[64];
    int kb = -1, kmax = 40;
    for (int k = 0; k < kmax; k++) {
        double tau = dir * dt * k;
        for (int i = 1; i <= n; i++)
            tmp[i] = th[0] + tau * i / n;
        Uk[k] = energy(c, tmp);
        if (Uk[k] < best) {
            best = Uk[k];
            kb = k;
        } else if (kb >= 0) {
            kmax = k + 1; /* past the arc family's minimum */
            break;
        }
    }
    best_tau = kb > 0 ? dir * dt * kb : 0.0;
    if (kb > 0 && kb + 1 < kmax && isfinite(Uk[kb - 1]) && isfinite(Uk[kb + 1])) {
        /* the parabola through the three samples around the best one */
        double den = Uk[kb - 1] - 2.0 * Uk[kb] + Uk[kb + 1];
        if (den > 0.0)
            best_tau += dir * dt * 0.5 * (Uk[kb - 1] - Uk[kb + 1]) / den;
    }
    for (int i = 1; i <= n; i++)
        th[i] = th[0] + best_tau * i / n;
}

/* One evaluation: energy, gradient, Hessian (unfactored) and the face quantities. The arrays
 * live in the caller's workspace, sized for the chain's n links (evalst_bind): sized for
 * KC_ELASTIC_MAX_LINKS on the stack they made each solve's frame 100 kB, and the stack pages
 * a table build touched, as its bisection's depth moved them, cost more than the solves'
 * arithmetic (a first touch of a page is a fault: README "Start-up time"). */
typedef struct {
    double U, F[6], pq[2];
    double *g, *dp, *dq; /* [0..n] */
    double *H;           /* n x n, row-major */
} evalst;

static size_t evalst_doubles(int n)
{
    return 3 * (size_t)(n + 1) + (size_t)n * (size_t)n;
}

/* e's arrays at buf (evalst_doubles(n) of them); returns the first double after them. */
static double *evalst_bind(evalst *e, double *buf, int n)
{
    size_t m = (size_t)n + 1;
    e->g = buf;
    e->dp = buf + m;
    e->dq = buf + 2 * m;
    e->H = buf + 3 * m;
    return buf + evalst_doubles(n);
}

/* *d = *s for a chain of n links. */
static void evalst_copy(evalst *d, const evalst *s, int n)
{
    d->U = s->U;
    memcpy(d->F, s->F, sizeof d->F);
    memcpy(d->pq, s->pq, sizeof d->pq);
    memcpy(d->g, s->g, evalst_doubles(n) * sizeof(double)); /* g, dp, dq and H, contiguous */
}

static double eval(const chain2d *c, const double *th, evalst *e)
{
    return e->U = energy_full(c, th, e->g, e->H, e->F, e->pq, e->dp, e->dq);
}

/* Newton with backtracking from th (th[0] fixed). On success *out holds the evaluation at
 * the minimum and L the Cholesky factor of its Hessian; other is scratch (bound like out).
 * Returns the iterations, or -1. */
static int solve(const chain2d *c, double *th, evalst *out, evalst *other, double *L)
{
    int n = c->n;
    static const size_t nn = sizeof(double);
    evalst *cur = out, *tmp = other;
    double step[KC_ELASTIC_MAX_LINKS], trial[KC_ELASTIC_MAX_LINKS + 1];
    double scale = c->kb + c->Kf / c->T;
    int final = 0;
    if (!isfinite(eval(c, th, cur)))
        return -1;
    for (int it = 0; it < SOLVE_MAX_ITER; it++) {
        double U = cur->U, *g = cur->g, mu = 0.0;
        memcpy(L, cur->H, (size_t)(n * n) * nn);
        while (cholesky(L, n)) {
            mu = mu > 0.0 ? 10.0 * mu : SHIFT_START * scale;
            if (mu > SHIFT_MAX * scale)
                return -1;
            memcpy(L, cur->H, (size_t)(n * n) * nn);
            for (int i = 0; i < n; i++)
                L[i * n + i] += mu;
        }
        chol_solve(L, n, g + 1, step);
        double gd = 0.0, smax = 0.0;
        for (int i = 0; i < n; i++) {
            step[i] = -step[i];
            gd += g[i + 1] * step[i];
            smax = fmax(smax, fabs(step[i]));
        }
        if (mu == 0.0 && (final || smax < SOLVE_STEP_TOL)) {
            if (cur != out)
                evalst_copy(out, cur, n);
            return it;
        }
        trial[0] = th[0];
        for (int i = 1; i <= n; i++)
            trial[i] = th[i] + step[i - 1];
        double Ut = eval(c, trial, tmp); /* the full step, evaluated for the next iteration */
        if (mu == 0.0 && -gd <= SOLVE_DECREASE_TOL * (1.0 + fabs(U))) {
            /* the predicted decrease is at the energy's rounding level (a line search can
             * no longer see it): one last full step if it stays feasible, then stop */
            if (isfinite(Ut)) {
                memcpy(th + 1, trial + 1, (size_t)n * nn);
                evalst *sw = cur;
                cur = tmp;
                tmp = sw;
            }
            final = 1;
            continue;
        }
        /* near the minimum the energy decrease drowns in rounding: take full steps */
        if (isfinite(Ut) && (Ut <= U + SOLVE_ARMIJO * gd || smax < SOLVE_FULL_STEP)) {
            memcpy(th + 1, trial + 1, (size_t)n * nn);
            evalst *sw = cur;
            cur = tmp;
            tmp = sw;
            continue;
        }
        double t = 0.5;
        for (;;) {
            for (int i = 1; i <= n; i++)
                trial[i] = th[i] + t * step[i - 1];
            Ut = energy(c, trial);
            if (isfinite(Ut) && Ut <= U + SOLVE_ARMIJO * t * gd)
                break;
            t *= 0.5;
            if (t < SOLVE_MIN_T)
                return -1;
        }
        memcpy(th + 1, trial + 1, (size_t)n * nn);
        if (!isfinite(eval(c, th, cur)))
            return -1;
    }
    return -1;
}

/* ---- geometry shared by the free gap and the tip state -------------------------------- */

static void setup(const kc_segment *s, const kc_anchor_params *a, const kc_elastic_params *e,
                  double l, double pipe_radius, chain2d *c)
{
    int n = e ? e->links : 4;
    c->n = n;
    c->h = a->sheet_length / n;
    c->kb = e ? kc_elastic_sheet_EI(a, e) / c->h : 0.0;
    c->T = a->foam_thick;
    c->Lf = a->foam_length;
    c->Kf = e ? e->foam_modulus * a->foam_thick * a->foam_width * a->foam_length : 0.0;
    c->sg = side_sign(a);
    c->Xc = s->R * cos(M_PI / s->p.N);
    c->Yc = a->top ? l : 0.0;
    c->Xw = sqrt(pipe_radius * pipe_radius - 0.25 * a->foam_width * a->foam_width);
}

/* Free face strains p, q at clamp angle psi and their psi-derivatives. */
static void free_pq(const chain2d *c, double Ls, double psi, double *p, double *q, double *dp,
                    double *dq)
{
    double sn = sin(psi), cn = cos(psi), T = c->T;
    *p = (c->Xc + Ls * cn - c->sg * 0.5 * T * sn - c->Xw) / T;
    *q = *p + c->Lf * cn / T;
    *dp = (-Ls * sn - c->sg * 0.5 * T * cn) / T;
    *dq = *dp - c->Lf * sn / T;
}

double kc_elastic_free_gap(const kc_segment *s, const kc_anchor_params *a, double l,
                           double pipe_radius, double *d1)
{
    chain2d c;
    setup(s, a, NULL, l, pipe_radius, &c);
    double dpsi, psi = kc_elastic_clamp_angle(s, a, l, &dpsi, NULL), p, q, dp, dq;
    free_pq(&c, a->sheet_length, psi, &p, &q, &dp, &dq);
    if (d1)
        *d1 = c.T * (q > p ? dq : dp) * dpsi;
    return c.T * fmax(p, q);
}

typedef struct {
    const kc_segment *s;
    const kc_anchor_params *a;
    double R;
} gap_ctx;

static double gap_fn(double l, void *v)
{
    const gap_ctx *g = v;
    return kc_elastic_free_gap(g->s, g->a, l, g->R, NULL);
}

int kc_elastic_onset(const kc_segment *s, const kc_anchor_params *a, double pipe_radius, double lo,
                     double hi, double *l_on, int max, int *n)
{
    *n = 0;
    if (!(isfinite(lo) && isfinite(hi) && lo < hi && lo >= s->l_geo_min && hi <= s->l_geo_max))
        return KC_EDOM;
    gap_ctx g = {s, a, pipe_radius};
    const int M = 400;
    double x0 = lo, f0 = gap_fn(lo, &g);
    for (int k = 1; k <= M; k++) {
        double x1 = lo + (hi - lo) * k / M, f1 = gap_fn(x1, &g);
        if (f0 == 0.0 && k == 1 && *n < max)
            l_on[(*n)++] = x0;
        if ((f0 < 0.0 && f1 > 0.0) || (f0 > 0.0 && f1 < 0.0) || (f1 == 0.0)) {
            double x = x1;
            if (f1 != 0.0) {
                double xr = kc_root_brent(gap_fn, &g, x0, f0, x1, f1, &onset_root_tol);
                if (isnan(xr) && isfinite(f0) && isfinite(f1))
                    return KC_ENOMEM; /* a bracket of finite values: no solver */
                if (!isnan(xr))
                    x = xr;
            }
            if (*n < max)
                l_on[(*n)++] = x;
        }
        x0 = x1;
        f0 = f1;
    }
    return KC_OK;
}

/* ---- the tip state -------------------------------------------------------------------- */

int kc_elastic_tip_at(const kc_segment *s, const kc_anchor_params *a, const kc_elastic_params *e,
                      int k, double l, double pipe_radius, kc_elastic_tip *out)
{
    return kc_elastic_tip_warm(s, a, e, k, l, pipe_radius, NULL, out);
}

/* The tip state; with d (NULL allowed) also the l-derivatives of the smooth fields (z,
 * normal, deflection, tip_rotation, foam_compression, contact_length, energy, sheet_tip,
 * sheet_radius; one-sided where a field has a kink) from the shape's sensitivity
 * dth/dl = -H^-1 (d grad / d psi0) psi0'. pq (NULL allowed) gets the face strains p, q. */
static int tip_eval_in(const kc_segment *s, const kc_anchor_params *a,
                       const kc_elastic_params *e, int k, double l, double pipe_radius,
                       kc_elastic_warm *warm, kc_elastic_tip *out, kc_elastic_tip *d, double *pqo,
                       double *ws)
{
    memset(out, 0, sizeof *out);
    if (d)
        memset(d, 0, sizeof *d);
    if (pqo)
        pqo[0] = pqo[1] = -1.0;
    const char *bad;
    if (kc_elastic_check(s, a, e, pipe_radius, &bad) || !isfinite(l))
        return KC_EDOM;
    chain2d c;
    setup(s, a, e, l, pipe_radius, &c);
    int n = c.n, N = s->p.N, j = a->count > 0 ? k * N / a->count : 0;
    double ang = 2.0 * M_PI * (j + 0.5) / N + (a->top ? kc_alpha_at_length(s, l) : 0.0);
    out->angle = remainder(ang, 2.0 * M_PI);
    out->radius = pipe_radius;
    double dpsi, d2psi, psi = kc_elastic_clamp_angle(s, a, l, &dpsi, &d2psi);
    double Ls = a->sheet_length, pf, qf, dpf, dqf;
    free_pq(&c, Ls, psi, &pf, &qf, &dpf, &dqf);
    out->free_gap = c.T * fmax(pf, qf);
    double tipf[2] = {c.Xc + Ls * cos(psi), c.Yc + Ls * sin(psi)};
    if (!(out->free_gap > 0.0)) {
        kc_anchor_tip t;
        kc_anchor_tip_at(s, a, k, l, &t);
        out->z = t.z;
        out->angle = t.angle;
        out->radius = t.radius;
        out->sheet_tip[0] = tipf[0];
        out->sheet_tip[1] = tipf[1];
        out->sheet_radius = hypot(fmax(c.Xc, tipf[0]), 0.5 * sheet_width(a, e));
        return KC_OK;
    }
    out->touching = 1;
    double th[KC_ELASTIC_MAX_LINKS + 1];
    evalst ev, other;
    double *H = evalst_bind(&other, evalst_bind(&ev, ws, n), n); /* n x n */
    th[0] = psi;
    int it = -1;
    if (warm && warm->n == n && warm->slope) { /* the previous shape carried along its slope */
        double dl = l - warm->l;
        for (int i = 1; i <= n; i++)
            th[i] = psi + warm->rel[i] + warm->drel[i] * dl;
        it = solve(&c, th, &ev, &other, H); /* fails at once, th untouched, where it is infeasible */
    }
    if (it < 0 && warm && warm->n == n) { /* the previous shape, turned with the clamp */
        for (int i = 1; i <= n; i++)
            th[i] = psi + warm->rel[i];
        it = solve(&c, th, &ev, &other, H);
    }
    if (it < 0) {
        start_shape(&c, th);
        it = solve(&c, th, &ev, &other, H);
    }
    if (it < 0)
        return KC_ENOCONV;
    if (warm) {
        warm->n = n;
        warm->slope = 0;
        for (int i = 1; i <= n; i++)
            warm->rel[i] = th[i] - psi;
    }
    out->iterations = it;
    const double *F = ev.F, *pq = ev.pq, *dp = ev.dp, *dq = ev.dq, U = ev.U;
    /* the deformed shape */
    double X = c.Xc + 0.5 * c.h * cos(th[0]), Y = c.Yc + 0.5 * c.h * sin(th[0]), Xmax = X;
    for (int i = 1; i < n; i++) {
        X += c.h * cos(th[i]);
        Y += c.h * sin(th[i]);
        Xmax = fmax(Xmax, X);
    }
    X += 0.5 * c.h * cos(th[n]);
    Y += 0.5 * c.h * sin(th[n]);
    Xmax = fmax(Xmax, X);
    out->sheet_radius = hypot(Xmax, 0.5 * sheet_width(a, e));
    out->sheet_tip[0] = X;
    out->sheet_tip[1] = Y;
    out->deflection = hypot(X - tipf[0], Y - tipf[1]);
    out->tip_rotation = th[n] - th[0];
    double Kf = c.Kf, Fs = F[1] + F[2], T = c.T, Lf = c.Lf;
    out->normal = Kf / T * Fs;
    out->foam_compression = T * fmax(fmax(pq[0], pq[1]), 0.0);
    double p = pq[0], q = pq[1];
    if (p > 0.0 && q > 0.0)
        out->contact_length = Lf;
    else
        out->contact_length = Lf * fmax(p, q) / fabs(q - p);
    /* resultant of the pressure: at s = F_q / (F_p + F_q) along the face */
    double sc = Fs > 0.0 ? F[2] / Fs : 1.0, ac = Lf * sc;
    out->z = Y + ac * sin(th[n]) + c.sg * 0.5 * T * cos(th[n]);
    out->energy = U;
    /* dU/dpsi0 by the envelope theorem, d2U/dpsi0^2 by the Schur complement */
    double kb = c.kb, s0 = sin(th[0]), c0 = cos(th[0]);
    double p0 = -0.5 * c.h * s0 / T, p00 = -0.5 * c.h * c0 / T;
    double U1 = -kb * (th[1] - th[0]) + Kf * Fs * p0;
    double U00 = kb + Kf * ((F[3] + 2.0 * F[4] + F[5]) * p0 * p0 + Fs * p00);
    double g0[KC_ELASTIC_MAX_LINKS] = {0}, x[KC_ELASTIC_MAX_LINKS];
    for (int i = 1; i <= n; i++)
        g0[i - 1] =
            (i == 1 ? -kb : 0.0) + Kf * p0 * ((F[3] + F[4]) * dp[i] + (F[4] + F[5]) * dq[i]);
    chol_solve(H, n, g0, x);
    double schur = 0.0;
    for (int i = 0; i < n; i++)
        schur += g0[i] * x[i];
    double U2 = U00 - schur;
    out->force = U1 * dpsi;
    out->stiffness = U2 * dpsi * dpsi + U1 * d2psi;
    if (pqo) {
        pqo[0] = p;
        pqo[1] = q;
    }
    if (!d)
        return KC_OK;
    /* sensitivities: t[i] = dth_i/dl, dth/dpsi0 = -H^-1 g0 */
    double t[KC_ELASTIC_MAX_LINKS + 1], h = c.h, sY = a->top ? 1.0 : 0.0;
    t[0] = dpsi;
    for (int i = 1; i <= n; i++)
        t[i] = -x[i - 1] * dpsi;
    if (warm) {
        warm->slope = 1;
        warm->l = l;
        for (int i = 1; i <= n; i++)
            warm->drel[i] = t[i] - t[0];
    }
    double dX = -0.5 * h * s0 * t[0], dY = sY + 0.5 * h * c0 * t[0], dXmax = dX;
    double Xr = c.Xc + 0.5 * h * c0, Xbest = Xr;
    double dpl = p0 * t[0], dql = p0 * t[0];
    for (int i = 1; i <= n; i++) {
        double w = i < n ? h : 0.5 * h;
        dX -= w * sin(th[i]) * t[i];
        dY += w * cos(th[i]) * t[i];
        Xr += w * cos(th[i]);
        if (Xr > Xbest) {
            Xbest = Xr;
            dXmax = dX;
        }
        dpl += dp[i] * t[i];
        dql += dq[i] * t[i];
    }
    d->sheet_tip[0] = dX;
    d->sheet_tip[1] = dY;
    d->sheet_radius = Xbest * dXmax / out->sheet_radius;
    double dtf0 = -Ls * sin(psi) * dpsi, dtf1 = sY + Ls * cos(psi) * dpsi;
    d->deflection =
        out->deflection > 0.0
            ? ((X - tipf[0]) * (dX - dtf0) + (Y - tipf[1]) * (dY - dtf1)) / out->deflection
            : 0.0;
    d->tip_rotation = t[n] - t[0];
    double dF1 = F[3] * dpl + F[4] * dql, dF2 = F[4] * dpl + F[5] * dql, dFs = dF1 + dF2;
    d->normal = Kf / T * dFs;
    d->foam_compression = q > p ? T * dql : T * dpl;
    if (p > 0.0 && q > 0.0)
        d->contact_length = 0.0;
    else {
        double mx = fmax(p, q), dmx = q > p ? dql : dpl, dd = q - p, ddd = dql - dpl;
        d->contact_length = Lf * (dmx * fabs(dd) - mx * (dd > 0 ? ddd : -ddd)) / (dd * dd);
    }
    double dac = Fs > 0.0 ? Lf * (dF2 * Fs - F[2] * dFs) / (Fs * Fs) : 0.0;
    double sn = sin(th[n]), cn = cos(th[n]);
    d->z = dY + dac * sn + (ac * cn - c.sg * 0.5 * T * sn) * t[n];
    d->energy = out->force;
    d->force = out->stiffness;
    return KC_OK;
}

/* tip_eval_in with its workspace (evalst_bind: two evaluations and a factor, ~2 kB for the
 * default 8 links). */
static int tip_eval(const kc_segment *s, const kc_anchor_params *a, const kc_elastic_params *e,
                    int k, double l, double pipe_radius, kc_elastic_warm *warm, kc_elastic_tip *out,
                    kc_elastic_tip *d, double *pqo)
{
    int n = e ? e->links : 4;
    if (n < 1 || n > KC_ELASTIC_MAX_LINKS) /* kc_elastic_check names it */
        n = KC_ELASTIC_MAX_LINKS;
    double *ws = malloc((2 * evalst_doubles(n) + (size_t)n * (size_t)n) * sizeof *ws);
    if (!ws)
        return KC_ENOMEM;
    int st = tip_eval_in(s, a, e, k, l, pipe_radius, warm, out, d, pqo, ws);
    free(ws);
    return st;
}

int kc_elastic_tip_warm(const kc_segment *s, const kc_anchor_params *a, const kc_elastic_params *e,
                        int k, double l, double pipe_radius, kc_elastic_warm *warm,
                        kc_elastic_tip *out)
{
    return tip_eval(s, a, e, k, l, pipe_radius, warm, out, NULL, NULL);
}

int kc_elastic_energy(const kc_segment *s, const kc_anchor_params *a, const kc_elastic_params *e,
                      double l, double pipe_radius, double *U, double *dU, double *d2U)
{
    double u = 0.0, f = 0.0, k = 0.0;
    int st = KC_OK;
    if (a->count > 0) {
        kc_elastic_tip t;
        st = kc_elastic_tip_at(s, a, e, 0, l, pipe_radius, &t);
        u = a->count * t.energy;
        f = a->count * t.force;
        k = a->count * t.stiffness;
    }
    if (U)
        *U = u;
    if (dU)
        *dU = f;
    if (d2U)
        *d2U = k;
    return st;
}

/* ---- the table ------------------------------------------------------------------------ */

#define NF KC_ELASTIC_TABLE_FIELDS

typedef struct {
    double l, u[3], f[NF], df[NF], pq[2];
    int onset; /* an onset/release node (the model evaluated just inside contact) */
} tnode;

static void tip_fields(const kc_elastic_tip *o, double f[NF])
{
    f[0] = o->z;
    f[1] = o->normal;
    f[2] = o->deflection;
    f[3] = o->tip_rotation;
    f[4] = o->foam_compression;
    f[5] = o->contact_length;
    f[6] = o->sheet_tip[0];
    f[7] = o->sheet_tip[1];
    f[8] = o->sheet_radius;
    f[9] = o->free_gap;
}

/* The model at l. At an onset (side = +1: contact above l, -1: below; 0: not an onset) the
 * one-sided limit: the fields from 1e-6 mm inside, carried to l by their derivatives (nearer
 * the onset the face strains drown in the solver's rounding), U = U' = 0 and U'' from
 * 1e-9 mm inside (it vanishes at the onset of a tilted face, jumps for a parallel one). */
static int tnode_eval(const kc_elastic_table *t, double l, int side, kc_elastic_warm *w, tnode *nd)
{
    kc_elastic_tip o, d;
    double dl = side * ONSET_FIELDS_IN, R = t->pipe_radius;
    int st = tip_eval(&t->s, &t->a, &t->e, 0, l + dl, R, w, &o, &d, nd->pq);
    if (st)
        return st;
    if (!o.touching)
        return KC_ENOCONV; /* a node of a contact interval must touch */
    nd->l = l;
    nd->onset = side != 0;
    tip_fields(&o, nd->f);
    tip_fields(&d, nd->df);
    kc_elastic_free_gap(&t->s, &t->a, l + dl, R, &nd->df[9]);
    nd->u[0] = o.energy;
    nd->u[1] = o.force;
    nd->u[2] = o.stiffness;
    if (side) {
        for (int k = 0; k < NF; k++)
            nd->f[k] -= nd->df[k] * dl;
        kc_elastic_tip o2;
        kc_elastic_warm w2 = *w;
        if ((st = tip_eval(&t->s, &t->a, &t->e, 0, l + side * ONSET_STIFF_IN, R, &w2, &o2, NULL, NULL)))
            return st;
        nd->u[0] = nd->u[1] = 0.0;
        nd->u[2] = o2.stiffness;
    }
    return KC_OK;
}

/* Panel coefficients in x = l - A.l from the Hermite data at both ends. */
static void quintic(const tnode *A, const tnode *B, double c[6])
{
    double h = B->l - A->l, D = B->u[0] - A->u[0] - h * (A->u[1] + 0.5 * h * A->u[2]),
           E = B->u[1] - A->u[1] - h * A->u[2], F = B->u[2] - A->u[2], h2 = h * h, h3 = h2 * h;
    c[0] = A->u[0];
    c[1] = A->u[1];
    c[2] = 0.5 * A->u[2];
    c[3] = (10.0 * D - 4.0 * E * h + 0.5 * F * h2) / h3;
    c[4] = (-15.0 * D + 7.0 * E * h - F * h2) / (h3 * h);
    c[5] = (6.0 * D - 3.0 * E * h + 0.5 * F * h2) / (h3 * h2);
}

static void cubic(double h, double f0, double d0, double f1, double d1, double c[4])
{
    double D = f1 - f0 - h * d0, E = d1 - d0;
    c[0] = f0;
    c[1] = d0;
    c[2] = (3.0 * D - E * h) / (h * h);
    c[3] = (-2.0 * D + E * h) / (h * h * h);
}

static void quintic_at(const double c[6], double x, double u[3])
{
    u[0] = c[0] + x * (c[1] + x * (c[2] + x * (c[3] + x * (c[4] + x * c[5]))));
    u[1] = c[1] + x * (2.0 * c[2] + x * (3.0 * c[3] + x * (4.0 * c[4] + x * 5.0 * c[5])));
    u[2] = 2.0 * c[2] + x * (6.0 * c[3] + x * (12.0 * c[4] + x * 20.0 * c[5]));
}

static double cubic_at(const double c[4], double x)
{
    return c[0] + x * (c[1] + x * (c[2] + x * c[3]));
}

typedef struct {
    kc_elastic_table *t;
    double tol_u[3], tol_f[NF];  /* the refinement's tolerances (the fields' also when they
                                    are not stored: the same nodes either way) */
    int status;
    double relax; /* the header's tolerances times this */
} tbuild;

/* mm, the narrowest panel but at a kink: below it the model's rounding (its solver stops at
 * 1e-12 rad) would drive the bisection */
#define KC_TABLE_HMIN 1e-4

/* Append the panel starting at node A (ending at B). */
static int tpanel(tbuild *b, const tnode *A, const tnode *B)
{
    kc_elastic_table *t = b->t;
    if (t->n >= KC_ELASTIC_TABLE_NODES - 1)
        return KC_ENOMEM;
    int i = t->n++;
    t->l[i] = A->l;
    t->contact[i] = 1;
    quintic(A, B, t->u[i]);
    double h = B->l - A->l;
    for (int k = 0; t->fields && k < NF; k++)
        cubic(h, A->f[k], A->df[k], B->f[k], B->df[k], t->f[i][k]);
    return KC_OK;
}

/* Does the kink of a field lie in the panel (the face's far end reaches the wall, or the
 * face turns parallel to it)? */
static int tkink(const tnode *A, const tnode *B)
{
    return (fmin(A->pq[0], A->pq[1]) > 0.0) != (fmin(B->pq[0], B->pq[1]) > 0.0) ||
           (A->pq[0] > A->pq[1]) != (B->pq[0] > B->pq[1]);
}

/* Refine [A, B] (A's shape in wA) and append its panels, A's first. */
static int trefine(tbuild *b, const tnode *A, const tnode *B, const kc_elastic_warm *wA, int depth)
{
    double h = B->l - A->l;
    int kink = tkink(A, B), edge = A->onset || B->onset;
    if (depth > TABLE_MAX_DEPTH || h < TABLE_KINK_H ||
        (!kink && h < (edge ? TABLE_EDGE_HMIN_REL * KC_TABLE_HMIN : KC_TABLE_HMIN)))
        return tpanel(b, A, B);
    tnode M;
    kc_elastic_warm wM = *wA;
    int st = tnode_eval(b->t, A->l + 0.5 * h, 0, &wM, &M);
    b->t->evaluations++;
    if (st)
        return st;
    int ok = !kink;
    if (ok) {
        double c[6], u[3], cf[4], x = M.l - A->l;
        quintic(A, B, c);
        quintic_at(c, x, u);
        for (int k = 0; k < 3 && ok; k++)
            ok = fabs(u[k] - M.u[k]) <= b->tol_u[k];
        for (int k = 0; k < NF && ok; k++) {
            cubic(h, A->f[k], A->df[k], B->f[k], B->df[k], cf);
            ok = fabs(cubic_at(cf, x) - M.f[k]) <= b->tol_f[k];
        }
    }
    if (ok) {
        if ((st = tpanel(b, A, &M)))
            return st;
        return tpanel(b, &M, B);
    }
    if ((st = trefine(b, A, &M, wA, depth + 1)))
        return st;
    return trefine(b, &M, B, &wM, depth + 1);
}

/* A contact interval [l0, l1]; on0/on1: that end is an onset. */
static int tinterval(tbuild *b, double l0, double l1, int on0, int on1)
{
    kc_elastic_table *t = b->t;
    int m = (int)ceil((l1 - l0) / KC_ELASTIC_TABLE_COARSE);
    if (m > KC_ELASTIC_TABLE_NODES)
        return KC_ENOMEM;
    /* the coarse pass, warm from the deep end (the end that is not an onset) */
    tnode *cn = malloc((size_t)(m + 1) * sizeof *cn);
    kc_elastic_warm *cw = malloc((size_t)(m + 1) * sizeof *cw);
    int st = KC_OK;
    if (!cn || !cw) {
        free(cn);
        free(cw);
        return KC_ENOMEM;
    }
    kc_elastic_warm w;
    memset(&w, 0, sizeof w);
    int from_hi = on0 && !on1;
    for (int g = 0; g <= m && !st; g++) {
        int j = from_hi ? m - g : g;
        double l = j == 0 ? l0 : j == m ? l1 : l0 + (l1 - l0) * j / m;
        int side = (j == 0 && on0) ? 1 : (j == m && on1) ? -1 : 0;
        st = tnode_eval(t, l, side, &w, &cn[j]);
        t->evaluations++;
        cw[j] = w;
    }
    if (!st) {
        /* tolerances from the coarse pass's scales */
        double su[3] = {0, 0, 0}, sf[NF] = {0};
        for (int j = 0; j <= m; j++) {
            for (int k = 0; k < 3; k++)
                su[k] = fmax(su[k], fabs(cn[j].u[k]));
            for (int k = 0; k < NF; k++)
                sf[k] = fmax(sf[k], fabs(cn[j].f[k]));
        }
        static const double ru[3] = {1e-9, 1e-8, 1e-5}, rf = 3e-6; /* the header's */
        for (int k = 0; k < 3; k++)
            b->tol_u[k] = fmax(b->relax * ru[k] * su[k], TABLE_TOL_FLOOR);
        for (int k = 0; k < NF; k++)
            b->tol_f[k] = b->relax * rf;
        b->tol_f[1] = fmax(b->relax * rf * sf[1], TABLE_TOL_FLOOR);
        b->tol_f[5] = INFINITY; /* contact length: kinks located by tkink */
        b->tol_f[8] = INFINITY; /* sheet radius: a max over the joints */
        b->tol_f[9] = INFINITY; /* free gap: a max over the face's ends */
        for (int j = 0; j < m && !st; j++)
            st = trefine(b, &cn[j], &cn[j + 1], &cw[j], 0);
    }
    free(cn);
    free(cw);
    return st;
}

static void tindex(kc_elastic_table *t);

/* One pass of the table build over the breakpoints br[0..nb) with b's tolerances. */
static int table_pass(kc_elastic_table *t, tbuild *bp, const double *br, int nb)
{
    const kc_segment *s = &t->s;
    const kc_anchor_params *a = &t->a;
    double pipe_radius = t->pipe_radius, hi = t->hi;
    tbuild b = *bp;
    int st = KC_OK;
    for (int k = 0; k + 1 < nb && !st; k++) {
        double l0 = br[k], l1 = br[k + 1];
        if (!(l1 > l0))
            continue;
        if (a->count > 0 && kc_elastic_free_gap(s, a, 0.5 * (l0 + l1), pipe_radius, NULL) > 0.0) {
            /* an end is an onset when kc_elastic_onset found it or the free anchor does not
             * reach the wall there */
            st = tinterval(&b, l0, l1,
                           k > 0 || !(kc_elastic_free_gap(s, a, l0, pipe_radius, NULL) > 0.0),
                           k + 2 < nb || !(kc_elastic_free_gap(s, a, l1, pipe_radius, NULL) > 0.0));
        } else {
            if (t->n >= KC_ELASTIC_TABLE_NODES - 1)
                st = KC_ENOMEM;
            else {
                t->contact[t->n] = 0; /* a free panel */
                t->l[t->n++] = l0;
            }
        }
    }
    if (!st) {
        t->contact[t->n] = 0;
        t->l[t->n] = hi; /* the end node (no panel) */
        t->n++;
        tindex(t);
    }
    return st;
}

static int table_build(kc_elastic_table *t, const kc_segment *s, const kc_anchor_params *a,
                       const kc_elastic_params *e, double pipe_radius, double lo, double hi,
                       int fields)
{
    /* the header only: the node arrays are written as the build fills them (a memset of
     * the 388 kB would cost as much as 15 model solves, and every page of it a fault) */
    t->n = 0;
    t->n_onsets = 0;
    t->fields = fields;
    t->evaluations = 0;
    t->s = *s;
    t->a = *a;
    t->e = *e;
    t->pipe_radius = pipe_radius;
    t->angle0 = remainder(M_PI / s->p.N, 2.0 * M_PI);
    t->lo = lo;
    t->hi = hi;
    const char *bad;
    if (kc_elastic_check(s, a, e, pipe_radius, &bad) ||
        !(isfinite(lo) && isfinite(hi) && lo < hi && lo >= s->l_geo_min && hi <= s->l_geo_max))
        return KC_EDOM;
    double br[KC_ELASTIC_TABLE_ONSETS + 2];
    int nb = 0, st;
    br[nb++] = lo;
    if ((st = kc_elastic_onset(s, a, pipe_radius, lo, hi, br + 1, KC_ELASTIC_TABLE_ONSETS, &nb)))
        return st;
    t->n_onsets = nb;
    memcpy(t->onsets, br + 1, (size_t)nb * sizeof *br);
    nb++;
    if (br[nb - 1] < hi)
        br[nb++] = hi;
    /* a design whose state the model resolves only coarsely (a nearly limp sheet: its
     * solution carries rounding on the bisection's scale) gets looser tolerances, up to
     * 1e4 x the header's, rather than no table; t->relax says which */
    for (double relax = 1.0; relax <= TABLE_RELAX_MAX; relax *= TABLE_RELAX_STEP) {
        t->n = 0;
        t->relax = relax;
        st = table_pass(t, &(tbuild){t, {0}, {0}, KC_OK, relax}, br, nb);
        if (st != KC_ENOMEM)
            break;
    }
    if (st) {
        t->n = 0;
        t->n_onsets = 0;
        return st;
    }
    return KC_OK;
}

int kc_elastic_table_build(kc_elastic_table *t, const kc_segment *s, const kc_anchor_params *a,
                           const kc_elastic_params *e, double pipe_radius, double lo, double hi)
{
    return table_build(t, s, a, e, pipe_radius, lo, hi, 1);
}

int kc_elastic_table_build_energy(kc_elastic_table *t, const kc_segment *s,
                                  const kc_anchor_params *a, const kc_elastic_params *e,
                                  double pipe_radius, double lo, double hi)
{
    return table_build(t, s, a, e, pipe_radius, lo, hi, 0);
}

int kc_elastic_table_onsets(const kc_elastic_table *t, double *l_on, int max, int *n)
{
    *n = 0;
    if (t->n < 2)
        return KC_EDOM;
    for (int k = 0; k < t->n_onsets && k < max; k++)
        l_on[(*n)++] = t->onsets[k];
    return KC_OK;
}

/* The panel holding l: l[i] <= l < l[i + 1] (the last panel holds hi); -1 outside. A
 * uniform bucket index narrows the binary search to the panels of l's bucket. */
static int tfind(const kc_elastic_table *t, double l)
{
    if (!(t->n >= 2 && l >= t->lo && l <= t->hi))
        return -1;
    int b = (int)((l - t->lo) * t->bscale);
    if (b >= KC_ELASTIC_TABLE_BUCKETS)
        b = KC_ELASTIC_TABLE_BUCKETS - 1;
    int lo = t->bucket[b], hi = t->bucket[b + 1] + 1; /* l[lo] <= l, panel index < hi */
    if (hi > t->n - 1)
        hi = t->n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) >> 1;
        if (t->l[mid] <= l)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/* bucket[b] = the panel holding the bucket's start lo + b (hi - lo) / BUCKETS */
static void tindex(kc_elastic_table *t)
{
    t->bscale = KC_ELASTIC_TABLE_BUCKETS / (t->hi - t->lo);
    int i = 0;
    for (int b = 0; b <= KC_ELASTIC_TABLE_BUCKETS; b++) {
        double x = t->lo + b / t->bscale;
        while (i + 2 < t->n && t->l[i + 1] <= x)
            i++;
        t->bucket[b] = i;
    }
}

int kc_elastic_table_energy(const kc_elastic_table *t, double l, double *U, double *dU, double *d2U)
{
    double u[3] = {0.0, 0.0, 0.0};
    int i = tfind(t, l), st = i < 0 ? KC_EDOM : KC_OK;
    if (i >= 0 && t->contact[i]) {
        double c = t->a.count;
        quintic_at(t->u[i], l - t->l[i], u);
        u[0] *= c;
        u[1] *= c;
        u[2] *= c;
    }
    if (U)
        *U = u[0];
    if (dU)
        *dU = u[1];
    if (d2U)
        *d2U = u[2];
    return st;
}

int kc_elastic_table_load(const void *ctx, double l, double *U, double *dU, double *d2U)
{
    return kc_elastic_table_energy(ctx, l, U, dU, d2U);
}

int kc_elastic_table_tip(const kc_elastic_table *t, double l, kc_elastic_tip *out)
{
    int i = tfind(t, l);
    if (i < 0) {
        memset(out, 0, sizeof *out);
        return KC_EDOM;
    }
    if (!t->fields || !t->contact[i] || (l == t->l[i] && i > 0 && !t->contact[i - 1]))
        return kc_elastic_tip_at(&t->s, &t->a, &t->e, 0, l, t->pipe_radius, out);
    double x = l - t->l[i], u[3], f[NF];
    quintic_at(t->u[i], x, u);
    for (int k = 0; k < NF; k++)
        f[k] = cubic_at(t->f[i][k], x);
    memset(out, 0, sizeof *out);
    out->touching = 1;
    out->z = f[0];
    out->normal = f[1];
    out->deflection = f[2];
    out->tip_rotation = f[3];
    out->foam_compression = f[4];
    out->contact_length = f[5];
    out->sheet_tip[0] = f[6];
    out->sheet_tip[1] = f[7];
    out->sheet_radius = f[8];
    out->free_gap = f[9];
    out->energy = u[0];
    out->force = u[1];
    out->stiffness = u[2];
    out->radius = t->pipe_radius;
    out->angle =
        t->a.top ? remainder(t->angle0 + kc_alpha_at_length(&t->s, l), 2.0 * M_PI) : t->angle0;
    return KC_OK;
}

void kc_elastic_table_free(kc_elastic_table *t)
{
    if (t)
        t->n = 0;
}
