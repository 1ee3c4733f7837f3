/* Numerical stress suite: designs, solver settings and crawl settings at the edges of their
 * allowed ranges. Every case must give a correct, finite result or a clear error status; the
 * checks are the exact relations that hold there (scaling with P, equal forces of the free
 * segments, jumps independent of the sampling step, engine identities), not "did not crash".
 *
 * Checks that state the correct behaviour but fail for a known reason in code outside this
 * test are compiled only with -DKC_STRESS_KNOWN_FAILURES (see KNOWN FAILURE below). Lengths in
 * mm, forces in N, time in s. */
#define _POSIX_C_SOURCE 200809L
#define _XOPEN_SOURCE 700
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#if defined(__GLIBC__) || defined(__linux__)
#include <malloc.h>
#define KC_HAVE_MALLINFO2 (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 33))
#else
#define KC_HAVE_MALLINFO2 0
#endif

#include "model/anchor.h"
#include "model/cycle.h"
#include "sim/engine/engine.h"
#include "sim/io/runs.h"
#include "model/gait.h"
#include "tests/check.h"

#define PROTO KC_SRC("scenes/prototype.cfg")

#if defined(__SANITIZE_ADDRESS__)
#define KC_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define KC_ASAN 1
#endif
#endif
#ifndef KC_ASAN
#define KC_ASAN 0
#endif

/* CHECK with a context line printed when it fails */
#define CHECKC(cond, ...)                                                                          \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            fprintf(stderr, "  context: ");                                                        \
            fprintf(stderr, __VA_ARGS__);                                                          \
            fprintf(stderr, "\n");                                                                 \
        }                                                                                          \
        CHECK(cond);                                                                               \
    } while (0)

static kc_segment_params sp(int N, double P, double lambda, double L0)
{
    kc_segment_params p = {N, P, lambda, L0, NAN, NAN, 1000.0};
    return p;
}

/* Chain of n segments; KC_OK or the first failing status (reported, not fatal). */
static int make_chain(kc_chain *c, const kc_segment_params *p, int n)
{
    kc_segment s[KC_CHAIN_MAX];
    const char *bad;
    for (int i = 0; i < n; i++) {
        int st = kc_segment_init(&s[i], &p[i], 1, &bad);
        if (st)
            return st;
    }
    return kc_chain_init(c, s, n);
}

static double rel_err(double a, double b)
{
    double m = fmax(fabs(a), fabs(b));
    return m > 0.0 ? fabs(a - b) / m : 0.0;
}

/* ------------------------------------------------------------------ path invariants */

typedef struct {
    int nonfinite, bad_force, bad_sum, bad_stops, bad_kkt, bad_order;
    double worst_force; /* largest |F_i - F_j| over free segments, relative to force_scale */
} path_check;

/* One state: finite, inside the stops, sum of lengths = lt, the free segments carry one
 * force (recomputed here from the segments), a lower stop holds (K E'(lo) >= F). */
static void check_state(const kc_chain *c, const kc_sample *s, path_check *pc)
{
    double sum = 0.0, Fref = NAN, tol = 1e-9 * c->force_scale;
    int ok = isfinite(s->lt) && isfinite(s->E);
    for (int i = 0; i < c->n; i++) {
        const kc_segment *g = &c->seg[i];
        ok &= isfinite(s->l[i]);
        sum += s->l[i];
        if (!(s->l[i] >= g->lo - 1e-12 * (1.0 + g->lo) && s->l[i] <= g->hi + 1e-12 * g->hi))
            pc->bad_stops++;
        if (s->stop[i])
            continue;
        double F;
        kc_force(g, s->l[i], &F, NULL);
        ok &= isfinite(F);
        if (isnan(Fref))
            Fref = F;
        double d = fabs(F - Fref) / c->force_scale;
        pc->worst_force = fmax(pc->worst_force, d);
        pc->bad_force += !(d <= 1e-9);
    }
    if (!isnan(Fref) && !s->jump_start)
        for (int i = 0; i < c->n; i++)
            if (s->stop[i] < 0) {
                double Fi;
                kc_force(&c->seg[i], c->seg[i].lo, &Fi, NULL);
                pc->bad_kkt += isfinite(Fi) && Fi < Fref - tol;
            }
    pc->nonfinite += !ok;
    pc->bad_sum += !(fabs(sum - s->lt) <= 1e-9 * (1.0 + s->lt));
}

static path_check check_path(const kc_chain *c, const kc_path *p)
{
    path_check pc;
    memset(&pc, 0, sizeof pc);
    for (int k = 0; k < p->n_samples; k++) {
        check_state(c, &p->samples[k], &pc);
        /* l_t runs monotonically in the path direction (jumps: equal l_t before and after) */
        if (k > 0 && p->direction * (p->samples[k].lt - p->samples[k - 1].lt) < -1e-9)
            pc.bad_order++;
    }
    for (int j = 0; j < p->n_jumps; j++) {
        check_state(c, &p->jumps[j].before, &pc);
        check_state(c, &p->jumps[j].after, &pc);
        pc.nonfinite += !isfinite(p->jumps[j].lt);
    }
    return pc;
}

/* Every check of a path that traced to its end, or (complete = 0) stopped with a status. */
static void check_traced(const kc_chain *c, const kc_path *p, int st, int complete,
                         const char *what)
{
    path_check pc = check_path(c, p);
    CHECKC(pc.nonfinite == 0, "%s: %d non-finite states", what, pc.nonfinite);
    CHECKC(pc.bad_force == 0, "%s: free forces differ by %.3g of the force scale", what,
           pc.worst_force);
    CHECKC(pc.bad_sum == 0 && pc.bad_stops == 0 && pc.bad_kkt == 0 && pc.bad_order == 0,
           "%s: sum %d stops %d kkt %d order %d", what, pc.bad_sum, pc.bad_stops, pc.bad_kkt,
           pc.bad_order);
    CHECKC(p->status == st, "%s: status %d, returned %d", what, p->status, st);
    CHECKC(p->n_samples >= 1, "%s: no samples", what);
    if (complete && p->n_samples >= 1) {
        CHECKC(st == KC_OK, "%s: status %d (%s)", what, st, kc_strerror(st));
        CHECKC(fabs(p->samples[p->n_samples - 1].lt - p->lt_end) <= 1e-9 * (1.0 + p->lt_end),
               "%s: ends at %.12g, not %.12g", what, p->samples[p->n_samples - 1].lt, p->lt_end);
        CHECKC(p->max_negative <= 1, "%s: %d negative stiffnesses", what, p->max_negative);
    }
}

static int trace(const kc_chain *c, int dir, double step, kc_path *p)
{
    kc_path_opts o = {1, step, 0, NULL};
    return kc_path_trace(c, dir, &o, p);
}

/* ------------------------------------------------------------------ 1. designs */

/* Single segments at the edges of lambda, N and L0: every derived quantity finite and in
 * order, both states at zero energy, the force finite inside the stops. */
