/* Generalized Kresling segment: geometry (eqs. 1-8) and truss-frame energy (eq. 9).
 *
 * Everything is written in the half angles of theta = alpha + 2 phi, so that one energy
 * evaluation costs a handful of square roots and no trigonometric call, and so that the
 * limits at the ends of the monotonic range (theta = 0: geometric maximum; theta = pi:
 * lambda = 1 puts state (0) there) are taken analytically rather than as 0/0. */
#include "model/kresling.h"

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <gsl/gsl_machine.h>
#include <gsl/gsl_math.h> /* M_PI */

#include "model/roots.h"

/* Tolerances and sampling of the segment's derived quantities. */
/* Sign changes of E'' (inflections) and E' (the barrier top) are searched on KC_INFL_SAMPLES
 * uniform points and GEO_SAMPLES geometric ones next to each end, at 2^-(GEO_EXP + 1) ..
 * 2^-(GEO_EXP + GEO_SAMPLES) of the range (2^-10 .. 2^-49: at lambda = 1 the spinodal piece
 * next to the contracted stop is only hundredths of a mm wide). */
#define KC_INFL_SAMPLES 512
#define GEO_SAMPLES 40
#define GEO_EXP 9
/* Their roots by Brent to 4 machine epsilons of the length (no absolute part: lengths are
 * > 0); 200 iterations only stop a bracket that never closes. */
static const kc_root_tol k_root_tol = {0.0, 4.0 * GSL_DBL_EPSILON, 200};
/* E'' at lambda = 1 exactly at L0 (0/0): the sign of the one-sided limit, read 1e-6 of L0
 * above it (E'' ~ (l - L0)^(-1/2) there, so the sign is settled well before). */
#define LAMBDA1_PROBE 1e-6
/* kc_segment_P_min: the smallest R keeps R^2 a normal double, with a margin of 1e-12 (the
 * radius from P rounds). */
#define P_MIN_MARGIN 1e-12

static double sq(double x)
{
    return x * x;
}

/* l^2 - L0^2 = 2 R^2 (cos theta - cos theta0), written as a product for accuracy. */
static double length_at_theta(const kc_segment *s, double th)
{
    double l2 = sq(s->p.L0) - 4.0 * sq(s->R) * sin(0.5 * (th + s->th0)) * sin(0.5 * (th - s->th0));
    return l2 > 0.0 ? sqrt(l2) : 0.0;
}

double kc_length_at_alpha(const kc_segment *s, double alpha)
{
    return length_at_theta(s, alpha + 2.0 * s->phi);
}

double kc_crease_at_alpha(const kc_segment *s, double alpha)
{
    double l = kc_length_at_alpha(s, alpha);
    return sqrt(4.0 * sq(s->R) * sq(sin(0.5 * alpha)) + l * l);
}

/* Half-angle cosine and sine of theta at length l (mm). */
static void half_angles(const kc_segment *s, double l, double *ch, double *sh)
{
    double d = (l - s->p.L0) * (l + s->p.L0) / (2.0 * sq(s->R));
    double opu = 2.0 * sq(s->c0h) + d; /* 1 + cos theta */
    double omu = 2.0 * sq(s->s0h) - d; /* 1 - cos theta */
    *ch = sqrt(fmax(opu, 0.0) * 0.5);
    *sh = sqrt(fmax(omu, 0.0) * 0.5);
}

double kc_alpha_at_length(const kc_segment *s, double l)
{
    double ch, sh;
    half_angles(s, l, &ch, &sh);
    return 2.0 * atan2(sh, ch) - 2.0 * s->phi;
}

/* E, dE/dl, d2E/dl2 with b^2 - B_g^2 = D = -8 R^2 sin(phi) C S,
 * C = cos((theta + theta0)/2 - phi), S = sin((theta - theta0)/2). */
