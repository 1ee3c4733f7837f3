/* Elastic anchors (model/elastic.h) against independent computations: the clamp direction
 * against the 3D fold (vertices), the free gap against the rigid anchor radius, the
 * small-deflection limit against the Euler-Bernoulli cantilever with a rigid extension
 * (closed form), large deflections against a shooting solution of the elastica ODE (GSL
 * odeiv2 + multiroot + QAGS for the foam, written here), the derivatives by finite
 * differences, and the soft/stiff limits. Lengths mm, forces N, moduli MPa, energies N mm. */
#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>
#include <gsl/gsl_multiroots.h>
#include <gsl/gsl_odeiv2.h>
#include <math.h>
#include <string.h>

#include "model/elastic.h"
#include "tests/check.h"
#include "tests/segments.h"

#define RP 47.5 /* mm, the prototype's pipe */


/* The prototype (scenes/prototype.cfg): segment I tail anchors on the bottom edge, II head
 * anchors on the top edge, bends designed at the cycle's cut-offs (crawl path). */
static kc_segment seg[2];
static kc_anchor_params anc[2] = {{4, 0, 15, 18, 15, 10, 0}, {4, 1, 15, 15, 15, 10, 0}};
static const double cut[2] = {40.244322, 17.525516};

static void prototype(void)
{
    seg[0] = table1_segment(0.8, 15);
    seg[1] = table1_segment(0.6, 5);
    for (int i = 0; i < 2; i++)
        CHECK(kc_anchor_design(&seg[i], &anc[i], cut[i], RP, &anc[i].bend) == KC_OK);
}

/* ---- the clamp direction against the 3D construction of anchor.c ---------------------- */

static void sub3(const double *a, const double *b, double *r)
{
    for (int i = 0; i < 3; i++)
        r[i] = a[i] - b[i];
}

/* The sheet direction from the vertices (as anchor.h describes it), in the bending plane. */
static double clamp_angle_3d(const kc_segment *s, const kc_anchor_params *a, double l)
{
    double E0[3], E1[3], A[3], M[3], e[3], MA[3], u[3], m[3], sd[3];
    if (a->top) {
        kc_segment_vertex(s, 1, 0, l, E0);
        kc_segment_vertex(s, 1, 1, l, E1);
        kc_segment_vertex(s, 0, 0, l, A);
    } else {
        kc_segment_vertex(s, 0, 0, l, E0);
        kc_segment_vertex(s, 0, 1, l, E1);
        kc_segment_vertex(s, 1, 1, l, A);
    }
    sub3(E1, E0, e);
    double ne = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    for (int i = 0; i < 3; i++) {
        e[i] /= ne;
        M[i] = 0.5 * (E0[i] + E1[i]);
    }
    sub3(M, A, MA);
    double pe = MA[0] * e[0] + MA[1] * e[1] + MA[2] * e[2], nu = 0.0;
    for (int i = 0; i < 3; i++) {
        u[i] = MA[i] - pe * e[i];
        nu += u[i] * u[i];
    }
    for (int i = 0; i < 3; i++)
        u[i] /= sqrt(nu);
    m[0] = e[1] * u[2] - e[2] * u[1];
    m[1] = e[2] * u[0] - e[0] * u[2];
    m[2] = e[0] * u[1] - e[1] * u[0];
    if (m[2] * (a->top ? 1.0 : -1.0) < 0.0)
        for (int i = 0; i < 3; i++)
            m[i] = -m[i];
    for (int i = 0; i < 3; i++)
        sd[i] = cos(a->bend) * u[i] + sin(a->bend) * m[i];
    double rm = hypot(M[0], M[1]), X = (sd[0] * M[0] + sd[1] * M[1]) / rm;
    CHECK_NEAR(sd[0] * M[1] - sd[1] * M[0], 0.0, 1e-12); /* in the meridional plane */
    return atan2(sd[2], X);
}

