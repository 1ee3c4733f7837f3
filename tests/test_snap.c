/* The snap as dynamics (model/snap.h) on the prototype: energy, the landing against the
 * tracker, no momentum in the robot frame, convergence of the scheme, the effective mass by
 * hand, the prototype's snap durations and cost, bad input. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "model/snap.h"
#include "tests/check.h"

/* The prototype (scenes/prototype.cfg): table 1 segments with K = 5000 N mm, plates 11 / 7 /
 * 48 g at the default rim radius, the paper's own mass (150 gsm, the schema's default). */
static const kc_segment_params proto[2] = {{8, 30, 0.8, 15, NAN, NAN, 5000},
                                           {8, 30, 0.6, 5, NAN, NAN, 5000}};
static const double plate_mass[3] = {11.0, 7.0, 48.0};

typedef struct {
    kc_chain c;
    kc_robot r;
    kc_jump stretch, compress; /* the quasi-static jumps (exact tracker) */
} proto_t;

static void proto_init(proto_t *p)
{
    kc_segment s[2];
    const char *bad;
    for (int i = 0; i < 2; i++)
        CHECK(kc_segment_init(&s[i], &proto[i], 1, &bad) == KC_OK);
    CHECK(kc_chain_init(&p->c, s, 2) == KC_OK);
    memset(&p->r, 0, sizeof p->r);
    p->r.n = 2;
    p->r.seg = p->c.seg;
    for (int k = 0; k < 3; k++) {
        p->r.plate_mass[k] = plate_mass[k];
        p->r.rim_radius[k] = kc_robot_rim_default(&p->r, k);
    }
    for (int i = 0; i < 2; i++)
        p->r.seg_mass[i] = kc_segment_paper_mass(&p->c.seg[i], KC_PAPER_GSM);
    p->r.pipe_radius = INFINITY;
    kc_path_opts o = {1, 0.0, 0, NULL};
    for (int dir = KC_STRETCH; dir >= KC_COMPRESS; dir -= 2) {
        kc_path P;
        CHECK(kc_path_trace(&p->c, dir, &o, &P) == KC_OK);
        CHECK(P.n_jumps == 1);
        *(dir == KC_STRETCH ? &p->stretch : &p->compress) = P.jumps[0];
        kc_path_free(&P);
    }
}

/* The lumped masses by hand (model/gait.h's description): m_k (g), I_k (g mm^2). */
static void lumped(const proto_t *p, double *m, double *I)
{
    for (int k = 0; k < 3; k++) {
        double R = p->r.rim_radius[k];
        m[k] = plate_mass[k];
        I[k] = 0.5 * plate_mass[k] * R * R;
    }
    for (int i = 0; i < 2; i++) /* segment i: half on plate i, half on plate i + 1 */
        for (int k = i; k <= i + 1; k++) {
            double ms = 0.5 * p->r.seg_mass[i], Rs = p->c.seg[i].R;
            m[k] += ms;
            I[k] += ms * Rs * Rs;
        }
}

static double released(const kc_jump *J)
{
    return J->before.E - J->after.E;
}

/* Run until settled or t_max; returns the status of the last step. */
static int run(kc_snap *s, double dt, double rate, double t_max)
{
    int st = KC_OK;
    while (!s->settled && s->t < t_max && st == KC_OK)
        st = kc_snap_step(s, dt, rate, NULL);
    return st;
}

/* The options of these tests: a kick of 0.3 mm off the fold (with l_t held the state leaves
 * a fold within a few tenths of a second), and settle_mm when > 0; DAMP5, five times the
 * default damping (the landings settle sooner). */
static kc_snap_opts test_opts(double settle_mm)
{
    kc_snap_opts o = kc_snap_default_opts();
    o.kick_mm = 0.3;
    if (settle_mm > 0)
        o.settle_mm = settle_mm;
    return o;
}
static const double DAMP5[2] = {5.0 * KC_SNAP_DAMPING_DEFAULT, 5.0 * KC_SNAP_DAMPING_DEFAULT};

/* No damping, nothing touching, l_t held: T + U is conserved over the whole stretch snap
 * (escape from the fold, landing, oscillation about it) within 1e-3 of the energy the jump
 * releases; on the compress snap, where segment I slams onto its stop, T + U + the impact
 * loss is (the impact is the only loss, and it is most of the released energy). */