static void energy_raw(const kc_segment *s, double l, double *E, double *dE, double *d2E)
{
    double ch, sh;
    half_angles(s, l, &ch, &sh);
    double R2 = sq(s->R), Bg = s->B_g, sphi = s->sphi, cphi = s->cphi;
    double sin_th = 2.0 * sh * ch, cos_th = ch * ch - sh * sh;
    double c_thphi = cos_th * cphi + sin_th * sphi; /* cos(theta - phi) */
    double C = ch * s->cpsi - sh * s->spsi;
    double S = sh * s->c0h - ch * s->s0h;
    double D = -8.0 * R2 * sphi * C * S;
    double b = sqrt(sq(Bg) + D);
    double eps = D / (Bg * (b + Bg));
    *E = 0.5 * eps * eps;
    if (sh == 0.0 || l >= s->l_geo_max) { /* geometric maximum: dl/dalpha = 0, it locks */
        *dE = INFINITY;
        *d2E = INFINITY;
        return;
    }
    /* q = S / sin(theta); for theta0 = pi, S = -cos(theta/2) exactly and q = -1/(2 sin(theta/2)) */
    double q = s->th0_is_pi ? -1.0 / (2.0 * sh) : S / sin_th;
    *dE = -32.0 * R2 * l * sq(sphi) * C * c_thphi * q / (2.0 * b * sq(Bg) * (b + Bg));
    if (sin_th == 0.0) {
        *d2E = NAN; /* filled in by the caller from the one-sided limit */
        return;
    }
    double Dl = 4.0 * l * sphi * c_thphi / sin_th;
    double Dll = 4.0 * sphi * (c_thphi / sin_th + l * l * cphi / (R2 * sin_th * sin_th * sin_th));
    *d2E = Dl * Dl / (4.0 * b * b * b * Bg) + eps * Dll / (2.0 * b * Bg);
}

void kc_energy(const kc_segment *s, double l, double *E, double *dE, double *d2E)
{
    double e, de, dde;
    energy_raw(s, l, &e, &de, &dde);
    if (isnan(dde)) { /* lambda = 1 at l = L0: E'' ~ (l - L0)^(-1/2); keep its sign */
        double e2, de2, dde2;
        energy_raw(s, l * (1.0 + LAMBDA1_PROBE), &e2, &de2, &dde2);
        dde = copysign(INFINITY, dde2);
    }
    if (E)
        *E = e;
    if (dE)
        *dE = de;
    if (d2E)
        *d2E = dde;
}

double kc_energy_E(const kc_segment *s, double l)
{
    double E;
    kc_energy(s, l, &E, NULL, NULL);
    return E;
}

void kc_force(const kc_segment *s, double l, double *F, double *k)
{
    double dE, d2E;
    kc_energy(s, l, NULL, &dE, &d2E);
    if (F)
        *F = s->p.K * dE;
    if (k)
        *k = s->p.K * d2E;
}

/* --- initialisation ------------------------------------------------------------------- */

static double fn_d2E(double l, void *ctx)
{
    double d2E;
    kc_energy(ctx, l, NULL, NULL, &d2E);
    return d2E;
}

static double fn_dE(double l, void *ctx)
{
    double dE;
    kc_energy(ctx, l, NULL, &dE, NULL);
    return dE;
}

/* Sign changes of f on the open interval (a, b), refined by Brent: sampled at n uniform
 * points plus geometric points near both ends (at lambda = 1 the spinodal piece next to the
 * contracted stop is only hundredths of a mm wide). */
static int sign_changes(double (*f)(double, void *), void *ctx, double a, double b, int n,
                        double *roots, int max_roots)
{
    enum { GEO = GEO_SAMPLES };
    double x[KC_INFL_SAMPLES + 2 * GEO + 2];
    int m = 0;
    for (int k = GEO; k >= 1; k--)
        x[m++] = a + (b - a) * ldexp(1.0, -k - GEO_EXP);
    for (int i = 1; i <= n; i++)
        x[m++] = a + (b - a) * i / (n + 1);
    for (int k = 1; k <= GEO; k++)
        x[m++] = b - (b - a) * ldexp(1.0, -k - GEO_EXP);
    int count = 0;
    double f0 = f(x[0], ctx);
    for (int i = 1; i < m && count < max_roots; i++) {
        double f1 = f(x[i], ctx);
        if ((f0 < 0.0) != (f1 < 0.0) && isfinite(f0) && isfinite(f1))
            roots[count++] = kc_root_brent(f, ctx, x[i - 1], f0, x[i], f1, &k_root_tol);
        f0 = f1;
    }
    return count;
}

void kc_segment_stop_ranges(const kc_segment_params *p, double lmin_range[2],
                            double lmax_range[2])
{
    kc_segment s;
    kc_segment_params q = *p;
    q.l_min = q.l_max = NAN;
    const char *bad;
    if (kc_segment_check(&s, &q, 0, &bad) != KC_OK) { /* N, P, lambda, L0 or K out of range */
        lmin_range[0] = lmin_range[1] = lmax_range[0] = lmax_range[1] = NAN;
        return;
    }
    lmin_range[0] = s.l_geo_min;
    lmin_range[1] = p->L0;
    lmax_range[0] = s.bistable ? s.l1 : p->L0;
    lmax_range[1] = s.l_geo_max;
}

