/* One Kresling segment: analytic identities, derivatives against finite differences,
 * scale invariance, the N and lambda ranges, and every parameter error. */
#include <float.h>
#include <math.h>
#include <string.h>
#include <gsl/gsl_errno.h>

#include "model/kresling.h"
#include "tests/check.h"

static kc_segment make(int N, double P, double lambda, double L0)
{
    kc_segment_params p = {N, P, lambda, L0, NAN, NAN, 1000.0};
    kc_segment s;
    const char *bad;
    int st = kc_segment_init(&s, &p, 1, &bad);
    CHECK(st == KC_OK);
    return s;
}

/* b(alpha0) = b(alpha1) = B_g and E = 0 at both states, to machine precision; l(alpha0) = L0;
 * B_i equals the chord 2 R sin(lambda gamma) (law of cosines vs inscribed angle). */
static void test_states(void)
{
    const double lams[] = {0.5 + 1e-6, 0.55, 0.6, 0.7, 0.8, 0.9, 0.99, 1.0};
    for (int N = 3; N <= 24; N++)
        for (size_t k = 0; k < sizeof lams / sizeof lams[0]; k++)
            for (int j = 0; j < 2; j++) {
                kc_segment s = make(N, j ? 10.0 : 30.0, lams[k], j ? 2.0 : 15.0);
                double tol = 8 * DBL_EPSILON * s.B_g;
                CHECK_NEAR(kc_crease_at_alpha(&s, s.alpha0), s.B_g, tol);
                CHECK_NEAR(kc_crease_at_alpha(&s, s.alpha1), s.B_g, tol);
                CHECK_NEAR(kc_length_at_alpha(&s, s.alpha0), s.p.L0, 8 * DBL_EPSILON * s.p.L0);
                CHECK(kc_energy_E(&s, s.p.L0) <= 1e-30);
                CHECK(kc_energy_E(&s, s.l1) <= 1e-30);
                CHECK_NEAR(s.B_i, 2.0 * s.R * sin(s.p.lambda * s.gamma), 16 * DBL_EPSILON * s.B_i);
                CHECK(s.l1 > s.p.L0);
                /* the geometric maximum: the valley crease is axial, l = D_g */
                CHECK_NEAR(s.l_geo_max, s.D_g, 16 * DBL_EPSILON * s.D_g);
                /* theta_g: triangle (P, D_g, B_g) */
                double c = (s.p.P * s.p.P + s.D_g * s.D_g - s.B_g * s.B_g) / (2 * s.p.P * s.D_g);
                CHECK_NEAR(cos(s.theta_g), c, 1e-14);
                /* barrier: E' = 0 at its top, the largest E on a grid between the states */
                double dE;
                kc_energy(&s, s.l_top, NULL, &dE, NULL);
                double Emax = 0.0;
                for (int g = 1; g < 2000; g++)
                    Emax = fmax(Emax, kc_energy_E(&s, s.p.L0 + (s.l1 - s.p.L0) * g / 2000.0));
                CHECK(s.barrier > 0.0);
                CHECK(s.barrier >= Emax * (1.0 - 1e-12));
                CHECK(s.barrier <= Emax * (1.0 + 1e-3));
                CHECK(fabs(dE) * (s.l1 - s.p.L0) <= 1e-8 * s.barrier);
            }
}

/* lambda = 1: state (0) on the end of the monotonic range. alpha1 = 0, and the force at L0
 * is finite with the limit R^2 L0 sin^2(2 phi) / B_g^4 (derived by hand from eqs. 6-9). */
static void test_lambda_one(void)
{
    for (int N = 3; N <= 24; N += 3) {
        kc_segment s = make(N, 30.0, 1.0, 15.0);
        CHECK_NEAR(s.alpha1, 0.0, 1e-15);
        CHECK_NEAR(s.l_geo_min, s.p.L0, 1e-12);
        double dE, d2E;
        kc_energy(&s, s.p.L0, NULL, &dE, &d2E);
        double expect = s.R * s.R * s.p.L0 * pow(sin(2 * s.phi), 2) / pow(s.B_g, 4);
        CHECK_REL(dE, expect, 1e-12);
        CHECK(isinf(d2E)); /* E'' ~ (l - L0)^(-1/2) */
        /* and the one-sided limit of E' from above converges to it */
        double dE1;
        kc_energy(&s, s.p.L0 + 1e-9, NULL, &dE1, NULL);
        CHECK_REL(dE1, expect, 1e-3);
    }
}