static void test_clamp(void)
{
    for (int i = 0; i < 2; i++) {
        const kc_segment *s = &seg[i];
        for (int g = 0; g <= 20; g++) {
            double l = s->lo + (s->l1 - s->lo) * g / 20.0, d1, d2, h = 1e-4, f1p, f1m;
            double psi = kc_elastic_clamp_angle(s, &anc[i], l, &d1, &d2);
            CHECK_NEAR(remainder(psi - clamp_angle_3d(s, &anc[i], l), 2 * M_PI), 0.0, 1e-12);
            double pp = kc_elastic_clamp_angle(s, &anc[i], l + h, &f1p, NULL);
            double pm = kc_elastic_clamp_angle(s, &anc[i], l - h, &f1m, NULL);
            CHECK_NEAR(d1, (pp - pm) / (2 * h), 1e-7);
            CHECK_NEAR(d2, (f1p - f1m) / (2 * h), 1e-7);
        }
    }
}

/* ---- the free gap is the rigid interference, seen from the bending plane --------------- */

static void test_gap(void)
{
    for (int i = 0; i < 2; i++) {
        const kc_segment *s = &seg[i];
        double W = anc[i].foam_width, Xw = sqrt(RP * RP - 0.25 * W * W);
        for (int g = 0; g <= 40; g++) {
            double l = s->lo + (s->l1 - s->lo) * g / 40.0, d1, h = 1e-5;
            double gap = kc_elastic_free_gap(s, &anc[i], l, RP, &d1);
            double Ra = kc_anchor_radius(s, &anc[i], l);
            CHECK_NEAR(gap, sqrt(Ra * Ra - 0.25 * W * W) - Xw, 1e-9);
            CHECK((gap > 0.0) == (Ra > RP));
            double fd = (kc_elastic_free_gap(s, &anc[i], l + h, RP, NULL) -
                         kc_elastic_free_gap(s, &anc[i], l - h, RP, NULL)) /
                        (2 * h);
            CHECK_NEAR(d1, fd, 1e-6);
        }
        /* onset: exactly the designed cut-off, one zero in the segment's range */
        double on[4];
        int n;
        CHECK(kc_elastic_onset(s, &anc[i], RP, s->lo, s->l1, on, 4, &n) == KC_OK);
        CHECK(n == 1);
        CHECK_NEAR(on[0], cut[i], 1e-9);
        CHECK(kc_elastic_onset(s, &anc[i], RP, s->l1, s->lo, on, 4, &n) == KC_EDOM);
    }
}

/* ---- small deflections: the cantilever with a rigid extension ------------------------- */

/* Stiff foam: the foam's far corner is a point contact; the sheet bends like an
 * Euler-Bernoulli cantilever under the corner force N (-X) carried to its tip as a transverse
 * force and a moment; N = gap / compliance. */
static void test_small_corner(void)
{
    kc_elastic_params e = kc_elastic_defaults();
    e.foam_modulus = 1e6;
    for (int i = 0; i < 2; i++) {
        const kc_anchor_params *a = &anc[i];
        double l = cut[i] - 0.02, psi = kc_elastic_clamp_angle(&seg[i], a, l, NULL, NULL);
        double gap = kc_elastic_free_gap(&seg[i], a, l, RP, NULL);
        CHECK(gap > 0.0 && gap < 0.05);
        double EI = kc_elastic_sheet_EI(a, &e), L = a->sheet_length, Lf = a->foam_length,
               T = a->foam_thick;
        /* far outer corner relative to the tip; the outer normal (-sin, cos) times the side */
        double sg = a->top ? -1.0 : 1.0, dY = Lf * sin(psi) + sg * 0.5 * T * cos(psi);
        double P = sin(psi), M = dY; /* per unit N: transverse force along (-sin, cos), moment */
        double v = P * L * L * L / (3 * EI) + M * L * L / (2 * EI);
        double th = P * L * L / (2 * EI) + M * L / EI;
        double compliance = v * sin(psi) + th * dY; /* mm/N, inward motion of the corner */
        kc_elastic_tip t;
        CHECK(kc_elastic_tip_at(&seg[i], a, &e, 0, l, RP, &t) == KC_OK);
        CHECK(t.touching);
        CHECK_REL(t.normal, gap / compliance, 0.01);
        CHECK_REL(t.deflection, fabs(v) * t.normal, 0.01);
        CHECK_REL(t.tip_rotation, th * t.normal, 0.01);
    }
}

/* A foam face parallel to the wall (sheet along -z): the sheet in series with the foam's
 * translation (k_f) and rotation (k_f L_f^2 / 12 about the face centre): a 2 x 2 linear
 * system in the tip's displacement u and rotation w. */