static void test_energy(void)
{
    proto_t p;
    proto_init(&p);
    double zero[2] = {0.0, 0.0};
    kc_snap_opts o = test_opts(0);
    for (int dir = 0; dir < 2; dir++) {
        const kc_jump *J = dir ? &p.compress : &p.stretch;
        kc_snap s;
        CHECK(kc_snap_start(&s, &p.r, &p.c, J->before.l, NULL, zero, J->after.l, &o) == KC_OK);
        double H0 = s.T + s.U, worst = 0.0, lmax = 0.0;
        while (s.t < 1.0) {
            CHECK(kc_snap_step(&s, 1e-3, 0.0, NULL) == KC_OK);
            worst = fmax(worst, fabs(s.T + s.U + s.impact_loss - H0));
            lmax = fmax(lmax, fabs(s.l[0] - J->before.l[0]));
            CHECK_NEAR(s.l[0] + s.l[1], J->lt, 1e-12);
        }
        printf("  %s snap, undamped: |T + U + impact loss - E0| <= %.3g N mm of %.4g released "
               "(%.2g); impact loss %.4g N mm in %d impacts; %ld substeps\n",
               dir ? "compress" : "stretch", worst, released(J), worst / released(J),
               s.impact_loss, s.n_impacts, s.substeps);
        CHECK(worst <= 1e-3 * released(J));
        CHECK(lmax > 0.5 * fabs(J->after.l[0] - J->before.l[0])); /* it did jump */
        CHECK(s.damping_loss == 0.0);
        if (dir) {
            CHECK(s.n_impacts >= 1 && s.impact_loss > 0.5 * released(J));
        } else {
            CHECK(s.n_impacts == 0 && s.impact_loss == 0.0);
        }
    }
}

/* With damping and l_t held, the settled state is the tracker's landing (moved across the
 * jump and back to the jump's l_t along the landed branch) within 1e-6 mm, l_t is held to
 * 1e-12 mm, and the tension is the landing's chain force. The energy balance closes with
 * the damping and impact losses. */
static void test_landing(void)
{
    proto_t p;
    proto_init(&p);
    kc_snap_opts o = test_opts(1e-8);
    const double *c_damp = DAMP5;
    for (int dir = 0; dir < 2; dir++) {
        const kc_jump *J = dir ? &p.compress : &p.stretch;
        kc_tracker t;
        CHECK(kc_tracker_start(&t, &p.c, KC_STRETCH) == KC_OK);
        if (dir) /* to the far end, then back across the compress jump */
            CHECK(kc_tracker_move(&t, p.c.lt_extended, NULL) == KC_OK);
        double past = dir ? J->lt - 1.0 : J->lt + 1.0;
        CHECK(kc_tracker_move(&t, past, NULL) == KC_OK);
        CHECK(kc_tracker_move(&t, J->lt, NULL) == KC_OK);
        double land[KC_CHAIN_MAX];
        kc_tracker_lengths(&t, land);
        CHECK_NEAR(land[0], J->after.l[0], 1e-9); /* the tracker agrees with its path */
        kc_snap s;
        CHECK(kc_snap_start(&s, &p.r, &p.c, J->before.l, NULL, c_damp, J->after.l, &o) ==
              KC_OK);
        double H0 = s.T + s.U;
        CHECK(run(&s, 1e-3, 0.0, 30.0) == KC_OK);
        CHECK(s.settled);
        printf("  %s snap (damping %.3g N s/mm): settled in %.3f s, lengths - tracker %.2g %.2g "
               "mm, tension %.6f N (tracker %.6f N), energy balance %.2g N mm\n",
               dir ? "compress" : "stretch", c_damp[0], s.t, s.l[0] - land[0],
               s.l[1] - land[1], s.tension, t.F,
               s.T + s.U + s.damping_loss + s.impact_loss - H0);
        for (int i = 0; i < 2; i++) {
            CHECK_NEAR(s.l[i], land[i], 1e-6);
            CHECK(s.stop[i] == t.stop[i]);
        }
        CHECK_NEAR(s.l[0] + s.l[1], J->lt, 1e-12);
        CHECK_NEAR(s.tension, t.F, 1e-6);
        CHECK(s.residual <= 1e-6);
        CHECK_NEAR(s.T + s.U + s.damping_loss + s.impact_loss, H0, 1e-3 * released(J));
    }
}