/* Central difference of E (order 0) or of E' (order 1) at l with step h. */
static double cdiff(const kc_segment *s, double l, double h, int order)
{
    double Ep, dEp, Em, dEm;
    kc_energy(s, l + h, &Ep, &dEp, NULL);
    kc_energy(s, l - h, &Em, &dEm, NULL);
    return order ? (dEp - dEm) / (2 * h) : (Ep - Em) / (2 * h);
}

/* Analytic E' and E'' against central differences of E and E'. */
static void test_derivatives(void)
{
    const double lams[] = {0.55, 0.7, 0.8, 1.0};
    for (int N = 3; N <= 24; N += 7)
        for (size_t k = 0; k < 4; k++) {
            kc_segment s = make(N, 30.0, lams[k], 12.0);
            for (int g = 1; g < 40; g++) {
                double l = s.lo + (s.hi - s.lo) * g / 40.0, h = 1e-4 * (s.hi - s.lo);
                double E, dE, d2E;
                kc_energy(&s, l, &E, &dE, &d2E);
                /* Richardson-extrapolated central differences: error O(h^4) */
                double fd1 = (4.0 * cdiff(&s, l, h / 2, 0) - cdiff(&s, l, h, 0)) / 3.0;
                double fd2 = (4.0 * cdiff(&s, l, h / 2, 1) - cdiff(&s, l, h, 1)) / 3.0;
                CHECK_NEAR(dE, fd1, 1e-8 * (fabs(dE) + fabs(d2E) * (s.hi - s.lo)));
                CHECK_NEAR(d2E, fd2, 1e-6 * (fabs(d2E) + fabs(dE) / (s.hi - s.lo)));
                double F, kk;
                kc_force(&s, l, &F, &kk);
                CHECK_NEAR(F, s.p.K * dE, 1e-15 * fabs(F));
                CHECK_NEAR(kk, s.p.K * d2E, 1e-15 * fabs(kk));
            }
            /* the inflections are sign changes of E'' */
            for (int i = 0; i < s.n_infl; i++) {
                double a, b, d = 1e-6 * (s.hi - s.lo);
                kc_energy(&s, s.infl[i] - d, NULL, NULL, &a);
                kc_energy(&s, s.infl[i] + d, NULL, NULL, &b);
                CHECK((a < 0) != (b < 0));
            }
        }
}

/* alpha(l) inverts l(alpha) on the monotonic range. */
static void test_inverse(void)
{
    kc_segment s = make(8, 30.0, 0.8, 15.0);
    for (int g = 0; g <= 50; g++) {
        double a = s.alpha1 + (s.alpha0 - s.alpha1) * g / 50.0;
        CHECK_NEAR(kc_alpha_at_length(&s, kc_length_at_alpha(&s, a)), a, 1e-12);
    }
}

/* Scaling P, L0 and the stops by k scales every length by k; E is invariant, E' ~ 1/k. */
static void test_scale(void)
{
    const double k = 3.7;
    kc_segment_params p = {8, 30.0, 0.8, 15.0, 14.0, 70.0, 1000.0}, q = p;
    q.P *= k;
    q.L0 *= k;
    q.l_min *= k;
    q.l_max *= k;
    kc_segment a, b;
    const char *bad;
    CHECK(kc_segment_init(&a, &p, 1, &bad) == KC_OK);
    CHECK(kc_segment_init(&b, &q, 1, &bad) == KC_OK);
    CHECK_REL(b.l1, k * a.l1, 1e-13);
    CHECK_REL(b.l_top, k * a.l_top, 1e-12);
    CHECK_REL(b.barrier, a.barrier, 1e-12);
    CHECK_NEAR(b.alpha1, a.alpha1, 1e-14);
    CHECK(a.n_infl == b.n_infl);
    for (int i = 0; i < a.n_infl; i++)
        CHECK_REL(b.infl[i], k * a.infl[i], 1e-12);
    double dEa, dEb;
    kc_energy(&a, 40.0, NULL, &dEa, NULL);
    kc_energy(&b, 40.0 * k, NULL, &dEb, NULL);
    CHECK_REL(dEb * k, dEa, 1e-12);
}