static void test_small_flat(void)
{
    kc_elastic_params e = kc_elastic_defaults();
    e.foam_modulus = 0.003;      /* a foam soft against the sheet: the face stays pressed */
    kc_anchor_params a = anc[0]; /* bottom edge */
    double l = 30.0;
    a.bend = 0.0;
    double psi_u = kc_elastic_clamp_angle(&seg[0], &a, l, NULL, NULL);
    a.bend = psi_u + M_PI / 2; /* psi0 = psi_u - bend = -pi/2 */
    CHECK_NEAR(kc_elastic_clamp_angle(&seg[0], &a, l, NULL, NULL), -M_PI / 2, 1e-12);
    double T = a.foam_thick, Lf = a.foam_length, W = a.foam_width, L = a.sheet_length;
    double Xc = seg[0].R * cos(M_PI / 8);
    for (int c = 0; c < 2; c++) {
        double d0 = c ? 0.002 : 0.01, Xw = Xc + 0.5 * T - d0, Rp = sqrt(Xw * Xw + 0.25 * W * W);
        CHECK_NEAR(kc_elastic_free_gap(&seg[0], &a, l, Rp, NULL), d0, 1e-12);
        double EI = kc_elastic_sheet_EI(&a, &e), k = kc_elastic_foam_stiffness(&a, &e);
        double A = L * L * L / (3 * EI), B = L * L / (2 * EI), C = L / EI;
        double m11 = 1 + k * A + k * B * Lf / 2, m12 = k * A * Lf / 2 + k * B * Lf * Lf / 3;
        double m21 = k * B + k * C * Lf / 2, m22 = 1 + k * B * Lf / 2 + k * C * Lf * Lf / 3;
        double r1 = -d0 * (k * A + k * B * Lf / 2), r2 = -d0 * (k * B + k * C * Lf / 2);
        double det = m11 * m22 - m12 * m21, u = (r1 * m22 - m12 * r2) / det,
               w = (m11 * r2 - m21 * r1) / det;
        double N = k * (d0 + u + w * Lf / 2);
        CHECK(d0 + u > 0.0 && d0 + u + w * Lf > 0.0); /* the whole face pressed */
        kc_elastic_tip t;
        CHECK(kc_elastic_tip_at(&seg[0], &a, &e, 0, l, Rp, &t) == KC_OK);
        CHECK_REL(t.normal, N, 0.01);
        CHECK_REL(t.deflection, fabs(u), 0.01);
        CHECK_REL(t.tip_rotation, w, 0.01);
        CHECK_NEAR(t.contact_length, Lf, 1e-12);
        CHECK_REL(t.foam_compression, d0 + u + (w > 0 ? w * Lf : 0.0), 0.01);
    }
}

/* ---- large deflections: shooting on the elastica ODE ---------------------------------- */

typedef struct {
    double EI, L, T, Lf, W, Ef, sg, Xc, Yc, psi0, Xw;
    double tip[3]; /* X, Y, theta at the sheet tip, last shot */
    double Nf, Mf; /* foam resultant (N) and its moment sum Y dN (N mm), last shot */
    gsl_integration_workspace *ws;
} shoot;

static int elastica(double xi, const double y[], double f[], void *par)
{
    (void)xi;
    const double *q = par; /* N, Yr, EI */
    f[0] = cos(y[2]);
    f[1] = sin(y[2]);
    f[2] = q[0] * (q[1] - y[1]) / q[2]; /* EI theta' = moment of (-N, 0) at Y = Yr */
    return GSL_SUCCESS;
}

typedef struct {
    const shoot *sh;
    int moment;
} face_ctx;

/* pressure (MPa) x (1 or Y) at s along the face of the tip pose in sh->tip */
static double face_fn(double s, void *v)
{
    const face_ctx *c = v;
    const shoot *sh = c->sh;
    double th = sh->tip[2], X = sh->tip[0] + s * sh->Lf * cos(th) - sh->sg * 0.5 * sh->T * sin(th);
    double Y = sh->tip[1] + s * sh->Lf * sin(th) + sh->sg * 0.5 * sh->T * cos(th);
    double e = (X - sh->Xw) / sh->T, p = e > 0 ? sh->Ef * e / (1 - e) : 0.0;
    return c->moment ? p * Y : p;
}