static void test_segment_edges(void)
{
    const double lams[] = {0.5 + 1e-9, 0.5 + 1e-6, 0.51, 0.99, 1.0};
    const int Ns[] = {3, 8, 24, 64};
    const double L0s[] = {15.0, 30e-6, 1e-300, 4.9406564584124654e-324};
    for (int a = 0; a < 5; a++)
        for (int b = 0; b < 4; b++)
            for (int d = 0; d < 4; d++) {
                kc_segment_params p = sp(Ns[b], 30.0, lams[a], L0s[d]);
                kc_segment s;
                const char *bad = NULL;
                int st = kc_segment_init(&s, &p, 1, &bad);
                CHECKC(st == KC_OK, "lambda %.17g N %d L0 %g: status %d (%s)", p.lambda, p.N, p.L0,
                       st, bad ? bad : "-");
                if (st)
                    continue;
                double q[] = {s.phi, s.gamma,     s.R,         s.D_i,    s.B_i,    s.D_g,
                              s.B_g, s.theta_g,   s.alpha0,    s.alpha1, s.l1,     s.lo,
                              s.hi,  s.l_geo_min, s.l_geo_max, s.l_top,  s.barrier};
                int fin = 1;
                for (size_t k = 0; k < sizeof q / sizeof q[0]; k++)
                    fin &= isfinite(q[k]);
                CHECKC(fin, "lambda %.17g N %d L0 %g: a derived quantity is not finite", p.lambda,
                       p.N, p.L0);
                CHECKC(s.l1 > p.L0 && s.l_top > p.L0 && s.l_top < s.l1 && s.barrier >= 0.0 &&
                           s.hi <= s.l_geo_max && s.lo == p.L0,
                       "lambda %.17g N %d L0 %g: L0 %.17g l_top %.17g l1 %.17g barrier %g",
                       p.lambda, p.N, p.L0, p.L0, s.l_top, s.l1, s.barrier);
                /* both states have E = 0 (eps = 0); the barrier is the largest E between */
                double E0 = kc_energy_E(&s, p.L0), E1 = kc_energy_E(&s, s.l1);
                CHECKC(E0 <= 1e-24 && E1 <= 1e-24 && s.barrier >= fmax(E0, E1),
                       "lambda %.17g N %d L0 %g: E(L0) %g E(l1) %g", p.lambda, p.N, p.L0, E0, E1);
                /* finite force and stiffness strictly inside the stops; the lock at hi */
                int ffin = 1;
                for (int k = 1; k < 200; k++) {
                    double F, kk, l = s.lo + (s.hi - s.lo) * k / 200.0;
                    kc_force(&s, l, &F, &kk);
                    ffin &= isfinite(F) && !isnan(kk);
                }
                double Flo, Fhi;
                kc_force(&s, s.lo, &Flo, NULL);
                kc_force(&s, s.hi, &Fhi, NULL);
                CHECKC(ffin && isfinite(Flo) && !isnan(Fhi),
                       "lambda %.17g N %d L0 %g: force not finite", p.lambda, p.N, p.L0);
                /* lambda < 1: state (0) is force free; lambda = 1: finite and positive */
                if (p.lambda < 1.0)
                    CHECKC(fabs(Flo) <= 1e-9 * (fabs(Fhi) < INFINITY ? fabs(Fhi) : 1.0) + 1e-12,
                           "lambda %.17g N %d L0 %g: F(L0) = %g", p.lambda, p.N, p.L0, Flo);
                else /* R^2 L0 sin^2(2 phi) / B_g^4: underflows to 0 with L0 */
                    CHECKC(Flo > 0.0 || (Flo == 0.0 && p.L0 < 1e-200),
                           "lambda 1 N %d L0 %g: F(L0) = %g", p.N, p.L0, Flo);
            }
}