/* No momentum: along the damped stretch snap, the plates of kc_robot_shape (model/gait.c's
 * frame) keep their centre of mass at the origin and their inertia-weighted mean twist at 0
 * (with the masses lumped by hand here); their velocities by central differences of those
 * positions carry no momentum and no axial angular momentum, and agree with
 * kc_snap_plate_velocities; their kinetic energy is the snap's T. */
static void test_momentum(void)
{
    proto_t p;
    proto_init(&p);
    double m[3], I[3], M = 0.0, SI = 0.0;
    lumped(&p, m, I);
    for (int k = 0; k < 3; k++)
        M += m[k], SI += I[k];
    kc_snap_opts o = test_opts(0);
    kc_snap s;
    CHECK(kc_snap_start(&s, &p.r, &p.c, p.stretch.before.l, NULL, NULL, p.stretch.after.l, &o) ==
          KC_OK);
    const double dt = 1e-5;
    double worst_x = 0.0, worst_a = 0.0, worst_p = 0.0, worst_L = 0.0, worst_T = 0.0,
           worst_v = 0.0;
    int checked = 0;
    kc_shape sh[3];
    double lprev[2], vmid[2], lmid[2];
    while (s.t < 0.6) {
        CHECK(kc_snap_step(&s, 2e-3, 0.0, NULL) == KC_OK);
        if (s.T < 1e-3 * released(&p.stretch))
            continue;
        /* three states dt apart: positions at each, central differences at the middle */
        memcpy(lprev, s.l, sizeof lprev);
        kc_snap q = s;
        CHECK(kc_robot_shape(&p.r, q.l, &sh[0]) == KC_OK);
        CHECK(kc_snap_step(&q, dt, 0.0, NULL) == KC_OK);
        memcpy(lmid, q.l, sizeof lmid);
        memcpy(vmid, q.v, sizeof vmid);
        double Tmid = q.T;
        CHECK(kc_robot_shape(&p.r, q.l, &sh[1]) == KC_OK);
        CHECK(kc_snap_step(&q, dt, 0.0, NULL) == KC_OK);
        CHECK(kc_robot_shape(&p.r, q.l, &sh[2]) == KC_OK);
        double px = 0.0, La = 0.0, T = 0.0, dx[3], dphi[3];
        kc_snap_plate_velocities(&q, lmid, vmid, dx, dphi);
        for (int j = 0; j < 3; j++) {
            double sx = 0.0, sa = 0.0;
            for (int k = 0; k < 3; k++) {
                sx += m[k] * sh[j].plate_x[k];
                sa += I[k] * sh[j].plate_angle[k];
            }
            worst_x = fmax(worst_x, fabs(sx / M));
            worst_a = fmax(worst_a, fabs(sa / SI));
        }
        for (int k = 0; k < 3; k++) {
            double vx = (sh[2].plate_x[k] - sh[0].plate_x[k]) / (2.0 * dt);
            double va = (sh[2].plate_angle[k] - sh[0].plate_angle[k]) / (2.0 * dt);
            px += m[k] * vx;
            La += I[k] * va;
            T += 0.5 * KC_SNAP_FORCE_PER_GMMS2 * (m[k] * vx * vx + I[k] * va * va);
            worst_v = fmax(worst_v, fabs(vx - dx[k]) / (fabs(vmid[0]) + 1.0));
        }
        worst_p = fmax(worst_p, fabs(px) / (M * (fabs(vmid[0]) + 1.0)));
        worst_L = fmax(worst_L, fabs(La) / (SI * (fabs(vmid[0]) + 1.0)));
        worst_T = fmax(worst_T, fabs(T - Tmid) / Tmid);
        checked++;
    }
    printf("  %d states: centre of mass %.2g mm, mean twist %.2g rad; momentum %.2g, axial "
           "angular momentum %.2g (per mm/s); T from the plates - T %.2g relative; plate "
           "velocities %.2g\n",
           checked, worst_x, worst_a, worst_p, worst_L, worst_T, worst_v);
    CHECK(checked > 50);
    CHECK(worst_x <= 1e-12 && worst_a <= 1e-14);
    CHECK(worst_p <= 1e-9 && worst_L <= 1e-9);
    CHECK(worst_T <= 1e-5);
    CHECK(worst_v <= 1e-5);
}