static int shoot_f(const gsl_vector *x, void *v, gsl_vector *f)
{
    shoot *sh = v;
    double q[3] = {gsl_vector_get(x, 0), gsl_vector_get(x, 1), sh->EI};
    gsl_odeiv2_system sys = {elastica, NULL, 3, q};
    gsl_odeiv2_driver *d =
        gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, 1e-3, 1e-13, 1e-13);
    double y[3] = {sh->Xc, sh->Yc, sh->psi0}, xi = 0.0;
    int st = gsl_odeiv2_driver_apply(d, &xi, sh->L, y);
    gsl_odeiv2_driver_free(d);
    if (st)
        return st;
    memcpy(sh->tip, y, sizeof y);
    /* the pressed part of the face: the strain is linear along it */
    double th = y[2], e0 = (y[0] - sh->sg * 0.5 * sh->T * sin(th) - sh->Xw) / sh->T,
           e1 = e0 + sh->Lf * cos(th) / sh->T, s0 = 0.0, s1 = 1.0;
    if (e0 <= 0 && e1 <= 0)
        s0 = s1 = 0.0;
    else if (e0 < 0)
        s0 = -e0 / (e1 - e0);
    else if (e1 < 0)
        s1 = e0 / (e0 - e1);
    if (!(e0 < 1 && e1 < 1))
        return GSL_EDOM;
    double I0 = 0, I1 = 0, err;
    if (s1 > s0) {
        face_ctx c0 = {sh, 0}, c1 = {sh, 1};
        gsl_function F0 = {face_fn, &c0}, F1 = {face_fn, &c1};
        gsl_integration_qags(&F0, s0, s1, 0, 1e-13, 1000, sh->ws, &I0, &err);
        gsl_integration_qags(&F1, s0, s1, 0, 1e-13, 1000, sh->ws, &I1, &err);
    }
    sh->Nf = sh->W * sh->Lf * I0;
    sh->Mf = sh->W * sh->Lf * I1;
    gsl_vector_set(f, 0, q[0] - sh->Nf);
    gsl_vector_set(f, 1, q[0] * q[1] - sh->Mf);
    return GSL_SUCCESS;
}

/* The equilibrium by shooting; guess (N, Yr). Returns 0 on convergence. */
static int shoot_solve(shoot *sh, double N, double Yr)
{
    gsl_set_error_handler_off();
    sh->ws = gsl_integration_workspace_alloc(1000);
    gsl_multiroot_function F = {shoot_f, 2, sh};
    gsl_vector *x = gsl_vector_alloc(2);
    gsl_vector_set(x, 0, N);
    gsl_vector_set(x, 1, Yr);
    gsl_multiroot_fsolver *s = gsl_multiroot_fsolver_alloc(gsl_multiroot_fsolver_hybrids, 2);
    gsl_multiroot_fsolver_set(s, &F, x);
    int st = GSL_CONTINUE;
    for (int it = 0; it < 200 && st == GSL_CONTINUE; it++) {
        if (gsl_multiroot_fsolver_iterate(s))
            break;
        st = gsl_multiroot_test_residual(s->f, 1e-12);
    }
    shoot_f(s->x, sh, s->f); /* leave tip, Nf, Mf at the root */
    gsl_multiroot_fsolver_free(s);
    gsl_vector_free(x);
    gsl_integration_workspace_free(sh->ws);
    return st;
}

static void shoot_setup(shoot *sh, const kc_segment *s, const kc_anchor_params *a,
                        const kc_elastic_params *e, double l, double Rp)
{
    sh->EI = kc_elastic_sheet_EI(a, e);
    sh->L = a->sheet_length;
    sh->T = a->foam_thick;
    sh->Lf = a->foam_length;
    sh->W = a->foam_width;
    sh->Ef = e->foam_modulus;
    sh->sg = a->top ? -1.0 : 1.0;
    sh->Xc = s->R * cos(M_PI / s->p.N);
    sh->Yc = a->top ? l : 0.0;
    sh->psi0 = kc_elastic_clamp_angle(s, a, l, NULL, NULL);
    sh->Xw = sqrt(Rp * Rp - 0.25 * a->foam_width * a->foam_width);
}