double kc_segment_P_min(int N, double L0)
{
    double two_sin = 2.0 * sin(M_PI / N); /* P = R 2 sin(pi / N) */
    return two_sin * fmax(KC_R_MIN_PER_L0 * L0, sqrt(DBL_MIN) * (1.0 + P_MIN_MARGIN));
}

static int fail(const char **bad, const char *field, int status)
{
    if (bad)
        *bad = field;
    return status;
}

int kc_segment_check(kc_segment *s, const kc_segment_params *p, int require_bistable,
                     const char **bad)
{
    if (bad)
        *bad = NULL;
    if (p->N < 3 || p->N > 64)
        return fail(bad, "N", KC_EDOM);
    if (!(p->P > 0.0) || !isfinite(p->P))
        return fail(bad, "P", KC_EDOM);
    if (!(p->lambda > 0.0 && p->lambda <= 1.0))
        return fail(bad, "lambda", KC_EDOM);
    if (!(p->L0 > 0.0) || !isfinite(p->L0))
        return fail(bad, "L0", KC_EDOM);
    if (!(p->K > 0.0) || !isfinite(p->K))
        return fail(bad, "K", KC_EDOM);
    s->p = *p;
    s->bistable = p->lambda > 0.5;
    if (require_bistable && !s->bistable)
        return fail(bad, "lambda", KC_ENOTBISTABLE);

    double lam = p->lambda;
    s->phi = M_PI / p->N;
    s->gamma = M_PI / 2.0 - s->phi;
    s->R = 0.5 * p->P / sin(s->phi);
    if (!(s->R >= KC_R_MIN_PER_L0 * p->L0) || !(sq(s->R) >= DBL_MIN))
        return fail(bad, "P", KC_EDOM);
    s->D_i = 2.0 * s->R * cos(s->gamma - lam * s->gamma);
    s->B_i = sqrt(sq(p->P) + sq(s->D_i) - 2.0 * p->P * s->D_i * cos(lam * s->gamma));
    s->D_g = sqrt(sq(s->D_i) + sq(p->L0));
    s->B_g = sqrt(sq(s->B_i) + sq(p->L0));
    s->theta_g = acos((sq(p->P) + sq(s->D_g) - sq(s->B_g)) / (2.0 * p->P * s->D_g));
    s->alpha0 = 2.0 * lam * s->gamma;
    s->alpha1 = 2.0 * (1.0 - lam) * s->gamma;
    s->th0_is_pi = lam == 1.0;
    s->th0 = s->th0_is_pi ? M_PI : s->alpha0 + 2.0 * s->phi;
    s->c0h = s->th0_is_pi ? 0.0 : cos(0.5 * s->th0);
    s->s0h = s->th0_is_pi ? 1.0 : sin(0.5 * s->th0);
    s->c0 = sq(s->c0h) - sq(s->s0h);
    s->sphi = sin(s->phi);
    s->cphi = cos(s->phi);
    s->spsi = sin(0.5 * s->th0 - s->phi);
    s->cpsi = cos(0.5 * s->th0 - s->phi);
    s->l_geo_max = length_at_theta(s, 0.0);
    s->l_geo_min = s->th0_is_pi ? p->L0 : length_at_theta(s, M_PI);
    s->l1 = s->bistable ? kc_length_at_alpha(s, s->alpha1) : NAN;

    double lmin_lo = s->l_geo_min, lmax_lo = s->bistable ? s->l1 : p->L0;
    s->lo = isnan(p->l_min) ? p->L0 : p->l_min;
    s->hi = isnan(p->l_max) ? s->l_geo_max : p->l_max;
    /* the lower end of the monotonic range is excluded unless state (0) sits on it */
    if (!(s->lo <= p->L0) || !(s->lo >= lmin_lo))
        return fail(bad, "l_min", KC_EDOM);
    if (!(s->hi >= lmax_lo && s->hi <= s->l_geo_max))
        return fail(bad, "l_max", KC_EDOM);
    s->n_infl = 0;
    s->l_top = NAN;
    s->barrier = NAN;
    return KC_OK;
}

int kc_segment_init(kc_segment *s, const kc_segment_params *p, int require_bistable,
                    const char **bad)
{
    int st = kc_segment_check(s, p, require_bistable, bad);
    if (st != KC_OK)
        return st;
    s->n_infl = sign_changes(fn_d2E, s, s->lo, s->hi, KC_INFL_SAMPLES, s->infl, 4);
    if (s->bistable) {
        double top[2];
        int n = sign_changes(fn_dE, s, p->L0, s->l1, KC_INFL_SAMPLES, top, 2);
        if (n >= 1) {
            s->l_top = top[0];
            s->barrier = kc_energy_E(s, s->l_top);
        }
    }
    return KC_OK;
}