/* Convergence: fixed substeps H (h_max = H, steps_per_period at its minimum, one substep per
 * call) of 1, 1/2 and 1/4 ms: the lengths at 0.3 s and the time segment I first reaches its
 * landing length change by the scheme's order, 2 (the ratio of successive changes 4). */
static void test_convergence(void)
{
    proto_t p;
    proto_init(&p);
    double l_at[3], t_cross[3];
    for (int r = 0; r < 3; r++) {
        double H = 1e-3 / (1 << r);
        kc_snap_opts o = test_opts(0);
        o.steps_per_period = 1.0;
        o.h_max = H;
        kc_snap s;
        CHECK(kc_snap_start(&s, &p.r, &p.c, p.stretch.before.l, NULL, NULL, p.stretch.after.l,
                            &o) == KC_OK);
        double target = p.stretch.after.l[0], prev_l = s.l[0], prev_t = 0.0;
        t_cross[r] = NAN;
        int steps = (int)lround(0.3 / H);
        for (int k = 0; k < steps; k++) {
            CHECK(kc_snap_step(&s, H, 0.0, NULL) == KC_OK);
            if (isnan(t_cross[r]) && s.l[0] >= target) /* cubic enough: linear in time */
                t_cross[r] = prev_t + (target - prev_l) / (s.l[0] - prev_l) * (s.t - prev_t);
            prev_l = s.l[0];
            prev_t = s.t;
        }
        CHECK(s.substeps == steps);
        l_at[r] = s.l[0];
    }
    double rl = fabs(l_at[0] - l_at[1]) / fabs(l_at[1] - l_at[2]);
    double rt = fabs(t_cross[0] - t_cross[1]) / fabs(t_cross[1] - t_cross[2]);
    printf("  l_I(0.3 s) %.9f %.9f %.9f mm: ratio %.2f; first reaching the landing at %.7f "
           "%.7f %.7f s: ratio %.2f\n",
           l_at[0], l_at[1], l_at[2], rl, t_cross[0], t_cross[1], t_cross[2], rt);
    CHECK(rl > 3.0 && rl < 5.5);
    CHECK(rt > 3.0 && rt < 5.5);
}

/* The effective mass of n = 2 with l_t held, by hand: q = l_I, l_II = l_t - q; the plates'
 * axial velocities relative to the centre of mass give mu_x = m_1 (m_0 + m_2) / M; their
 * turns A = (0, alpha_I, alpha_I + alpha_II) give A' = (0, a_I, a_I - a_II) q' (a = d alpha /
 * dl by central differences of kc_alpha_at_length), and the turn relative to the mean
 * I-weighted twist mu_phi = sum I_k A'_k^2 - (sum I_k A'_k)^2 / sum I_k. T = 1/2 mu q'^2. */
static void test_effective_mass(void)
{
    proto_t p;
    proto_init(&p);
    double m[3], I[3];
    lumped(&p, m, I);
    double M = m[0] + m[1] + m[2], SI = I[0] + I[1] + I[2];
    kc_snap s;
    CHECK(kc_snap_start(&s, &p.r, &p.c, p.stretch.before.l, NULL, NULL, NULL, NULL) == KC_OK);
    const double lt = p.stretch.lt;
    for (double q = 16.0; q <= 76.0; q += 6.0) {
        double l[2] = {q, lt - q}, a[2], e = 1e-5;
        if (l[1] < p.c.seg[1].lo || l[1] > p.c.seg[1].hi - 1e-3)
            continue;
        for (int i = 0; i < 2; i++)
            a[i] = (kc_alpha_at_length(&p.c.seg[i], l[i] + e) -
                    kc_alpha_at_length(&p.c.seg[i], l[i] - e)) /
                   (2.0 * e);
        double Ap[3] = {0.0, a[0], a[0] - a[1]}, s1 = 0.0, s2 = 0.0;
        for (int k = 0; k < 3; k++) {
            s1 += I[k] * Ap[k];
            s2 += I[k] * Ap[k] * Ap[k];
        }
        double mu = m[1] * (m[0] + m[2]) / M + s2 - s1 * s1 / SI; /* g */
        double Mm[4], v[2] = {1.0, -1.0};
        kc_snap_mass_matrix(&s, l, Mm);
        CHECK_REL(Mm[0] - Mm[1] - Mm[2] + Mm[3], mu, 1e-8);
        CHECK_REL(2.0 * kc_snap_kinetic(&s, l, v) / KC_SNAP_FORCE_PER_GMMS2, mu, 1e-8);
        if (fabs(q - 40.0) < 3.0)
            printf("  l_I = %.0f mm: mu = %.4f g (translation %.4f g)\n", q, mu,
                   m[1] * (m[0] + m[2]) / M);
    }
}