static void test_shooting(void)
{
    struct {
        int i;
        double l, Es;
    } cases[] = {
        {0, 15.0, 3000}, {1, 5.0, 3000}, {0, 15.0, 300}, {0, 25.0, 3000}, {1, 10.0, 30000}};
    for (size_t c = 0; c < sizeof cases / sizeof *cases; c++) {
        int i = cases[c].i;
        kc_elastic_params e = kc_elastic_defaults();
        e.sheet_modulus = cases[c].Es;
        kc_elastic_tip t;
        CHECK(kc_elastic_tip_at(&seg[i], &anc[i], &e, 0, cases[c].l, RP, &t) == KC_OK);
        shoot sh;
        shoot_setup(&sh, &seg[i], &anc[i], &e, cases[c].l, RP);
        /* a rough guess: the shooting converges on its own */
        CHECK(shoot_solve(&sh, 1.01 * t.normal, t.z + 0.05) == GSL_SUCCESS);
        double rot = sh.tip[2] - sh.psi0, comp = 0.0;
        for (int end = 0; end < 2; end++)
            comp = fmax(comp, sh.tip[0] - sh.sg * 0.5 * sh.T * sin(sh.tip[2]) +
                                  end * sh.Lf * cos(sh.tip[2]) - sh.Xw);
        CHECK_REL(t.normal, sh.Nf, 0.01);
        CHECK_REL(t.tip_rotation, rot, 0.01);
        CHECK_REL(t.foam_compression, comp, 0.01);
        CHECK_NEAR(t.z, sh.Mf / sh.Nf, 0.01 * anc[i].foam_length);
        CHECK_NEAR(t.sheet_tip[0], sh.tip[0], 0.01 * t.deflection);
        CHECK_NEAR(t.sheet_tip[1], sh.tip[1], 0.01 * t.deflection);
        if (c == 0) { /* chain convergence, O(h^2) */
            double err[5];
            int links[5] = {4, 8, 16, 32, 64};
            for (int k = 0; k < 5; k++) {
                e.links = links[k];
                CHECK(kc_elastic_tip_at(&seg[i], &anc[i], &e, 0, cases[c].l, RP, &t) == KC_OK);
                err[k] = fabs(t.normal - sh.Nf) / sh.Nf;
            }
            for (int k = 1; k < 5; k++)
                CHECK(err[k] < 0.35 * err[k - 1]);
            CHECK(err[2] < 3e-3);
            CHECK(err[4] < 1e-4);
        }
    }
}

/* ---- derivatives by finite differences ------------------------------------------------ */

static void test_derivatives(void)
{
    kc_elastic_params e = kc_elastic_defaults();
    for (int i = 0; i < 2; i++) {
        const kc_segment *s = &seg[i];
        for (int g = 0; g <= 12; g++) {
            double l = s->lo + 1e-3 + (cut[i] - 0.01 - s->lo) * g / 12.0, h = 1e-4;
            kc_elastic_tip t, tp, tm;
            CHECK(kc_elastic_tip_at(s, &anc[i], &e, 0, l, RP, &t) == KC_OK);
            CHECK(kc_elastic_tip_at(s, &anc[i], &e, 0, l + h, RP, &tp) == KC_OK);
            CHECK(kc_elastic_tip_at(s, &anc[i], &e, 0, l - h, RP, &tm) == KC_OK);
            CHECK(t.touching && tp.touching && tm.touching);
            CHECK_NEAR(t.force, (tp.energy - tm.energy) / (2 * h), 1e-6 * fabs(t.force) + 1e-9);
            CHECK_NEAR(t.stiffness, (tp.force - tm.force) / (2 * h),
                       1e-5 * fabs(t.stiffness) + 1e-8);
            double U, dU, d2U;
            CHECK(kc_elastic_energy(s, &anc[i], &e, l, RP, &U, &dU, &d2U) == KC_OK);
            CHECK_NEAR(U, anc[i].count * t.energy, 1e-15);
            CHECK_NEAR(dU, anc[i].count * t.force, 1e-15);
            CHECK_NEAR(d2U, anc[i].count * t.stiffness, 1e-15);
        }
        /* C1 at onset: energy and force vanish continuously; none beyond */
        kc_elastic_tip t;
        CHECK(kc_elastic_tip_at(s, &anc[i], &e, 0, cut[i] - 1e-6, RP, &t) == KC_OK);
        CHECK(t.touching);
        CHECK(fabs(t.force) < 1e-6 && t.energy < 1e-12 && t.energy > 0.0);
        CHECK(kc_elastic_tip_at(s, &anc[i], &e, 0, cut[i] + 1e-6, RP, &t) == KC_OK);
        CHECK(!t.touching && t.force == 0.0 && t.energy == 0.0 && t.normal == 0.0);
    }
}