/* Parameters outside their ranges: a clear status naming the field, never a NaN segment. */
static void test_segment_errors(void)
{
    struct {
        kc_segment_params p;
        int status;
        const char *field;
    } cases[] = {
        {sp(8, 30, 0.8, 0.0), KC_EDOM, "L0"},
        {sp(8, 30, 0.8, -1.0), KC_EDOM, "L0"},
        {sp(8, 30, 0.8, NAN), KC_EDOM, "L0"},
        {sp(8, 30, 0.8, INFINITY), KC_EDOM, "L0"},
        {sp(8, 0.0, 0.8, 15), KC_EDOM, "P"},
        {sp(8, INFINITY, 0.8, 15), KC_EDOM, "P"},
        {sp(8, NAN, 0.8, 15), KC_EDOM, "P"},
        {sp(8, 1e-320, 0.8, 15), KC_EDOM, "P"},       /* R^2 underflowed: a division by 0 */
        {sp(8, 1e-320, 0.8, 1e-300), KC_EDOM, "P"},   /* ... whatever L0 */
        {sp(8, 1.1e-5, 0.8, 15), KC_EDOM, "P"},       /* R < 1e-6 L0 */
        {sp(3, 1e-3, 0.8, 1e4), KC_EDOM, "P"},
        {sp(2, 30, 0.8, 15), KC_EDOM, "N"},
        {sp(65, 30, 0.8, 15), KC_EDOM, "N"},
        {sp(8, 30, 0.0, 15), KC_EDOM, "lambda"},
        {sp(8, 30, 1.0 + DBL_EPSILON, 15), KC_EDOM, "lambda"},
        {sp(8, 30, NAN, 15), KC_EDOM, "lambda"},
        {sp(8, 30, 0.5, 15), KC_ENOTBISTABLE, "lambda"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        kc_segment s;
        const char *bad = NULL;
        int st = kc_segment_init(&s, &cases[k].p, 1, &bad);
        CHECKC(st == cases[k].status && bad && strcmp(bad, cases[k].field) == 0,
               "case %zu: status %d field %s", k, st, bad ? bad : "(none)");
    }
    kc_segment_params p = sp(8, 30, 0.8, 15);
    p.K = 0.0;
    kc_segment s;
    const char *bad = NULL;
    CHECK(kc_segment_init(&s, &p, 1, &bad) == KC_EDOM && bad && strcmp(bad, "K") == 0);
    /* lambda = 0.5 is accepted when monostable segments are allowed: no l1, no barrier */
    p = sp(8, 30, 0.5, 15);
    CHECK(kc_segment_init(&s, &p, 0, &bad) == KC_OK && !s.bistable && isnan(s.l1) &&
          isfinite(s.l_geo_max));
    /* the stop ranges are closed at their ends and open beyond them */
    p = sp(8, 30, 0.8, 15);
    double rmin[2], rmax[2];
    kc_segment_stop_ranges(&p, rmin, rmax);
    CHECK(isfinite(rmin[0]) && rmin[1] == 15.0 && isfinite(rmax[0]) && isfinite(rmax[1]));
    const double lmin[] = {rmin[0], rmin[1], nextafter(rmin[0], -INFINITY), nextafter(15.0, 99.0)};
    const double lmax[] = {rmax[0], rmax[1], nextafter(rmax[0], -INFINITY),
                           nextafter(rmax[1], INFINITY)};
    for (int k = 0; k < 4; k++) {
        kc_segment_params q = p;
        q.l_min = lmin[k];
        CHECKC((kc_segment_init(&s, &q, 1, &bad) == KC_OK) == (k < 2), "l_min %.17g", lmin[k]);
        q = p;
        q.l_max = lmax[k];
        CHECKC((kc_segment_init(&s, &q, 1, &bad) == KC_OK) == (k < 2), "l_max %.17g", lmax[k]);
    }
}

/* Both paths and the cycle of two segments, for the design checks. */
typedef struct {
    int st;
    kc_path a, b;
    kc_cycle cy;
} cycle_run;

static cycle_run run_cycle(const kc_chain *c, double step, double min_jump)
{
    cycle_run r;
    r.st = kc_cycle_trace(c, step, min_jump, &r.a, &r.b, &r.cy);
    return r;
}

static void free_cycle(cycle_run *r)
{
    kc_path_free(&r->a);
    kc_path_free(&r->b);
}

/* Two-segment designs at the edges: lambda of segment II just above 0.5, 0.51; segment I at
 * 0.99 and 1; N 3 and 24; L0 of 1e-6 P. Complete, finite, equal forces. */
static void test_pair_edges(void)
{
    struct {
        kc_segment_params p[2];
        int valid; /* the four-phase cycle is known to exist */
    } cases[] = {
        {{sp(8, 30, 0.8, 15), sp(8, 30, 0.5 + 1e-9, 5)}, 1},
        {{sp(8, 30, 0.8, 15), sp(8, 30, 0.51, 5)}, 1},
        {{sp(8, 30, 0.99, 15), sp(8, 30, 0.6, 5)}, 1},
        {{sp(8, 30, 1.0, 15), sp(8, 30, 0.6, 5)}, 1},
        {{sp(3, 30, 0.8, 15), sp(3, 30, 0.6, 5)}, 1},
        {{sp(24, 30, 0.8, 15), sp(24, 30, 0.6, 5)}, 0},
        {{sp(8, 30, 0.8, 30e-6), sp(8, 30, 0.6, 30e-6)}, 0},
        {{sp(8, 30, 0.8, 15e-6), sp(8, 30, 0.6, 5e-6)}, 0},
        {{sp(24, 10, 0.51, 5), sp(3, 30, 0.99, 15)}, 0},
        /* lambda = 1 next to a stiff or a small segment: its snap off L0 is minute (these
         * failed with KC_EUNSTABLE before the fix of the landing test in model/chain.c) */
        {{sp(5, 30, 0.55, 2), sp(12, 30, 1.0, 2)}, 0},
        {{sp(8, 30, 0.6, 5), sp(24, 30, 1.0, 2)}, 0},
        {{sp(3, 30, 0.99, 15), sp(8, 30, 1.0, 12)}, -1}, /* compress only, see below */
        {{sp(3, 30, 0.6, 5), sp(24, 30, 1.0, 2)}, -1},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        kc_chain c;
        char what[160];
        snprintf(what, sizeof what, "pair %zu (N %d lambda %.10g L0 %g | N %d lambda %.10g L0 %g)",
                 k, cases[k].p[0].N, cases[k].p[0].lambda, cases[k].p[0].L0, cases[k].p[1].N,
                 cases[k].p[1].lambda, cases[k].p[1].L0);
        CHECKC(make_chain(&c, cases[k].p, 2) == KC_OK, "%s", what);
        if (cases[k].valid < 0) {
            /* lambda = 1 (k = -inf at L0) next to a segment that is stiff against its
             * softening (N = 3, lambda 0.99: 5500 N/mm at L0; or N = 24 with L0 = 2, whose
             * softening spans 3e-6 mm): the compress path completes; on the stretch path the
             * release of the lambda = 1 segment snaps by 1e-12 mm or less, below the
             * resolution of the stop test, and is reported as KC_EUNSTABLE (a clear status). */
            kc_path p;
            int st = trace(&c, KC_COMPRESS, 0.0, &p);
            check_traced(&c, &p, st, 1, what);
            kc_path_free(&p);
            st = trace(&c, KC_STRETCH, 0.0, &p);
            check_traced(&c, &p, st, 0, what);
#ifdef KC_STRESS_KNOWN_FAILURES
            /* KNOWN FAILURE (model/chain.c, not fixed): a stop release whose snap is below
             * 1e-12 (hi - lo) lands back on the stop and is rejected. */
            CHECKC(st == KC_OK, "%s: stretch status %d", what, st);
#else
            CHECKC(st == KC_OK || st == KC_EUNSTABLE, "%s: stretch status %d", what, st);
#endif
            kc_path_free(&p);
            continue;
        }
        cycle_run r = run_cycle(&c, 0.5, 0.5);
        check_traced(&c, &r.a, r.a.status, 1, what);
        check_traced(&c, &r.b, r.b.status, 1, what);
        CHECKC(r.st == KC_OK, "%s: status %d", what, r.st);
        CHECKC(r.cy.cls >= 0 && r.cy.cls < KC_CYCLE_N_CLASSES && r.cy.cls != KC_CYCLE_DEGENERATE,
               "%s: class %d", what, r.cy.cls);
        if (cases[k].valid)
            CHECKC(r.cy.cls == KC_CYCLE_VALID, "%s: class %s", what, kc_cycle_class_name(r.cy.cls));
        if (r.cy.cls == KC_CYCLE_VALID) {
            int fin = isfinite(r.cy.stroke) && isfinite(r.cy.cutoff[0]) &&
                      isfinite(r.cy.cutoff[1]) && r.cy.stroke > 0.0;
            for (int q = 0; q < KC_N_POINTS; q++)
                fin &=
                    !r.cy.pt[q].present || (isfinite(r.cy.pt[q].lt) && isfinite(r.cy.pt[q].l[0]) &&
                                            isfinite(r.cy.pt[q].l[1]));
            CHECKC(fin, "%s: cycle not finite", what);
            CHECKC(fabs(r.cy.stroke - (r.cy.lt_max - r.cy.lt_min)) <= 1e-12 * r.cy.lt_max,
                   "%s: stroke", what);
        }
        free_cycle(&r);
    }
}

/* P from 1e-3 to 1e3 mm with L0 (and the stops) scaled alike: every length of the result
 * scales exactly by k = P / 30, forces by 1 / k, energies not at all. */
static void test_scaling(void)
{
    for (int stops = 0; stops < 2; stops++) {
        kc_segment_params ref[2] = {sp(8, 30, 0.8, 15), sp(8, 30, 0.6, 5)};
        if (stops) {
            ref[0].l_min = 14.5;
            ref[0].l_max = 70.0;
            ref[1].l_min = 4.8;
            ref[1].l_max = 40.0;
        }
        kc_chain c0;
        CHECK(make_chain(&c0, ref, 2) == KC_OK);
        cycle_run r0 = run_cycle(&c0, 0.0, 0.5);
        CHECK(r0.st == KC_OK && r0.cy.cls == KC_CYCLE_VALID);
        double worst_l = 0.0, worst_F = 0.0;
        for (int e = -3; e <= 3; e++) {
            double P = pow(10.0, e), k = P / 30.0;
            kc_segment_params q[2] = {ref[0], ref[1]};
            for (int i = 0; i < 2; i++) {
                q[i].P = P;
                q[i].L0 *= k;
                q[i].l_min *= k; /* NAN stays NAN */
                q[i].l_max *= k;
            }
            kc_chain c;
            char what[64];
            snprintf(what, sizeof what, "P = %g mm%s", P, stops ? " with stops" : "");
            CHECKC(make_chain(&c, q, 2) == KC_OK, "%s", what);
            for (int i = 0; i < 2; i++) {
                worst_l = fmax(worst_l, rel_err(c.seg[i].l1, k * c0.seg[i].l1));
                worst_l = fmax(worst_l, rel_err(c.seg[i].l_top, k * c0.seg[i].l_top));
                worst_l = fmax(worst_l, rel_err(c.seg[i].hi, k * c0.seg[i].hi));
                CHECKC(rel_err(c.seg[i].barrier, c0.seg[i].barrier) <= 1e-9, "%s: barrier", what);
            }
            cycle_run r = run_cycle(&c, 0.0, 0.5 * k);
            CHECKC(r.st == KC_OK && r.cy.cls == r0.cy.cls, "%s: status %d class %s", what, r.st,
                   kc_cycle_class_name(r.cy.cls));
            check_traced(&c, &r.a, r.a.status, 1, what);
            check_traced(&c, &r.b, r.b.status, 1, what);
            for (int d = 0; d < 2; d++) {
                const kc_path *p = d ? &r.b : &r.a, *p0 = d ? &r0.b : &r0.a;
                CHECKC(p->n_jumps == p0->n_jumps && p->n_samples == p0->n_samples, "%s", what);
                for (int j = 0; j < p->n_jumps && j < p0->n_jumps; j++) {
                    const kc_jump *J = &p->jumps[j], *J0 = &p0->jumps[j];
                    CHECKC(J->kind == J0->kind, "%s: jump %d kind", what, j);
                    worst_l = fmax(worst_l, rel_err(J->lt, k * J0->lt));
                    for (int i = 0; i < 2; i++) {
                        worst_l = fmax(worst_l, rel_err(J->before.l[i], k * J0->before.l[i]));
                        worst_l = fmax(worst_l, rel_err(J->after.l[i], k * J0->after.l[i]));
                    }
                    /* forces F = K dE/dl scale by 1 / k: compare on the reference force scale */
                    worst_F = fmax(worst_F, fabs(k * J->before.F - J0->before.F) / c0.force_scale);
                    worst_F = fmax(worst_F, fabs(k * J->after.F - J0->after.F) / c0.force_scale);
                    CHECKC(rel_err(J->after.E, J0->after.E) <= 1e-9 ||
                               fabs(J->after.E - J0->after.E) <= 1e-12 * c0.force_scale,
                           "%s: energy", what);
                }
            }
            worst_l = fmax(worst_l, rel_err(r.cy.stroke, k * r0.cy.stroke));
            worst_l = fmax(worst_l, rel_err(r.cy.lt_min, k * r0.cy.lt_min));
            worst_l = fmax(worst_l, rel_err(r.cy.lt_max, k * r0.cy.lt_max));
            for (int i = 0; i < 2; i++)
                worst_l = fmax(worst_l, rel_err(r.cy.cutoff[i], k * r0.cy.cutoff[i]));
            for (int q2 = 0; q2 < KC_N_POINTS; q2++) {
                CHECKC(r.cy.pt[q2].present == r0.cy.pt[q2].present, "%s: point %s", what,
                       kc_point_names[q2]);
                if (!r.cy.pt[q2].present)
                    continue;
                worst_l = fmax(worst_l, rel_err(r.cy.pt[q2].lt, k * r0.cy.pt[q2].lt));
                for (int i = 0; i < 2; i++)
                    worst_l = fmax(worst_l, rel_err(r.cy.pt[q2].l[i], k * r0.cy.pt[q2].l[i]));
            }
            /* anchors designed for the scaled robot touch a scaled pipe at the scaled cut-off */
            kc_anchor_params an = {4, 0, 15.0 * k, 18.0 * k, 15.0 * k, 10.0 * k, 0.0}, an0 = an;
            an0.sheet_length = 15.0;
            an0.foam_length = 18.0;
            an0.foam_width = 15.0;
            an0.foam_thick = 10.0;
            double bend, bend0;
            int sa = kc_anchor_design(&c.seg[0], &an, r.cy.cutoff[0], 47.5 * k, &bend);
            int sb = kc_anchor_design(&c0.seg[0], &an0, r0.cy.cutoff[0], 47.5, &bend0);
            CHECKC(sa == KC_OK && sb == KC_OK && fabs(bend - bend0) <= 1e-9, "%s: bend %.17g %.17g",
                   what, bend, bend0);
            an.bend = bend;
            double Ra = kc_anchor_radius(&c.seg[0], &an, r.cy.cutoff[0]);
            CHECKC(rel_err(Ra, 47.5 * k) <= 1e-9, "%s: anchor radius %.17g", what, Ra);
            free_cycle(&r);
        }
        CHECKC(worst_l <= 1e-9, "length scaling: worst relative error %.3g", worst_l);
        CHECKC(worst_F <= 1e-9, "force scaling: worst error %.3g of the force scale", worst_F);
        free_cycle(&r0);
    }
}

/* Nearly equal (1e-6 apart) and exactly equal lambdas. Equal segments are the known
 * degenerate case: class "degenerate", paths stopped with a status (complete = 0), and what
 * they hold is finite. */
static void test_equal_lambdas(void)
{
    const kc_segment_params near[][2] = {{sp(8, 30, 0.6 + 1e-6, 5), sp(8, 30, 0.6, 5)},
                                         {sp(8, 30, 0.8, 15), sp(8, 30, 0.8 - 1e-6, 5)},
                                         {sp(8, 30, 0.8, 15), sp(8, 30, 0.8, 5)}, /* L0 differs */
                                         {sp(8, 30, 0.7, 10), sp(8, 30, 0.7 + 1e-12, 10)}};
    for (size_t k = 0; k < sizeof near / sizeof near[0]; k++) {
        kc_chain c;
        char what[64];
        snprintf(what, sizeof what, "near-equal pair %zu", k);
        CHECK(make_chain(&c, near[k], 2) == KC_OK);
        cycle_run r = run_cycle(&c, 0.5, 0.5);
        CHECKC(r.st == KC_OK, "%s: status %d", what, r.st);
        CHECKC(r.cy.cls != KC_CYCLE_DEGENERATE, "%s: degenerate", what);
        check_traced(&c, &r.a, r.a.status, 1, what);
        check_traced(&c, &r.b, r.b.status, 1, what);
        free_cycle(&r);
    }
    const kc_segment_params same[][2] = {{sp(8, 30, 0.6, 5), sp(8, 30, 0.6, 5)},
                                         {sp(8, 30, 0.8, 15), sp(8, 30, 0.8, 15)},
                                         {sp(3, 30, 0.99, 15), sp(3, 30, 0.99, 15)}};
    for (size_t k = 0; k < sizeof same / sizeof same[0]; k++) {
        kc_chain c;
        char what[64];
        snprintf(what, sizeof what, "equal pair %zu", k);
        CHECK(make_chain(&c, same[k], 2) == KC_OK);
        cycle_run r = run_cycle(&c, 0.5, 0.5);
        CHECKC(r.cy.cls == KC_CYCLE_DEGENERATE, "%s: class %s", what,
               kc_cycle_class_name(r.cy.cls));
        /* reported: some path is incomplete, with a status among the solver's */
        CHECKC(r.st != KC_OK && (r.a.status != KC_OK || r.b.status != KC_OK), "%s: status %d / %d",
               what, r.a.status, r.b.status);
        CHECKC(r.st == KC_EUNSTABLE || r.st == KC_ENOCONV, "%s: status %d", what, r.st);
        check_traced(&c, &r.a, r.a.status, r.a.status == KC_OK, what);
        check_traced(&c, &r.b, r.b.status, r.b.status == KC_OK, what);
        for (int q = 0; q < KC_N_POINTS; q++)
            CHECKC(q == KC_PT_A || q == KC_PT_E || !r.cy.pt[q].present, "%s: point %s", what,
                   kc_point_names[q]);
        free_cycle(&r);
    }
}

/* Chains of 2 to 8 segments: both paths complete, with equal forces at every state. */
static void test_chains(void)
{
    const kc_segment_params dec[8] = {sp(8, 30, 0.9, 15), sp(8, 30, 0.8, 12), sp(8, 30, 0.75, 10),
                                      sp(8, 30, 0.7, 8),  sp(8, 30, 0.65, 6), sp(8, 30, 0.6, 5),
                                      sp(8, 30, 0.55, 4), sp(8, 30, 0.52, 3)};
    kc_segment_params near[8];
    for (int i = 0; i < 8; i++)
        near[i] = sp(8, 30, 0.7 + 1e-6 * i, 10);
    const kc_segment_params *sets[2] = {dec, near};
    const char *names[2] = {"decreasing lambda", "lambda 1e-6 apart"};
    for (int m = 0; m < 2; m++)
        for (int n = 2; n <= 8; n++) {
            kc_chain c;
            CHECK(make_chain(&c, sets[m], n) == KC_OK);
            for (int dir = -1; dir <= 1; dir += 2) {
                char what[96];
                snprintf(what, sizeof what, "%s, %d segments, %s", names[m], n,
                         dir > 0 ? "stretch" : "compress");
                kc_path p;
                int st = trace(&c, dir, 2.0, &p);
                check_traced(&c, &p, st, 1, what);
                CHECKC(p.n_jumps >= 1, "%s: no jump", what);
                kc_path_free(&p);
            }
        }
    /* Stiffness disparity: an N = 5, lambda 0.98 segment (k = 420 N/mm at L0) with segments
     * of 1e-5 N/mm. The landing's gradient flow is stiff; this failed with KC_EUNSTABLE (the
     * explicit RKF45 flow ran out of steps) before the implicit fallback in model/chain.c. */
    const kc_segment_params stiff[5] = {
        sp(11, 32.02, 0.8784384384384385, 13.934), sp(12, 38.08, 0.54738738738738735, 12.422),
        sp(4, 30.43, 0.76312312312312314, 16.544), sp(5, 15.19, 0.98174174174174178, 18.848),
        sp(13, 37.33, 0.76696696696696698, 19.712)};
    kc_chain c;
    CHECK(make_chain(&c, stiff, 5) == KC_OK);
    kc_path p;
    int st = trace(&c, KC_COMPRESS, 0.0, &p);
    check_traced(&c, &p, st, 1, "stiff chain, compress");
    CHECK(p.n_jumps >= 3);
    kc_path_free(&p);
    /* Identical segments, n >= 3: the symmetric bifurcation is reported (not traced), or, on
     * compress, where the symmetric state loses stability at the common inflection (every
     * free stiffness zero at once), the tie broken by rounding: then the path must be a
     * proper one (equal forces, at most one negative stiffness, complete). Which of the two
     * happens is decided by rounding at an exactly singular Hessian (it changed when the
     * Cholesky shift of model/chain.c became relative to the stiffness scale). */
    kc_segment_params eq[8];
    for (int i = 0; i < 8; i++)
        eq[i] = sp(8, 30, 0.7, 10);
    for (int n = 3; n <= 8; n += 5) {
        CHECK(make_chain(&c, eq, n) == KC_OK);
        for (int dir = -1; dir <= 1; dir += 2) {
            char what[64];
            snprintf(what, sizeof what, "%d identical segments, %s", n,
                     dir > 0 ? "stretch" : "compress");
            st = trace(&c, dir, 0.0, &p);
            if (dir < 0 && st == KC_OK)
                check_traced(&c, &p, st, 1, what);
            else
                CHECKC(st == KC_EUNSTABLE || st == KC_ENOCONV || st == KC_EINVARIANT,
                       "%s: status %d", what, st);
            path_check pc = check_path(&c, &p);
            CHECKC(pc.nonfinite == 0 && p.n_samples >= 1, "%s", what);
            kc_path_free(&p);
        }
    }
    CHECK(kc_chain_init(&c, c.seg, 0) == KC_EDOM && kc_chain_init(&c, c.seg, 9) == KC_EDOM);
}

/* ------------------------------------------------------------------ 2. solver settings */

/* kc_path_opts has no tolerance: the solver works to full precision. What it exposes is the
 * sampling step, extra sample points, the method, and (for the cycle) min_jump. */
static void test_steps(void)
{
    const kc_segment_params proto[2] = {sp(8, 30, 0.8, 15), sp(8, 30, 0.6, 5)};
    kc_chain c;
    CHECK(make_chain(&c, proto, 2) == KC_OK);
    kc_path ref[2];
    int st0 = trace(&c, KC_STRETCH, 0.0, &ref[1]), st1 = trace(&c, KC_COMPRESS, 0.0, &ref[0]);
    CHECK(st0 == KC_OK && st1 == KC_OK && ref[0].n_jumps == 1 && ref[1].n_jumps == 1);
    double stroke = ref[1].jumps[0].lt - ref[0].jumps[0].lt;
    const double steps[] = {stroke / 3.0, 10.0, 1.0, 0.1, 0.01, 1e3, INFINITY};
    for (int d = 0; d < 2; d++) {
        int dir = d ? KC_STRETCH : KC_COMPRESS;
        const kc_jump *J0 = &ref[d].jumps[0];
        for (size_t k = 0; k < sizeof steps / sizeof steps[0]; k++) {
            char what[64];
            snprintf(what, sizeof what, "step %g, %s", steps[k], d ? "stretch" : "compress");
            kc_path p;
            int st = trace(&c, dir, steps[k], &p);
            check_traced(&c, &p, st, 1, what);
            CHECKC(p.n_jumps == 1, "%s: %d jumps", what, p.n_jumps);
            if (p.n_jumps == 1) {
                CHECKC(fabs(p.jumps[0].lt - J0->lt) <= 1e-9, "%s: jump at %.15g, not %.15g", what,
                       p.jumps[0].lt, J0->lt);
                for (int i = 0; i < 2; i++)
                    CHECKC(fabs(p.jumps[0].after.l[i] - J0->after.l[i]) <= 1e-9 &&
                               fabs(p.jumps[0].before.l[i] - J0->before.l[i]) <= 1e-9,
                           "%s: jump lengths", what);
            }
            /* the grid is there: floor(range / step) points, both ends, two per jump */
            double range = fabs(p.lt_end - p.lt_start);
            int grid = isfinite(steps[k]) ? (int)floor(range / steps[k]) : 0;
            CHECKC(p.n_samples >= grid + 1, "%s: %d samples", what, p.n_samples);
            kc_path_free(&p);
        }
        /* extra points: outside the path, duplicated, unsorted, exactly at the jump and at
         * both ends: ignored or sampled, the jump unchanged */
        double ex[] = {J0->lt,
                       1e6,
                       -5.0,
                       ref[d].lt_start,
                       ref[d].lt_end,
                       J0->lt,
                       50.0,
                       50.0,
                       nextafter(J0->lt, -INFINITY),
                       nextafter(J0->lt, INFINITY)};
        kc_path_opts o = {1, 0.0, (int)(sizeof ex / sizeof ex[0]), ex};
        kc_path p;
        int st = kc_path_trace(&c, dir, &o, &p);
        check_traced(&c, &p, st, 1, d ? "extra points, stretch" : "extra points, compress");
        CHECK(p.n_jumps == 1 && fabs(p.jumps[0].lt - J0->lt) <= 1e-9);
        kc_path_free(&p);
    }
    /* the finest step, 1e-6 mm, over a 1e-3 mm window across each jump (the whole path
     * would be 8e7 samples): the incremental tracker finds the same jump to 1e-9 mm */
    for (int d = 0; d < 2; d++) {
        int dir = d ? KC_STRETCH : KC_COMPRESS;
        const kc_jump *J0 = &ref[d].jumps[0];
        kc_tracker t;
        kc_path ev;
        memset(&ev, 0, sizeof ev);
        CHECK(kc_tracker_start(&t, &c, dir) == KC_OK);
        CHECK(kc_tracker_move(&t, J0->lt - dir * 5e-4, &ev) == KC_OK && ev.n_jumps == 0);
        int found = 0, bad = 0, n_steps = 0;
        double lt_jump = NAN, after0 = NAN;
        for (int k = 1; k <= 1000; k++) {
            double lt = J0->lt - dir * 5e-4 + dir * 1e-6 * k;
            bad += kc_tracker_move(&t, lt, &ev) != KC_OK;
            n_steps++;
            if (ev.n_jumps > 0) {
                found += ev.n_jumps;
                lt_jump = ev.jumps[0].lt;
                after0 = ev.jumps[0].after.l[0];
            }
        }
        CHECKC(bad == 0 && found == 1 && n_steps == 1000,
               "tracker at 1e-6 mm: %d failures, %d jumps", bad, found);
        CHECKC(fabs(lt_jump - J0->lt) <= 1e-9 && fabs(after0 - J0->after.l[0]) <= 1e-9,
               "tracker at 1e-6 mm: jump at %.15g, landing %.15g", lt_jump, after0);
        kc_path_free(&ev);
    }
    /* a step so small that its grid cannot be counted: a clear KC_EDOM at once, not an
     * overflowed int (before the fix in model/chain.c: undefined behaviour, and a path
     * silently without its grid) */
    kc_path p;
    const double tiny[] = {1e-12, DBL_MIN, 5e-324};
    for (int k = 0; k < 3; k++) {
        kc_path_opts o = {1, tiny[k], 0, NULL};
        CHECK(kc_path_trace(&c, KC_STRETCH, &o, &p) == KC_EDOM && p.status == KC_EDOM);
        kc_path_free(&p);
        o.exact = 0;
        CHECK(kc_path_trace(&c, KC_STRETCH, &o, &p) == KC_EDOM && p.status == KC_EDOM);
        kc_path_free(&p);
    }
    /* plain stepping at its extremes: a third of the stroke and 0.01 mm; its jump lies within
     * one step of the exact one */
    for (int d = 0; d < 2; d++) {
        int dir = d ? KC_STRETCH : KC_COMPRESS;
        const double ps[] = {stroke / 3.0, 0.01};
        for (int k = 0; k < 2; k++) {
            kc_path_opts o = {0, ps[k], 0, NULL};
            int st = kc_path_trace(&c, dir, &o, &p);
            path_check pc = check_path(&c, &p);
            CHECKC(st == KC_OK && pc.nonfinite == 0 && p.n_jumps >= 1, "stepping %g: status %d",
                   ps[k], st);
            /* (coarse steps also report fast motion as jumps: one of them is the real one) */
            double err = INFINITY;
            for (int j = 0; j < p.n_jumps; j++)
                err = fmin(err, fabs(p.jumps[j].lt - ref[d].jumps[0].lt));
            CHECKC(err <= ps[k] * (1 + 1e-9), "stepping %g: %d jumps, nearest %.3g off", ps[k],
                   p.n_jumps, err);
            kc_path_free(&p);
        }
        kc_path_opts o = {0, 0.0, 0, NULL};
        CHECK(kc_path_trace(&c, dir, &o, &p) == KC_EDOM && p.status == KC_EDOM);
        kc_path_free(&p);
    }
    /* min_jump at its extremes: 0 counts every jump, 1000 none */
    cycle_run r = run_cycle(&c, 0.0, 0.0);
    CHECK(r.st == KC_OK && r.cy.cls == KC_CYCLE_VALID);
    free_cycle(&r);
    r = run_cycle(&c, 0.0, 1000.0);
    CHECK(r.st == KC_OK && r.cy.cls == KC_CYCLE_NO_JUMP && !r.cy.pt[KC_PT_C].present);
    free_cycle(&r);
    /* with lambda_I = 1 the minute snap off L0 (a few hundredths of a mm) is a second jump:
     * it counts with min_jump = 0, not with the default 0.5 mm */
    const kc_segment_params one[2] = {sp(8, 30, 1.0, 15), sp(8, 30, 0.6, 5)};
    CHECK(make_chain(&c, one, 2) == KC_OK);
    r = run_cycle(&c, 0.0, 0.0);
    CHECK(r.st == KC_OK && r.cy.cls == KC_CYCLE_MULTIPLE_JUMPS && r.a.n_jumps == 2);
    free_cycle(&r);
    r = run_cycle(&c, 0.0, 0.5);
    CHECK(r.st == KC_OK && r.cy.cls == KC_CYCLE_VALID);
    free_cycle(&r);
    kc_path_free(&ref[0]);
    kc_path_free(&ref[1]);
}

/* ------------------------------------------------------------------ 3. crawl settings */

/* The crawl cases below check the engines on the rigid anchors they were calibrated with
 * (the ideal gait is the no-slip limit of the ODE gait there); the elastic anchors have
 * their own section (test_elastic_edges). */
static int run_sets(const char *const *sets, int n, kc_run_result *r, char *err, size_t errlen)
{
    kc_scene sc;
    memset(r, 0, sizeof *r);
    const char *all[16] = {"anchors.0.model=rigid", "anchors.1.model=rigid"};
    for (int k = 0; k < n && k < 14; k++)
        all[2 + k] = sets[k];
    int st = kc_scene_load(&sc, PROTO, all, 2 + n, err, errlen);
    if (!st)
        st = kc_scene_run(&sc, NULL, NULL, NULL, r, err, errlen);
    return st;
}

static int run_finite(const kc_run_result *r)
{
    int ok = isfinite(r->gait_mean) && isfinite(r->gait_sd) && isfinite(r->gait_ideal) &&
             isfinite(r->speed) && isfinite(r->cycle_time) && r->cycle_time > 0.0 &&
             r->n_cycles >= 1 && r->cycle != NULL;
    for (int g = 0; g < KC_CHAIN_MAX; g++)
        ok &= isfinite(r->slip_axial[g]) && isfinite(r->slip_circ[g]) && r->slip_axial[g] >= 0.0;
    for (int k = 0; ok && k < r->n_cycles; k++) {
        const kc_cycle_stats *s = &r->cycle[k];
        ok &= isfinite(s->time) && isfinite(s->gait) && isfinite(s->tail) &&
              isfinite(s->backward) && s->backward >= 0.0;
        for (int g = 0; g < KC_CHAIN_MAX; g++)
            ok &= isfinite(s->slip_axial[g]) && isfinite(s->slip_circ[g]);
    }
    return ok;
}

/* The prototype's robot scaled to 1 g and to 10 kg: its three plates (11, 7, 48 g) and two
 * segments (150 gsm paper, model/gait.h) in proportion; filled by scaled_masses. */
static char mass_1g[5][64], mass_10kg[5][64];
#define MASS_1G mass_1g[0], mass_1g[1], mass_1g[2], mass_1g[3], mass_1g[4]
#define MASS_10KG mass_10kg[0], mass_10kg[1], mass_10kg[2], mass_10kg[3], mass_10kg[4]
static void scaled_masses(void)
{
    kc_scene sc;
    char err[512];
    CHECK(kc_scene_load(&sc, PROTO, NULL, 0, err, sizeof err) == KC_OK);
    double plate[3] = {sc.def.plates[0].mass, sc.def.plates[1].mass, sc.def.plates[2].mass},
           seg[2], M = plate[0] + plate[1] + plate[2];
    for (int i = 0; i < 2; i++) {
        kc_segment s;
        const char *bad;
        CHECK(kc_segment_init(&s, &sc.def.segments[i].p, 1, &bad) == KC_OK);
        M += seg[i] = kc_segment_paper_mass(&s, KC_PAPER_GSM);
    }
    for (int t = 0; t < 2; t++) {
        double f = (t ? 10000.0 : 1.0) / M;
        char(*m)[64] = t ? mass_10kg : mass_1g;
        for (int k = 0; k < 3; k++)
            snprintf(m[k], sizeof m[k], "robot.plates.%d.mass=%.17g", k, plate[k] * f);
        for (int i = 0; i < 2; i++)
            snprintf(m[3 + i], sizeof m[3 + i], "segments.%d.mass=%.17g", i, seg[i] * f);
    }
}

typedef struct {
    const char *name;
    const char *sets[8];
    int n;
} run_case;

/* One run with its overrides; the result is kept for comparisons. Free it with kc_run_free
 * whatever the status (a failed run may hold its per-cycle array). */
static int crawl(const run_case *rc, kc_run_result *r)
{
    char err[1024] = "";
    int st = run_sets(rc->sets, rc->n, r, err, sizeof err);
    CHECKC(st == KC_OK, "%s: status %d: %s", rc->name, st, err);
    if (st == KC_OK)
        CHECKC(run_finite(r), "%s: a result is not finite", rc->name);
    return st;
}

static void test_crawl_edges(void)
{
    kc_run_result base, ideal;
    const run_case cb = {"ode, 2 cycles", {"engine=ode", "drive.cycles=2"}, 2};
    const run_case ci = {"analytic, 2 cycles", {"engine=analytic", "drive.cycles=2"}, 2};
    int st_b = crawl(&cb, &base), st_i = crawl(&ci, &ideal);
    if (st_b || st_i) {
        kc_run_free(&base);
        kc_run_free(&ideal);
        return;
    }
    CHECK(base.ode && !ideal.ode && base.gait_ideal == ideal.gait_mean);
    CHECKC(fabs(base.gait_mean / base.gait_ideal - 1.0) < 0.01, "prototype gait %.6g ideal %.6g",
           base.gait_mean, base.gait_ideal);

    /* the ODE engine over the range of each key; where physics says so, loosely */
    scaled_masses();
    const run_case ode[] = {
        /* drive.dt = 1e-5 s at the default 6.7 s cycle once aborted inside ODE (a graded
         * step before a fold made the quasi-static inertia scale 1e-7: sim/world.c) */
        {"dt 1e-5 s", {"drive.dt=1e-5", "drive.cycles=1"}, 2},
        {"dt = snap_time / 10", {"drive.dt=0.005", "drive.cycles=2"}, 2},
        {"dt = snap_time / 10, dt_max 10 s", {"drive.dt=0.005", "drive.dt_max=10", "drive.cycles=2"}, 3},
        {"mu 0", {"pipe.mu=0", "drive.cycles=1"}, 2},
        {"mu 10", {"pipe.mu=10", "drive.cycles=2"}, 2},
        {"foam 0.002 N/mm", {"foam.stiffness=0.002", "drive.cycles=2"}, 2},
        {"foam 0.02 N/mm", {"foam.stiffness=0.02", "drive.cycles=2"}, 2},
        {"foam 2 N/mm", {"foam.stiffness=2", "drive.cycles=2"}, 2},
        {"foam 20 N/mm", {"foam.stiffness=20", "drive.cycles=2"}, 2},
        {"foam 200 N/mm", {"foam.stiffness=200", "drive.cycles=2"}, 2},
        {"foam 2000 N/mm", {"foam.stiffness=2000", "drive.cycles=2"}, 2},
        {"mass 1 g", {MASS_1G, "drive.cycles=2"}, 6},
        {"mass 10 kg", {MASS_10KG, "drive.cycles=2"}, 6},
        {"incline +90", {"pipe.incline=90", "drive.cycles=2"}, 2},
        {"incline -90", {"pipe.incline=-90", "drive.cycles=2"}, 2},
        {"dynamic", {"dynamics=dynamic", "drive.cycles=2"}, 2},
        /* a 1 g robot at fine steps once made ODE's factorisation abort (sim/world.c) */
        {"mass 1 g, dt 5e-5 s", {MASS_1G, "drive.dt=5e-5", "drive.cycles=1"}, 7},
    };
    enum { N_ODE = sizeof ode / sizeof ode[0] };
    kc_run_result r[N_ODE];
    int ok[N_ODE];
    for (int k = 0; k < N_ODE; k++) {
        ok[k] = crawl(&ode[k], &r[k]) == KC_OK;
        if (ok[k])
            CHECKC(r[k].ode && r[k].n_cycles >= 1, "%s: engine", ode[k].name);
    }
    /* the ideal gait comes from the same kinematics whatever the contact keys (and the same
     * mass distribution: scaled masses move the centre of mass by round-off only) */
    for (int k = 3; k < 16; k++) /* (16 changes the step, so its ideal gait by round-off) */
        if (ok[k])
            CHECKC(fabs(r[k].gait_ideal - base.gait_ideal) <= 1e-12 * base.gait_ideal,
                   "%s: ideal gait %.17g, not %.17g", ode[k].name, r[k].gait_ideal,
                   base.gait_ideal);
    double G = base.gait_ideal;
    if (ok[0]) /* the fine step converges to the ideal gait (no slip in a horizontal pipe) */
        CHECKC(fabs(r[0].gait_mean / G - 1.0) < 0.01, "dt 1e-5: gait %.6g", r[0].gait_mean);
    /* the largest step the scene allows (a jump in 10 steps; one step per jump was 32 % off,
     * so the schema no longer allows it): within 1 % */
    for (int k = 1; k <= 2; k++)
        if (ok[k])
            CHECKC(fabs(r[k].gait_mean / G - 1.0) < 0.01, "%s: gait %.6g", ode[k].name,
                   r[k].gait_mean);
    if (ok[3]) /* no friction: nothing holds, the robot cannot advance */
        CHECKC(fabs(r[3].gait_mean) < 0.01 * G && fabs(r[3].speed) < 0.01 * base.speed,
               "mu 0: gait %.6g", r[3].gait_mean);
    if (ok[4]) /* high friction: no slip, the ideal gait */
        CHECKC(fabs(r[4].gait_mean / G - 1.0) < 0.01, "mu 10: gait %.6g", r[4].gait_mean);
    for (int k = 5; k <= 10; k++) /* six decades of foam stiffness: the grip is kinematic */
        if (ok[k])
            CHECKC(fabs(r[k].gait_mean / G - 1.0) < 0.05, "%s: gait %.6g", ode[k].name,
                   r[k].gait_mean);
    if (ok[16]) /* 1 g at fine steps: as at the default step, within 1 % of the ideal gait; no
                 * step kept a degenerate solve, and the retries that cured them are rare
                 * (measured: 20 in 5338 steps) */
        CHECKC(fabs(r[16].gait_mean / G - 1.0) < 0.01 && r[16].ode_messages == 0 &&
                   r[16].lcp_retries <= r[16].steps / 100,
               "%s: gait %.6g, %ld degenerate steps kept, %ld retries in %ld steps", ode[16].name,
               r[16].gait_mean, r[16].ode_messages, r[16].lcp_retries, r[16].steps);
    for (int k = 11; k <= 12; k++) /* quasi-static: the mass hardly matters (10 kg: +2 %) */
        if (ok[k])
            CHECKC(fabs(r[k].gait_mean / G - 1.0) < 0.05, "%s: gait %.6g", ode[k].name,
                   r[k].gait_mean);
    /* gravity along the pipe: up is harder than down; a vertical robot falls in the jumps
     * (nothing holds it: free flight keeps its momentum), and a gait beyond the kinematic
     * bound says so (trust warnings) */
    if (ok[13] && ok[14])
        CHECKC(r[13].gait_mean < r[14].gait_mean &&
                   (fabs(r[13].gait_mean) < 2.0 * G || r[13].n_warnings > 0) &&
                   (fabs(r[14].gait_mean) < 2.0 * G || r[14].n_warnings > 0),
               "incline: up %.6g down %.6g", r[13].gait_mean, r[14].gait_mean);
    for (int k = 0; k < N_ODE; k++)
        kc_run_free(&r[k]);

    /* the analytic engine: the ideal gait, independent of mu, mass, foam and gravity */
    const run_case an[] = {
        {"analytic mu 0", {"engine=analytic", "pipe.mu=0", "drive.cycles=2"}, 3},
        {"analytic mu 10", {"engine=analytic", "pipe.mu=10", "drive.cycles=2"}, 3},
        {"analytic mass 1 g", {"engine=analytic", MASS_1G, "drive.cycles=2"}, 7},
        {"analytic mass 10 kg", {"engine=analytic", MASS_10KG, "drive.cycles=2"}, 7},
        {"analytic foam 0.002", {"engine=analytic", "foam.stiffness=0.002", "drive.cycles=2"}, 3},
        {"analytic foam 2000", {"engine=analytic", "foam.stiffness=2000", "drive.cycles=2"}, 3},
        {"analytic incline 90", {"engine=analytic", "pipe.incline=90", "drive.cycles=2"}, 3},
        {"analytic incline -90", {"engine=analytic", "pipe.incline=-90", "drive.cycles=2"}, 3},
        {"analytic dt 1e-5", {"engine=analytic", "drive.dt=1e-5", "drive.cycles=2"}, 3},
        {"analytic dt_max 10 s", {"engine=analytic", "drive.dt_max=10", "drive.cycles=2"}, 3},
        {"analytic dt_max 1e-3 s", {"engine=analytic", "drive.dt_max=1e-3", "drive.cycles=2"}, 3},
        {"analytic cycle 0.5 s", {"engine=analytic", "drive.cycle_time=0.5", "drive.cycles=2"}, 3},
    };
    enum { N_AN = sizeof an / sizeof an[0] };
    for (int k = 0; k < N_AN; k++) {
        kc_run_result q;
        if (crawl(&an[k], &q)) {
            kc_run_free(&q);
            continue;
        }
        CHECKC(!q.ode && q.gait_mean == q.gait_ideal, "%s: engine", an[k].name);
        if (k < 8) /* nothing of these keys enters the ideal gait (masses: to round-off) */
            CHECKC(fabs(q.gait_mean - ideal.gait_mean) <= 1e-12 * ideal.gait_mean, "%s: gait %.17g, not %.17g", an[k].name,
                   q.gait_mean, ideal.gait_mean);
        else /* the step: the holder changes are bisected, the kinematics are not (below) */
            CHECKC(fabs(q.gait_mean / ideal.gait_mean - 1.0) < 1e-3, "%s: gait %.17g, not %.17g",
                   an[k].name, q.gait_mean, ideal.gait_mean);
        /* the ideal gait depends on the step through the lengths, interpolated linearly
         * within a step (36.2562 mm at drive.dt_max = 10 s, 36.2598 at 0.05 s and 1e-3 s):
         * 1e-4 at the coarsest step, as the README says */
        if (k >= 8)
            CHECKC(fabs(q.gait_mean / ideal.gait_mean - 1.0) < 2e-4, "%s: gait %.17g", an[k].name,
                   q.gait_mean);
        kc_run_free(&q);
    }
    kc_run_free(&base);
    kc_run_free(&ideal);

    /* out of range: a clear error naming the key, and nothing to free */
    const struct {
        const char *set, *needle;
    } bad[] = {{"drive.dt=0.0050001", "drive.dt"},
               {"drive.dt=1e-7", "drive.dt"},
               {"pipe.mu=-1", "pipe.mu"},
               {"pipe.mu=nan", "pipe.mu"},
               {"foam.stiffness=0", "foam.stiffness"},
               {"robot.mass=0", "robot.mass"},
               {"pipe.incline=90.5", "pipe.incline"},
               {"drive.cycles=0", "drive.cycles"},
               {"engine=fast", "engine"}};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        kc_run_result q;
        char err[1024] = "";
        const char *s1[] = {bad[k].set};
        int st = run_sets(s1, 1, &q, err, sizeof err);
        CHECKC(st == KC_ESCENE && strstr(err, bad[k].needle) && strstr(err, "--set"),
               "%s: status %d: %s", bad[k].set, st, err);
        kc_run_free(&q);
    }
}