/* A contact force Q (a constant push on segment I, as an anchor's reaction): the settled
 * state balances it, F_I - Q_I = F_II = tension (forces from kc_chain_segment here), and the
 * energy balance closes with the work of Q. */
static void test_contact_force(void)
{
    proto_t p;
    proto_init(&p);
    kc_snap_opts o = test_opts(1e-8);
    const double *c_damp = DAMP5;
    double Q[2] = {0.01, 0.0};
    const kc_jump *J = &p.stretch;
    kc_snap s;
    CHECK(kc_snap_start(&s, &p.r, &p.c, J->before.l, NULL, c_damp, J->after.l, &o) == KC_OK);
    double H0 = s.T + s.U;
    int st = KC_OK;
    while (!s.settled && s.t < 30.0 && st == KC_OK)
        st = kc_snap_step(&s, 1e-3, 0.0, Q);
    CHECK(st == KC_OK && s.settled);
    double F0, F1;
    kc_chain_segment(&p.c, 0, s.l[0], NULL, &F0, NULL);
    kc_chain_segment(&p.c, 1, s.l[1], NULL, &F1, NULL);
    printf("  Q_I = %.3g N: settled at %.3f s, l_I %.6f mm (%+.4f mm from the free landing), "
           "F_I - Q_I - F_II = %.2g N, tension %.6f N; work of Q %.4g N mm\n",
           Q[0], s.t, s.l[0], s.l[0] - J->after.l[0], F0 - Q[0] - F1, s.tension, s.work_Q);
    CHECK_NEAR(F0 - Q[0], F1, 1e-6);
    CHECK_NEAR(s.tension, F1, 1e-6);
    CHECK(s.l[0] > J->after.l[0]); /* pushed longer */
    CHECK_NEAR(s.l[0] + s.l[1], J->lt, 1e-12);
    CHECK_NEAR(s.T + s.U + s.damping_loss + s.impact_loss - s.work_Q, H0, 1e-3 * released(J));
}

/* Three segments (n is not special): the first stretch jump of a chain I / II / III
 * (lambda 0.8, 0.7, 0.6) with plates 11 / 7 / 7 / 48 g: undamped, T + U is conserved within
 * 1e-3 of the released energy; damped, it settles on the tracker's landing within 1e-6 mm. */