/* A warm start (the previous shape) gives the cold start's state. */
static void test_warm(void)
{
    kc_elastic_params e = kc_elastic_defaults();
    for (int i = 0; i < 2; i++) {
        kc_elastic_warm w;
        memset(&w, 0, sizeof w);
        int warm_iters = 0, cold_iters = 0;
        for (int g = 0; g <= 400; g++) { /* 0.01 mm steps in and out of contact */
            double l = cut[i] + 0.5 - 0.01 * (g <= 200 ? g : 400 - g);
            kc_elastic_tip tw, tc;
            CHECK(kc_elastic_tip_warm(&seg[i], &anc[i], &e, 0, l, RP, &w, &tw) == KC_OK);
            CHECK(kc_elastic_tip_at(&seg[i], &anc[i], &e, 0, l, RP, &tc) == KC_OK);
            CHECK(tw.touching == tc.touching);
            CHECK_NEAR(tw.energy, tc.energy, 1e-12 * (1 + tc.energy));
            CHECK_NEAR(tw.force, tc.force, 1e-9 * (1 + fabs(tc.force)));
            CHECK_NEAR(tw.stiffness, tc.stiffness, 1e-9 * (1 + fabs(tc.stiffness)));
            CHECK_NEAR(tw.normal, tc.normal, 1e-9 * (1 + tc.normal));
            warm_iters += tw.iterations;
            cold_iters += tc.iterations;
        }
        CHECK(warm_iters < 0.8 * cold_iters);
    }
}

/* A warm start with the shape's slope (what the table build keeps: rel + drel (l' - l)) gives
 * the same state in fewer Newton iterations than the plain previous shape. The slope here is
 * a central difference of two cold solves (independent of the build's sensitivity). */
static void test_warm_slope(void)
{
    kc_elastic_params e = kc_elastic_defaults();
    for (int i = 0; i < 2; i++) {
        int plain_iters = 0, slope_iters = 0;
        for (int g = 0; g < 20; g++) {
            double l = seg[i].lo + 1.0 + 0.5 * g, d = 1e-4, h = 0.25; /* in contact */
            kc_elastic_warm wm, wp, w;
            memset(&wm, 0, sizeof wm);
            memset(&wp, 0, sizeof wp);
            kc_elastic_tip t;
            CHECK(kc_elastic_tip_warm(&seg[i], &anc[i], &e, 0, l - d, RP, &wm, &t) == KC_OK);
            CHECK(kc_elastic_tip_warm(&seg[i], &anc[i], &e, 0, l + d, RP, &wp, &t) == KC_OK);
            memset(&w, 0, sizeof w);
            CHECK(kc_elastic_tip_warm(&seg[i], &anc[i], &e, 0, l, RP, &w, &t) == KC_OK && t.touching);
            CHECK(w.n == e.links && !w.slope); /* a tip's own solves keep no slope */
            kc_elastic_warm ws = w;
            ws.slope = 1;
            ws.l = l;
            for (int k = 1; k <= w.n; k++)
                ws.drel[k] = (wp.rel[k] - wm.rel[k]) / (2 * d);
            kc_elastic_tip a, b, c;
            CHECK(kc_elastic_tip_warm(&seg[i], &anc[i], &e, 0, l + h, RP, &w, &a) == KC_OK);
            CHECK(kc_elastic_tip_warm(&seg[i], &anc[i], &e, 0, l + h, RP, &ws, &b) == KC_OK);
            CHECK(kc_elastic_tip_at(&seg[i], &anc[i], &e, 0, l + h, RP, &c) == KC_OK);
            CHECK_NEAR(b.energy, c.energy, 1e-12 * (1 + c.energy));
            CHECK_NEAR(b.force, c.force, 1e-9 * (1 + fabs(c.force)));
            CHECK_NEAR(b.normal, c.normal, 1e-9 * (1 + c.normal));
            plain_iters += a.iterations;
            slope_iters += b.iterations;
        }
        printf("segment %d: %d Newton iterations from the previous shape, %d with its slope\n", i,
               plain_iters, slope_iters);
        CHECK(slope_iters < plain_iters);
    }
}

/* ---- limits and bounds ---------------------------------------------------------------- */