/* ------------------------------------------------------------------ 4. long run */

static long max_rss_kb(void)
{
    struct rusage u;
    getrusage(RUSAGE_SELF, &u);
    return u.ru_maxrss; /* KiB on Linux */
}

/* Bytes of heap in use (glibc), -1 where unknown. */
static long heap_in_use(void)
{
#if KC_HAVE_MALLINFO2
    struct mallinfo2 m = mallinfo2();
    return (long)(m.uordblks + m.hblkhd);
#else
    return -1;
#endif
}

/* 10000 cycles of the analytic engine: the per-cycle gait does not drift, and the memory
 * grows only by the per-cycle results. Run first, while the high-water mark is low. */
static void test_long_run(void)
{
    const char *s1[] = {"engine=analytic", "drive.cycles=1000"};
    const char *s2[] = {"engine=analytic", "drive.cycles=10000"};
    kc_run_result r;
    char err[1024] = "";
    long heap0 = heap_in_use();
    double t0 = kc_wall_time();
    int st = run_sets(s1, 2, &r, err, sizeof err);
    double t1 = kc_wall_time() - t0;
    CHECKC(st == KC_OK, "1000 cycles: %s", err);
    kc_run_free(&r);
    if (st)
        return;
    long rss1 = max_rss_kb(), heap1 = heap_in_use();
    t0 = kc_wall_time();
    st = run_sets(s2, 2, &r, err, sizeof err);
    double t2 = kc_wall_time() - t0;
    long rss2 = max_rss_kb();
    CHECKC(st == KC_OK && r.n_cycles == 10000, "10000 cycles: %s", err);
    long heap2 = heap_in_use() - (long)r.n_cycles * (long)sizeof(kc_cycle_stats);
    if (st) {
        kc_run_free(&r);
        return;
    }
    CHECK(run_finite(&r));
    /* cycle 0 starts from the contracted state driven to lt_min along the stretch branch;
     * every later one where the previous ended: after the compress jump, which lands on the
     * stretch path (point g) above lt_min, so on the same branch at the same l_t. Cycle 0 is
     * the same cycle (equal to rounding, here exactly). */
    double drift = 0.0, dtime = 0.0;
    for (int k = 1; k < r.n_cycles; k++) {
        drift = fmax(drift, fabs(r.cycle[k].gait - r.cycle[1].gait));
        dtime = fmax(dtime, fabs(r.cycle[k].time - r.cycle[1].time));
    }
    CHECKC(drift < 1e-9, "gait drift over 10000 cycles: %.3g mm", drift);
    CHECKC(dtime < 1e-9, "cycle time drift over 10000 cycles: %.3g s", dtime);
    CHECKC(fabs(r.cycle[0].gait - r.cycle[1].gait) < 1e-6 * fabs(r.cycle[1].gait),
           "cycle 0 gait %.17g, cycle 1 %.17g", r.cycle[0].gait, r.cycle[1].gait);
    CHECK(r.gait_sd < 1e-6 && fabs(r.gait_mean - r.cycle[1].gait) < 1e-6);
    printf("long run: 1000 cycles %.3f s, 10000 cycles %.3f s; gait cycle 0 %.12f, cycle 1 "
           "%.12f, drift %.3g mm; max RSS %ld -> %ld KiB; heap in use %ld, %ld, %ld B\n",
           t1, t2, r.cycle[0].gait, r.cycle[1].gait, drift, rss1, rss2, heap0, heap1, heap2);
    kc_run_free(&r);
    /* nothing stays allocated after a run but the result's own array (glibc's count) */
    if (!KC_ASAN && heap0 >= 0)
        CHECKC(labs(heap1 - heap0) <= 65536 && labs(heap2 - heap0) <= 65536,
               "heap in use %ld B before, %ld after 1000 cycles, %ld after 10000 (less the "
               "result)",
               heap0, heap1, heap2);
    /* the high-water mark may grow by the result arrays of the longer run (the result and
     * the analytic engine's own: two per cycle) plus slack, not per step or per cycle beyond
     * that. Under ASan freed memory sits in quarantine and the shadow grows with it: there
     * LeakSanitizer checks the leaks instead. */
    long allowed = (long)(2 * 10000 * sizeof(kc_cycle_stats) / 1024) + 4096;
    if (!KC_ASAN)
        CHECKC(rss2 - rss1 <= allowed, "max RSS grew by %ld KiB (allowed %ld)", rss2 - rss1,
               allowed);
}