static void test_three_segments(void)
{
    kc_segment_params q[3] = {proto[0], {8, 30, 0.7, 10, NAN, NAN, 5000}, proto[1]};
    kc_segment sg[3];
    const char *bad;
    for (int i = 0; i < 3; i++)
        CHECK(kc_segment_init(&sg[i], &q[i], 1, &bad) == KC_OK);
    kc_chain c;
    CHECK(kc_chain_init(&c, sg, 3) == KC_OK);
    kc_robot r;
    memset(&r, 0, sizeof r);
    r.n = 3;
    r.seg = c.seg;
    const double pm[4] = {11.0, 7.0, 7.0, 48.0};
    for (int k = 0; k < 4; k++) {
        r.plate_mass[k] = pm[k];
        r.rim_radius[k] = kc_robot_rim_default(&r, k);
    }
    for (int i = 0; i < 3; i++)
        r.seg_mass[i] = kc_segment_paper_mass(&c.seg[i], KC_PAPER_GSM);
    kc_path P;
    kc_path_opts po = {1, 0.0, 0, NULL};
    CHECK(kc_path_trace(&c, KC_STRETCH, &po, &P) == KC_OK);
    CHECK(P.n_jumps >= 1);
    if (P.n_jumps < 1)
        return;
    kc_jump J = P.jumps[0];
    kc_path_free(&P);
    for (int damped = 0; damped < 2; damped++) {
        kc_snap_opts o = test_opts(1e-8);
        double cd[3];
        for (int i = 0; i < 3; i++)
            cd[i] = damped ? 5.0 * KC_SNAP_DAMPING_DEFAULT : 0.0;
        kc_snap s;
        CHECK(kc_snap_start(&s, &r, &c, J.before.l, NULL, cd, J.after.l, &o) == KC_OK);
        double H0 = s.T + s.U, worst = 0.0;
        int st = KC_OK;
        while ((damped ? !s.settled && s.t < 30.0 : s.t < 1.0) && st == KC_OK) {
            st = kc_snap_step(&s, 1e-3, 0.0, NULL);
            worst = fmax(worst, fabs(s.T + s.U + s.damping_loss + s.impact_loss - H0));
        }
        CHECK(st == KC_OK);
        CHECK(worst <= 1e-3 * (J.before.E - J.after.E));
        CHECK_NEAR(s.l[0] + s.l[1] + s.l[2], J.lt, 1e-12);
        if (damped) {
            CHECK(s.settled);
            for (int i = 0; i < 3; i++)
                CHECK_NEAR(s.l[i], J.after.l[i], 1e-6);
        }
        printf("  n = 3, %s: jump at l_t %.4f mm, %.3f -> %.3f | %.3f -> %.3f | %.3f -> %.3f mm; "
               "energy error %.2g of %.4g N mm; %s at %.3f s, off the tracker by %.2g mm\n",
               damped ? "damped" : "undamped", J.lt, J.before.l[0], J.after.l[0], J.before.l[1],
               J.after.l[1], J.before.l[2], J.after.l[2], worst, J.before.E - J.after.E,
               s.settled ? "settled" : "still moving", s.t,
               fmax(fabs(s.l[0] - J.after.l[0]),
                    fmax(fabs(s.l[1] - J.after.l[1]), fabs(s.l[2] - J.after.l[2]))));
    }
}

static double cpu_now(void)
{
    return (double)clock() / CLOCKS_PER_SEC;
}

/* The prototype's two snaps at the default damping with the drive moving l_t at its mean
 * rate (2 x (stretch jump - compress jump) / 6.7 s: the drive's triangle wave without its
 * margins): the times to land (segment I reaches its landing length), to an amplitude of
 * 1 mm and to settled (1e-3 mm), and the CPU time of a snap. */
static void test_prototype_durations(void)
{
    proto_t p;
    proto_init(&p);
    double rate = 2.0 * (p.stretch.lt - p.compress.lt) / 6.7;
    for (int dir = 0; dir < 2; dir++) {
        const kc_jump *J = dir ? &p.compress : &p.stretch;
        double r = dir ? -rate : rate, t_land = NAN, t_1mm = NAN;
        long n_land = 0, n_1mm = 0;
        kc_snap s;
        double c0 = cpu_now();
        int reps = 0;
        do { /* repeated for the CPU time */
            CHECK(kc_snap_start(&s, &p.r, &p.c, J->before.l, NULL, NULL, J->after.l, NULL) ==
                  KC_OK);
            int st = KC_OK;
            while (!s.settled && s.t < 3.0 && st == KC_OK) {
                st = kc_snap_step(&s, 1e-3, r, NULL);
                if (isnan(t_land) && (dir ? s.l[0] <= J->after.l[0] : s.l[0] >= J->after.l[0]))
                    t_land = s.t, n_land = s.substeps;
                if (isnan(t_1mm) && s.landed && s.amplitude <= 1.0)
                    t_1mm = s.t, n_1mm = s.substeps;
            }
            CHECK(st == KC_OK);
            reps++;
        } while (cpu_now() - c0 < 0.05 && reps < 100);
        double cpu = (cpu_now() - c0) / reps;
        printf("  %s snap at %.2f mm/s, damping %.3g N s/mm: lands at %.3f s, amplitude 1 mm at "
               "%.3f s, settled (%.0e mm) at %.3f s; l_t moved %.3f mm; %ld substeps (%ld to "
               "land, %ld to 1 mm), %d impacts (%.3g N mm lost), %ld Newton corrections, CPU "
               "%.3f ms (%.2f us per substep)\n",
               dir ? "compress" : "stretch", r, KC_SNAP_DAMPING_DEFAULT, t_land, t_1mm,
               kc_snap_default_opts().settle_mm, s.t, s.lt - J->lt, s.substeps, n_land, n_1mm,
               s.n_impacts, s.impact_loss, s.newton_iterations, 1e3 * cpu,
               1e6 * cpu / (double)s.substeps);
        CHECK(isfinite(t_land) && t_land > 0.0);
        CHECK(isfinite(t_1mm) && t_1mm >= t_land);
        CHECK(s.settled && isfinite(s.t) && s.t >= t_1mm);
        CHECK(cpu < 0.05); /* generous: the sanitized build runs it too */
    }
}