/* Monostable and invalid parameters: statuses and the offending field. */
static void test_errors(void)
{
    struct {
        kc_segment_params p;
        int require, status;
        const char *field;
    } cases[] = {
        {{2, 30, 0.8, 15, NAN, NAN, 1000}, 1, KC_EDOM, "N"},
        {{65, 30, 0.8, 15, NAN, NAN, 1000}, 1, KC_EDOM, "N"},
        {{8, 0, 0.8, 15, NAN, NAN, 1000}, 1, KC_EDOM, "P"},
        {{8, INFINITY, 0.8, 15, NAN, NAN, 1000}, 1, KC_EDOM, "P"},
        {{8, 30, 0.0, 15, NAN, NAN, 1000}, 1, KC_EDOM, "lambda"},
        {{8, 30, 1.0000001, 15, NAN, NAN, 1000}, 1, KC_EDOM, "lambda"},
        {{8, 30, NAN, 15, NAN, NAN, 1000}, 1, KC_EDOM, "lambda"},
        {{8, 30, 0.8, -1, NAN, NAN, 1000}, 1, KC_EDOM, "L0"},
        {{8, 30, 0.8, 15, NAN, NAN, 0}, 1, KC_EDOM, "K"},
        {{8, 30, 0.5, 15, NAN, NAN, 1000}, 1, KC_ENOTBISTABLE, "lambda"},
        {{8, 30, 0.4, 15, NAN, NAN, 1000}, 1, KC_ENOTBISTABLE, "lambda"},
        {{8, 30, 0.8, 15, 15.5, NAN, 1000}, 1, KC_EDOM, "l_min"},
        {{8, 30, 0.8, 15, -1, NAN, 1000}, 1, KC_EDOM, "l_min"},
        {{8, 30, 0.8, 15, NAN, 60, 1000}, 1, KC_EDOM, "l_max"},
        {{8, 30, 0.8, 15, NAN, 80, 1000}, 1, KC_EDOM, "l_max"},
        {{8, 30, 1.0, 15, 14.9, NAN, 1000}, 1, KC_EDOM, "l_min"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        kc_segment s;
        const char *bad = NULL;
        int st = kc_segment_init(&s, &cases[i].p, cases[i].require, &bad);
        CHECK(st == cases[i].status);
        CHECK(bad && !strcmp(bad, cases[i].field));
        bad = NULL; /* the checks of a definition (kc_segment_check) refuse the same */
        CHECK(kc_segment_check(&s, &cases[i].p, cases[i].require, &bad) == cases[i].status);
        CHECK(bad && !strcmp(bad, cases[i].field));
    }
    /* monostable quantities are available when asked for */
    kc_segment_params p = {8, 30, 0.4, 15, NAN, NAN, 1000};
    kc_segment s;
    const char *bad;
    CHECK(kc_segment_init(&s, &p, 0, &bad) == KC_OK);
    CHECK(!s.bistable && isnan(s.l1) && isnan(s.barrier));
    CHECK(kc_energy_E(&s, 15.0) <= 1e-30);
    double dE;
    kc_energy(&s, 30.0, NULL, &dE, NULL);
    CHECK(dE > 0.0); /* monostable: energy rises away from state (0) */
    /* the allowed stop ranges are what init accepts */
    double r1[2], r2[2];
    kc_segment_params q = {8, 30, 0.8, 15, NAN, NAN, 1000};
    kc_segment_stop_ranges(&q, r1, r2);
    q.l_min = r1[0];
    q.l_max = r2[1];
    CHECK(kc_segment_init(&s, &q, 1, &bad) == KC_OK);
    q.l_min = r1[1];
    q.l_max = r2[0];
    CHECK(kc_segment_init(&s, &q, 1, &bad) == KC_OK);
    q.l_max = nextafter(r2[0], 0.0);
    CHECK(kc_segment_init(&s, &q, 1, &bad) == KC_EDOM);
}

/* kc_segment_check: kc_segment_init's geometry and stops without the inflections and the
 * barrier (the definition's checks use it; crawl path set each segment up six times). */
static void test_check(void)
{
    kc_segment_params ps[] = {{8, 30, 0.8, 15, NAN, NAN, 1000}, {8, 30, 0.6, 5, NAN, NAN, 5000},
                              {8, 30, 1.0, 15, NAN, NAN, 1000}, {6, 20, 0.4, 10, NAN, 30, 1000},
                              {8, 30, 0.8, 15, 10, 70, 1000}};
    for (size_t i = 0; i < sizeof ps / sizeof ps[0]; i++) {
        kc_segment a, b;
        const char *bad_a = "x", *bad_b = "x";
        int req = ps[i].lambda > 0.5;
        CHECK(kc_segment_init(&a, &ps[i], req, &bad_a) == KC_OK && !bad_a);
        CHECK(kc_segment_check(&b, &ps[i], req, &bad_b) == KC_OK && !bad_b);
        CHECK(b.n_infl == 0 && isnan(b.l_top) && isnan(b.barrier));
        CHECK(!a.bistable || (a.n_infl >= 1 && isfinite(a.l_top)));
        /* everything else is the same, bit for bit */
        CHECK(!memcmp(&a.p, &b.p, sizeof a.p) && a.bistable == b.bistable);
        const double x[] = {a.phi, a.gamma, a.R, a.D_i, a.B_i, a.D_g, a.B_g, a.theta_g,
                            a.alpha0, a.alpha1, a.l1, a.l_geo_min, a.l_geo_max, a.lo, a.hi,
                            a.th0, a.c0, a.s0h, a.c0h, a.sphi, a.cphi, a.spsi, a.cpsi};
        const double y[] = {b.phi, b.gamma, b.R, b.D_i, b.B_i, b.D_g, b.B_g, b.theta_g,
                            b.alpha0, b.alpha1, b.l1, b.l_geo_min, b.l_geo_max, b.lo, b.hi,
                            b.th0, b.c0, b.s0h, b.c0h, b.sphi, b.cphi, b.spsi, b.cpsi};
        for (size_t k = 0; k < sizeof x / sizeof x[0]; k++)
            CHECK(x[k] == y[k] || (isnan(x[k]) && isnan(y[k])));
    }
    /* the stop ranges of parameters the model refuses are NAN, not uninitialised */
    kc_segment_params q = {2, 30, 0.8, 15, NAN, NAN, 1000};
    double r1[2], r2[2];
    kc_segment_stop_ranges(&q, r1, r2);
    CHECK(isnan(r1[0]) && isnan(r1[1]) && isnan(r2[0]) && isnan(r2[1]));
}

static void test_handler(const char *reason, const char *file, int line, int gsl_errno)
{
    (void)reason;
    (void)file;
    (void)line;
    (void)gsl_errno;
}

/* kc_segment_init (its Brent roots run with GSL's handler off) restores the caller's
 * handler: it once switched it off for the whole process. So do the stop ranges, which
 * initialise a segment inside. */
static void test_gsl_handler(void)
{
    gsl_error_handler_t *old = gsl_set_error_handler(test_handler);
    kc_segment_params p = {8, 30, 1.0, 15, NAN, NAN, 1000}; /* lambda = 1: the most roots */
    kc_segment s;
    const char *bad;
    CHECK(kc_segment_init(&s, &p, 1, &bad) == KC_OK && s.n_infl >= 1);
    CHECK(gsl_set_error_handler(test_handler) == test_handler);
    p.N = 2; /* an early error return */
    CHECK(kc_segment_init(&s, &p, 1, &bad) == KC_EDOM);
    CHECK(gsl_set_error_handler(test_handler) == test_handler);
    p.N = 8;
    double r1[2], r2[2];
    kc_segment_stop_ranges(&p, r1, r2);
    CHECK(gsl_set_error_handler(old) == test_handler);
}

static const check_case cases[] = {
    CHECK_CASE(test_states),
    CHECK_CASE(test_lambda_one),
    CHECK_CASE(test_derivatives),
    CHECK_CASE(test_inverse),
    CHECK_CASE(test_scale),
    CHECK_CASE(test_errors),
    CHECK_CASE(test_check),
    CHECK_CASE(test_gsl_handler),
};

int main(int argc, char **argv)
{
    return check_main(argc, argv, cases, CHECK_COUNT(cases));
}