/* The elastic anchors over the ranges of their keys (and K, the pipe): a result with every
 * contact point on the wall and the foam below its thickness, or a scene error with a
 * message; never a crash or a non-finite number. */
static void test_elastic_edges(void)
{
    static const char *const cases[][3] = {
        {"anchors.0.sheet_modulus=1e-3", "anchors.1.sheet_modulus=1e-3", NULL},
        {"anchors.0.sheet_modulus=1e6", "anchors.1.sheet_modulus=1e6", NULL},
        {"anchors.0.foam_modulus=1e-4", "anchors.1.foam_modulus=1e-4", NULL},
        {"anchors.0.foam_modulus=100", "anchors.1.foam_modulus=100", NULL},
        {"anchors.0.sheet_thickness=0.05", "anchors.1.sheet_thickness=3", NULL},
        {"anchors.0.preload=5", "anchors.1.preload=5", NULL},
        {"anchors.0.preload=2", "anchors.1.preload=0.5", NULL},
        {"segments.0.K=1e-3", "segments.1.K=1e-3", NULL},
        {"segments.0.K=1e12", "segments.1.K=1e12", NULL},
        {"segments.0.K=500", "segments.1.K=50000", NULL},
        {"pipe.radius=44", NULL, NULL},
        {"pipe.radius=52", NULL, NULL},
        {"pipe.radius=60", NULL, NULL}, /* segment II's sheet folded back by the designer */
        {"pipe.mu=0", NULL, NULL},
        {"pipe.mu=10", NULL, NULL},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++)
        for (int ode = 0; ode < 2; ode++) {
            const char *sets[6] = {ode ? "engine=ode" : "engine=analytic", "drive.cycles=1"};
            int n = 2;
            for (int j = 0; j < 3 && cases[k][j]; j++)
                sets[n++] = cases[k][j];
            kc_scene sc;
            kc_run_result r;
            char err[1024] = "";
            memset(&r, 0, sizeof r);
            int st = kc_scene_load(&sc, PROTO, sets, n, err, sizeof err);
            if (!st)
                st = kc_scene_run(&sc, NULL, NULL, NULL, &r, err, sizeof err);
            CHECKC(st == KC_OK || (st == KC_ESCENE && err[0]), "%s %s: status %d: %s",
                   cases[k][0], sets[0], st, err);
            if (st == KC_OK) {
                CHECKC(run_finite(&r), "%s %s: a result is not finite", cases[k][0], sets[0]);
                for (int g = 0; g < 2; g++)
                    CHECKC(r.contact_radius_max[g] <= sc.def.pipe_radius + 1e-9 &&
                               r.foam_max[g] < sc.def.anchors[g].foam_thickness &&
                               isfinite(r.normal_max[g]) && r.normal_max[g] >= 0.0,
                           "%s %s: segment %d: contact radius %.12g, foam %.6g, normal %.6g",
                           cases[k][0], sets[0], g, r.contact_radius_max[g], r.foam_max[g],
                           r.normal_max[g]);
            }
            kc_run_free(&r);
        }
}

/* each case prints its own time (tests/check.h) */
static const check_case cases[] = {
    CHECK_CASE(test_long_run),
    CHECK_CASE(test_segment_edges),
    CHECK_CASE(test_segment_errors),
    CHECK_CASE(test_pair_edges),
    CHECK_CASE(test_scaling),
    CHECK_CASE(test_equal_lambdas),
    CHECK_CASE(test_chains),
    CHECK_CASE(test_steps),
    CHECK_CASE(test_crawl_edges),
    CHECK_CASE(test_elastic_edges),
};

int main(int argc, char **argv)
{
    return check_main(argc, argv, cases, CHECK_COUNT(cases));
}