/* Bad input: KC_EDOM, never a crash. */
static void test_bad_input(void)
{
    proto_t p;
    proto_init(&p);
    kc_snap s;
    const double *l = p.stretch.before.l;
    double neg[2] = {-1.0, 0.0}, nan2[2] = {NAN, 1.0}, out[2] = {1.0, l[0] + l[1] - 1.0};
    CHECK(kc_snap_start(&s, &p.r, &p.c, l, NULL, neg, NULL, NULL) == KC_EDOM);
    CHECK(kc_snap_start(&s, &p.r, &p.c, nan2, NULL, NULL, NULL, NULL) == KC_EDOM);
    CHECK(kc_snap_start(&s, &p.r, &p.c, out, NULL, NULL, NULL, NULL) == KC_EDOM);
    CHECK(kc_snap_start(&s, &p.r, &p.c, l, nan2, NULL, NULL, NULL) == KC_EDOM);
    kc_robot r1 = p.r;
    r1.n = 1;
    CHECK(kc_snap_start(&s, &r1, &p.c, l, NULL, NULL, NULL, NULL) == KC_EDOM);
    kc_robot r0 = p.r;
    r0.plate_mass[0] = r0.plate_mass[1] = r0.plate_mass[2] = 0.0;
    r0.seg_mass[0] = r0.seg_mass[1] = 0.0;
    CHECK(kc_snap_start(&s, &r0, &p.c, l, NULL, NULL, NULL, NULL) == KC_EDOM);
    kc_snap_opts o = kc_snap_default_opts();
    o.steps_per_period = 0.0;
    CHECK(kc_snap_start(&s, &p.r, &p.c, l, NULL, NULL, NULL, &o) == KC_EDOM);
    CHECK(kc_snap_start(&s, &p.r, &p.c, l, NULL, NULL, NULL, NULL) == KC_OK);
    double Qbad[2] = {INFINITY, 0.0};
    CHECK(kc_snap_step(&s, 0.0, 0.0, NULL) == KC_EDOM);
    CHECK(kc_snap_step(&s, NAN, 0.0, NULL) == KC_EDOM);
    CHECK(kc_snap_step(&s, 1e-3, NAN, NULL) == KC_EDOM);
    CHECK(kc_snap_step(&s, 1e-3, 0.0, Qbad) == KC_EDOM);
    CHECK(kc_snap_step(&s, 1e-3, 0.0, NULL) == KC_OK);
    CHECK(isfinite(s.l[0]) && isfinite(s.v[0]) && isfinite(s.tension));
}

static const check_case cases[] = {
    CHECK_CASE(test_energy),           CHECK_CASE(test_landing),
    CHECK_CASE(test_momentum),         CHECK_CASE(test_convergence),
    CHECK_CASE(test_effective_mass),   CHECK_CASE(test_contact_force),
    CHECK_CASE(test_three_segments),   CHECK_CASE(test_prototype_durations),
    CHECK_CASE(test_bad_input),
};

int main(int argc, char **argv)
{
    return check_main(argc, argv, cases, CHECK_COUNT(cases));
}