static void test_limits(void)
{
    kc_elastic_params e = kc_elastic_defaults();
    for (int i = 0; i < 2; i++) {
        const kc_segment *s = &seg[i];
        double l = s->lo;
        kc_elastic_tip t0, t;
        CHECK(kc_elastic_tip_at(s, &anc[i], &e, 0, l, RP, &t0) == KC_OK);
        /* a sheet of jelly: the wall pushes back with next to nothing */
        kc_elastic_params soft = e;
        soft.sheet_modulus = 1e-3;
        CHECK(kc_elastic_tip_at(s, &anc[i], &soft, 0, l, RP, &t) == KC_OK);
        CHECK(t.touching && t.normal < 1e-5 * t0.normal && fabs(t.force) < 1e-5 * fabs(t0.force));
        CHECK(t.sheet_radius <= RP + 1e-9);
        /* a rigid sheet: the foam alone takes the interference (while it can) */
        kc_elastic_params stiff = e;
        stiff.sheet_modulus = 1e9;
        double l2 = cut[i] - 2.0, gap = kc_elastic_free_gap(s, &anc[i], l2, RP, NULL);
        CHECK(kc_elastic_tip_at(s, &anc[i], &stiff, 0, l2, RP, &t) == KC_OK);
        CHECK_NEAR(t.foam_compression, gap, 1e-4 * gap);
        CHECK(t.deflection < 1e-4 && t.normal > 0.1);
        /* huge interference (a bend designed 15 mm (I) / 5 mm (II) past the wall at the
         * cut-off: 22.3 and 11.8 mm of rigid interference at the contracted stop): the foam
         * compresses towards, never to, its thickness */
        kc_elastic_params steel = e;
        steel.sheet_modulus = 1e6; /* 5 x steel: the foam crushed to 1e-6 of its thickness */
        kc_anchor_params big = anc[i];
        CHECK(kc_anchor_design_preload(s, &big, cut[i], RP, i ? 5.0 : 15.0, &big.bend) == KC_OK);
        CHECK(kc_anchor_radius(s, &big, l) - RP > 11.0);
        for (int k = 0; k < 3; k++) {
            kc_elastic_params p = k == 0 ? e : k == 1 ? steel : soft;
            CHECK(kc_elastic_tip_at(s, &big, &p, 0, l, RP, &t) == KC_OK);
            CHECK(t.foam_compression < big.foam_thick);
            CHECK(k != 1 || t.foam_compression > 0.9999 * big.foam_thick);
            CHECK(t.sheet_radius <= RP + 1e-9);
            CHECK(t.radius == RP && isfinite(t.normal) && isfinite(t.stiffness));
        }
        /* every tip of the prototype, over the whole range: inside the pipe */
        for (int g = 0; g <= 30; g++) {
            double ll = s->lo + (s->l1 - s->lo) * g / 30.0;
            for (int k = 0; k < anc[i].count; k++) {
                CHECK(kc_elastic_tip_at(s, &anc[i], &e, k, ll, RP, &t) == KC_OK);
                CHECK(t.sheet_radius <= RP + 1e-9);
                CHECK(t.foam_compression < anc[i].foam_thick);
                if (t.touching) {
                    CHECK(t.radius == RP);
                    CHECK(t.normal > 0.0 && t.energy > 0.0);
                }
            }
        }
    }
}

/* Tips of one segment are alike; top- and bottom-edge anchors of one segment are mirror
 * images (same rigid radius at every length, test_anchor): the same energy. */
static void test_symmetry(void)
{
    kc_elastic_params e = kc_elastic_defaults();
    kc_anchor_params top = anc[0];
    top.top = 1;
    for (int g = 0; g <= 10; g++) {
        double l = seg[0].lo + (cut[0] - seg[0].lo) * g / 10.0;
        kc_elastic_tip b, t, t1;
        CHECK(kc_elastic_tip_at(&seg[0], &anc[0], &e, 0, l, RP, &b) == KC_OK);
        CHECK(kc_elastic_tip_at(&seg[0], &top, &e, 0, l, RP, &t) == KC_OK);
        CHECK(kc_elastic_tip_at(&seg[0], &top, &e, 1, l, RP, &t1) == KC_OK);
        CHECK_NEAR(b.energy, t.energy, 1e-9 * (1 + b.energy));
        CHECK_NEAR(b.force, t.force, 1e-9 * (1 + fabs(b.force)));
        CHECK_NEAR(b.normal, t.normal, 1e-9);
        CHECK_NEAR(t1.energy, t.energy, 1e-12);
        CHECK_NEAR(remainder(t1.angle - t.angle, 2 * M_PI), 2 * M_PI / 4, 1e-12);
    }
}

/* ---- parameters and the preload designer ---------------------------------------------- */

static void test_params(void)
{
    kc_elastic_params e = kc_elastic_defaults(), b;
    const char *bad;
    CHECK(kc_elastic_check(&seg[0], &anc[0], &e, RP, &bad) == KC_OK && bad == NULL);
    CHECK_NEAR(kc_elastic_sheet_EI(&anc[0], &e), 3000 * 15 * 0.125 / 12, 1e-12);
    CHECK_NEAR(kc_elastic_foam_stiffness(&anc[0], &e), 0.03 * 15 * 18 / 10, 1e-12);
    struct {
        const char *field;
        double *x;
        double v;
    } cases[] = {{"sheet_modulus", &b.sheet_modulus, 0.0},
                 {"sheet_modulus", &b.sheet_modulus, NAN},
                 {"sheet_thickness", &b.sheet_thickness, -1.0},
                 {"sheet_width", &b.sheet_width, -1.0},
                 {"foam_modulus", &b.foam_modulus, INFINITY}};
    for (size_t k = 0; k < sizeof cases / sizeof *cases; k++) {
        b = e;
        *cases[k].x = cases[k].v;
        kc_elastic_tip t;
        CHECK(kc_elastic_check(&seg[0], &anc[0], &b, RP, &bad) == KC_EDOM);
        CHECK(bad && strcmp(bad, cases[k].field) == 0);
        CHECK(kc_elastic_tip_at(&seg[0], &anc[0], &b, 0, 20.0, RP, &t) == KC_EDOM);
    }
    b = e;
    b.links = 3;
    CHECK(kc_elastic_check(&seg[0], &anc[0], &b, RP, &bad) == KC_EDOM && !strcmp(bad, "links"));
    b.links = KC_ELASTIC_MAX_LINKS + 1;
    CHECK(kc_elastic_check(&seg[0], &anc[0], &b, RP, &bad) == KC_EDOM);
    CHECK(kc_elastic_check(&seg[0], &anc[0], &e, 30.0, &bad) == KC_EDOM &&
          !strcmp(bad, "pipe_radius")); /* the hinge outside the wall */
    CHECK(kc_elastic_check(&seg[0], &anc[0], &e, 7.0, &bad) == KC_EDOM);
    /* the preload designer: the free anchor reaches preload past the wall at the cut-off */
    for (int i = 0; i < 2; i++) {
        kc_anchor_params a = anc[i];
        double bend;
        CHECK(kc_anchor_design_preload(&seg[i], &a, cut[i], RP, 0.0, &bend) == KC_OK);
        CHECK_NEAR(bend, anc[i].bend, 1e-12);
        CHECK(kc_anchor_design_preload(&seg[i], &a, cut[i], RP, 2.0, &a.bend) == KC_OK);
        CHECK_NEAR(kc_anchor_radius(&seg[i], &a, cut[i]), RP + 2.0, 1e-9);
        kc_elastic_tip t;
        CHECK(kc_elastic_tip_at(&seg[i], &a, &e, 0, cut[i], RP, &t) == KC_OK);
        CHECK(t.touching && t.normal > 0.0);
        CHECK(kc_anchor_design_preload(&seg[i], &a, cut[i], RP, NAN, &bend) == KC_EDOM);
        CHECK(kc_anchor_design_preload(&seg[i], &a, cut[i], RP, -RP, &bend) == KC_EDOM);
    }
}

static const check_case cases[] = {
    CHECK_CASE(test_clamp),
    CHECK_CASE(test_gap),
    CHECK_CASE(test_small_corner),
    CHECK_CASE(test_small_flat),
    CHECK_CASE(test_shooting),
    CHECK_CASE(test_derivatives),
    CHECK_CASE(test_warm),
    CHECK_CASE(test_warm_slope),
    CHECK_CASE(test_limits),
    CHECK_CASE(test_symmetry),
    CHECK_CASE(test_params),
};

/* every case uses the prototype's two segments and anchors */
static int setup(void)
{
    prototype();
    return 0;
}

int main(int argc, char **argv)
{
    return check_run(argc, argv, cases, CHECK_COUNT(cases), setup, NULL);
}
