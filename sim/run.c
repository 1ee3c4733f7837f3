/* `crawl run`: drive, hysteretic segment lengths, anchors, and the two engines. */
#define _POSIX_C_SOURCE 200809L
#include "sim/run.h"

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <gsl/gsl_math.h>

#include "model/cycle.h"
#include "model/gait.h"
#include "sim/world.h"

#define DEG (M_PI / 180.0)

typedef struct {
    const kc_scene *sc;
    kc_segment seg[KC_CHAIN_MAX];
    kc_chain chain;
    kc_robot robot;
    double lt_min, lt_max; /* mm */
    double pipe_radius;    /* mm, +inf without a pipe */
} setup;

double kc_wall_time(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* err = "LOCATION: KEY: problem (allowed: ALLOWED)", LOCATION = FILE:LINE of KEY. */
static int fail_key(const kc_scene *sc, char *err, size_t n, const char *key, const char *allowed,
                    const char *fmt, ...)
{
    char loc[600], msg[400];
    va_list ap;
    kc_scene_key_line(sc, key, loc, sizeof loc);
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (allowed)
        snprintf(err, n, "%s: %s: %s (allowed: %s)", loc, key, msg, allowed);
    else
        snprintf(err, n, "%s: %s: %s", loc, key, msg);
    return KC_ESCENE;
}

int kc_scene_anchors(const kc_scene *sc, const kc_segment *seg, const double cut[2],
                     kc_anchor_params anc[KC_CHAIN_MAX], int has[KC_CHAIN_MAX],
                     double bend[KC_CHAIN_MAX], double cutoff[KC_CHAIN_MAX], char *err, size_t n)
{
    double R = isnan(sc->pipe_radius) ? INFINITY : sc->pipe_radius;
    for (int i = 0; i < KC_CHAIN_MAX; i++) {
        memset(&anc[i], 0, sizeof anc[i]);
        has[i] = 0;
        bend[i] = cutoff[i] = NAN;
    }
    for (int g = 0; g < sc->n_anchors; g++) {
        const kc_scene_anchor *a = &sc->anchors[g];
        int i = a->segment;
        kc_anchor_params *p = &anc[i];
        char key[64], allowed[64];
        if (a->count > seg[i].p.N) {
            snprintf(key, sizeof key, "anchors.%d.count", g);
            snprintf(allowed, sizeof allowed, "1..%d, one anchor per facet at most", seg[i].p.N);
            return fail_key(sc, err, n, key, allowed, "%d is more than the segment's %d facets",
                            a->count, seg[i].p.N);
        }
        *p = (kc_anchor_params){a->count, strcmp(a->edge, "top") == 0, a->sheet_length,
                                a->foam_length,  a->foam_width, a->foam_thickness, 0.0};
        has[i] = 1;
        if (!isnan(a->bend)) {
            p->bend = bend[i] = a->bend * DEG;
            continue;
        }
        double c = isnan(a->cutoff) ? (i < 2 && cut ? cut[i] : NAN) : a->cutoff;
        if (isnan(c)) {
            snprintf(key, sizeof key, "anchors.%d.cutoff", g);
            return fail_key(sc, err, n, key, "a segment length in mm",
                            "needed to design the bend angle: the scene has no valid "
                            "two-segment cycle to take it from");
        }
        if (!isfinite(R)) {
            snprintf(key, sizeof key, "anchors.%d.bend", g);
            return fail_key(sc, err, n, key, "[-90, 90] deg",
                            "needed: without pipe.radius the bend cannot be designed");
        }
        if (kc_anchor_design(&seg[i], p, c, R, &p->bend) != KC_OK) {
            snprintf(key, sizeof key, "anchors.%d", g);
            return fail_key(sc, err, n, key, NULL,
                            "no bend angle in [-90, 90] deg makes the foam just touch a %.6g "
                            "mm pipe at the cut-off %.6g mm (sheet or foam too short or too "
                            "long)",
                            R, c);
        }
        bend[i] = p->bend;
        cutoff[i] = c;
    }
    return KC_OK;
}

/* Segments, chain, cycle (two segments), anchor design and the drive range. */
static int make_setup(const kc_scene *sc, setup *s, kc_run_result *r, char *err, size_t n)
{
    memset(s, 0, sizeof *s);
    s->sc = sc;
    const char *bad;
    for (int i = 0; i < sc->n_segments; i++)
        if (kc_segment_init(&s->seg[i], &sc->segments[i], 1, &bad) != KC_OK)
            return fail_key(sc, err, n, "segments", NULL, "segment %d is invalid (%s)", i, bad);
    int st = kc_chain_init(&s->chain, s->seg, sc->n_segments);
    if (st)
        return fail_key(sc, err, n, "segments", NULL, "%s", kc_strerror(st));
    s->pipe_radius = isnan(sc->pipe_radius) ? INFINITY : sc->pipe_radius;
    for (int i = 0; i < sc->n_segments; i++) /* the pipe must hold the retracted robot */
        if (!(s->pipe_radius > s->seg[i].R)) {
            char allowed[96];
            snprintf(allowed, sizeof allowed, "> %.6g mm, the end-polygon radius of segment %d",
                     s->seg[i].R, i);
            return fail_key(sc, err, n, "pipe.radius", allowed,
                            "%.15g is narrower than the retracted robot", s->pipe_radius);
        }
    double t0 = kc_wall_time(), cut[2] = {NAN, NAN}, lt_lo = NAN, lt_hi = NAN;
    if (sc->n_segments == 2) {
        kc_path a, b;
        kc_cycle cy;
        st = kc_cycle_trace(&s->chain, 0.0, sc->path_min_jump, &a, &b, &cy);
        kc_path_free(&a);
        kc_path_free(&b);
        if (!st && cy.cls == KC_CYCLE_VALID) {
            cut[cy.seg_I] = cy.cutoff[0];
            cut[cy.seg_II] = cy.cutoff[1];
            lt_lo = cy.lt_min;
            lt_hi = cy.lt_max;
        }
    }
    r->t_path = kc_wall_time() - t0;
    t0 = kc_wall_time();
    st = kc_scene_anchors(sc, s->seg, cut, s->robot.anc, r->has_anchors, r->bend, r->cutoff,
                          err, n);
    if (st)
        return st;
    r->t_design = kc_wall_time() - t0;
    s->robot.n = sc->n_segments;
    s->robot.seg = s->seg;
    s->robot.tail_fraction = sc->robot_tail_fraction;
    s->lt_min = isnan(sc->drive_lt_min) ? lt_lo - sc->drive_margin : sc->drive_lt_min;
    s->lt_max = isnan(sc->drive_lt_max) ? lt_hi + sc->drive_margin : sc->drive_lt_max;
    char allowed[128];
    snprintf(allowed, sizeof allowed, "[%.6g, %.6g] mm, the solver's path", s->chain.lt_contracted,
             s->chain.lt_extended);
    if (isnan(s->lt_min) || isnan(s->lt_max))
        return fail_key(sc, err, n, "drive.lt_min", allowed,
                        "needed: the scene has no valid two-segment cycle to take it from");
    if (!(s->lt_min >= s->chain.lt_contracted))
        return fail_key(sc, err, n, "drive.lt_min", allowed, "%.6g is outside", s->lt_min);
    if (!(s->lt_max <= s->chain.lt_extended))
        return fail_key(sc, err, n, "drive.lt_max", allowed, "%.6g is outside", s->lt_max);
    if (!(s->lt_min < s->lt_max))
        return fail_key(sc, err, n, "drive.lt_min", "below drive.lt_max", "%.6g is not",
                        s->lt_min);
    r->lt_min = s->lt_min;
    r->lt_max = s->lt_max;
    return KC_OK;
}

/* Triangle drive: l_t at drive time tau (s) and the direction (+1 stretch, -1 compress). */
static double drive_lt(const setup *s, double tau, int *dir)
{
    double T = s->sc->drive_cycle_time, u = fmod(tau, T) / T, d = s->lt_max - s->lt_min;
    if (u < 0.5) {
        *dir = 1;
        return s->lt_min + d * 2.0 * u;
    }
    *dir = -1;
    return s->lt_max - d * (2.0 * u - 1.0);
}

/* The drive time in the half period containing tau at which l_t = lt. */
static double drive_time_at(const setup *s, double tau, int dir, double lt)
{
    double T = s->sc->drive_cycle_time, d = s->lt_max - s->lt_min;
    double base = floor(tau / T) * T;
    double u = dir > 0 ? (lt - s->lt_min) / (2.0 * d) : 0.5 + (s->lt_max - lt) / (2.0 * d);
    return base + u * T;
}

typedef struct {
    kc_world *w;
    double x, theta; /* mm, rad: rigid pose of the robot frame */
} engine;

static int engine_start(const setup *s, int ode, int n_tips, engine *e)
{
    e->w = NULL;
    e->x = e->theta = 0.0;
    if (!ode)
        return KC_OK;
    const kc_scene *sc = s->sc;
    double m = sc->robot_mass, f = sc->robot_tail_fraction;
    double Rt = s->seg[0].R, Rh = s->seg[sc->n_segments - 1].R;
    kc_world_def d = {sc->pipe_radius, sc->pipe_mu,
                      {-sc->gravity * sin(sc->pipe_incline * DEG),
                       -sc->gravity * cos(sc->pipe_incline * DEG), 0.0},
                      m, 0.5 * m * (f * Rt * Rt + (1.0 - f) * Rh * Rh), sc->foam_stiffness,
                      sc->foam_damping, sc->drive_dt, strcmp(sc->dynamics, "quasi_static") == 0,
                      n_tips};
    int st;
    e->w = kc_world_create(&d, &st);
    return e->w ? KC_OK : st;
}

/* Per-segment contact summary of one step. */
typedef struct {
    int contact[KC_CHAIN_MAX];
    double normal[KC_CHAIN_MAX], friction[KC_CHAIN_MAX]; /* N, summed over the tips */
    double slip[KC_CHAIN_MAX], slip_circ[KC_CHAIN_MAX];  /* mm/s, mean over touching tips */
    int holder;                                           /* segment holding, -1 */
} contacts;

static int engine_step(const setup *s, engine *e, const double *lprev, const double *lcur,
                       const kc_shape *prev, const kc_shape *cur, double dt, contacts *c)
{
    memset(c, 0, sizeof *c);
    int touching[KC_CHAIN_MAX] = {0};
    if (!e->w) { /* the ideal gait */
        double x0 = e->x, th0 = e->theta;
        kc_ideal_advance(&s->robot, lprev, lcur, prev, cur, s->pipe_radius, &e->x, &e->theta,
                         &c->holder);
        for (int t = 0; t < cur->n_tips; t++) {
            int g = cur->group[t];
            double depth = cur->radius[t] - s->pipe_radius;
            if (depth <= 0.0)
                continue;
            c->contact[g] = 1;
            touching[g]++;
            c->normal[g] += s->sc->foam_stiffness * depth;
            double vx = ((e->x + cur->x[t]) - (x0 + prev->x[t])) / dt;
            double da = remainder((e->theta + cur->angle[t]) - (th0 + prev->angle[t]), 2.0 * M_PI);
            double va = s->pipe_radius * da / dt;
            c->slip[g] += fabs(vx);
            c->slip_circ[g] += fabs(va);
        }
    } else {
        for (int t = 0; t < cur->n_tips; t++) {
            double p[3] = {cur->x[t], cur->radius[t] * cos(cur->angle[t]),
                           cur->radius[t] * sin(cur->angle[t])};
            double q[3] = {prev->x[t], prev->radius[t] * cos(prev->angle[t]),
                           prev->radius[t] * sin(prev->angle[t])};
            /* the tip at the start of the step and its velocity over the step */
            double v[3] = {(p[0] - q[0]) / dt, (p[1] - q[1]) / dt, (p[2] - q[2]) / dt};
            kc_world_set_tip(e->w, t, q, v);
        }
        int st = kc_world_step(e->w);
        if (st)
            return st;
        kc_world_pose(e->w, &e->x, &e->theta);
        double hold_tol = 1e-3 * 2.0 * (s->lt_max - s->lt_min) / s->sc->drive_cycle_time;
        double best = 0.0;
        c->holder = -1;
        for (int t = 0; t < cur->n_tips; t++) {
            kc_tip_state ts;
            kc_world_tip_state(e->w, t, &ts);
            int g = cur->group[t];
            if (!ts.contact)
                continue;
            c->contact[g] = 1;
            touching[g]++;
            c->normal[g] += ts.normal;
            c->friction[g] += ts.friction_axial;
            c->slip[g] += fabs(ts.slip_axial);
            c->slip_circ[g] += fabs(ts.slip_circ);
        }
        for (int g = 0; g < KC_CHAIN_MAX; g++)
            if (touching[g] && c->slip[g] / touching[g] <= hold_tol && c->normal[g] > best) {
                best = c->normal[g];
                c->holder = g;
            }
    }
    for (int g = 0; g < KC_CHAIN_MAX; g++)
        if (touching[g]) {
            c->slip[g] /= touching[g];
            c->slip_circ[g] /= touching[g];
        }
    return KC_OK;
}

static void trace_header(FILE *f, const setup *s)
{
    int n = s->sc->n_segments;
    fprintf(f, "t_s,phase,lt_mm");
    for (int i = 0; i < n; i++)
        fprintf(f, ",l%d_mm", i);
    for (int i = 0; i < n; i++)
        fprintf(f, ",ra%d_mm", i);
    fprintf(f, ",tail_mm,head_mm,theta_rad");
    for (int i = 0; i < n; i++)
        fprintf(f, ",contact%d,normal%d_N,friction%d_N,slip%d_mm_s,slip_circ%d_mm_s", i, i, i, i, i);
    fprintf(f, "\n");
}

static void trace_row(FILE *f, const setup *s, double t, int phase, double lt, const double *l,
                      const kc_shape *sh, const engine *e, const contacts *c)
{
    static const char *const names[4] = {"I", "II", "III", "IV"};
    int n = s->sc->n_segments;
    double ra[KC_CHAIN_MAX] = {0};
    for (int k = 0; k < sh->n_tips; k++)
        ra[sh->group[k]] = fmax(ra[sh->group[k]], sh->radius[k]);
    fprintf(f, "%.6f,%s,%.9g", t, names[phase], lt);
    for (int i = 0; i < n; i++)
        fprintf(f, ",%.9g", l[i]);
    for (int i = 0; i < n; i++)
        fprintf(f, ",%.9g", ra[i]);
    fprintf(f, ",%.9g,%.9g,%.9g", e->x + sh->x_tail, e->x + sh->x_head, e->theta);
    for (int i = 0; i < n; i++)
        fprintf(f, ",%d,%.9g,%.9g,%.9g,%.9g", c->contact[i], c->normal[i], c->friction[i],
                c->slip[i], c->slip_circ[i]);
    fprintf(f, "\n");
}

/* One engine's pose and per-cycle bookkeeping. */
typedef struct {
    engine e;
    kc_cycle_stats *cyc;
    double head0, tail0; /* mm, world positions at the start of the cycle */
    int hold[4][KC_CHAIN_MAX + 1];
    double wall;         /* s, wall time in engine_step */
} lane;

static void lane_step_stats(lane *ln, int c, int phase, int n, double head_before,
                            const kc_shape *cur, const contacts *ct, double dt)
{
    kc_cycle_stats *cs = &ln->cyc[c];
    double head = ln->e.x + cur->x_head;
    if (phase == 3 && head < head_before)
        cs->backward += head_before - head;
    for (int g = 0; g < n; g++) {
        cs->slip_axial[g] += ct->slip[g] * dt;
        cs->slip_circ[g] += ct->slip_circ[g] * dt;
    }
    ln->hold[phase][ct->holder + 1]++;
}

static void lane_end_cycle(lane *ln, int c, int n, const kc_shape *cur, double time)
{
    kc_cycle_stats *cs = &ln->cyc[c];
    double head = ln->e.x + cur->x_head, tail = ln->e.x + cur->x_tail;
    cs->time = time;
    cs->gait = head - ln->head0;
    cs->tail = tail - ln->tail0;
    for (int p = 0; p < 4; p++) {
        int best = 0;
        for (int g = 1; g <= n; g++)
            if (ln->hold[p][g] > ln->hold[p][best])
                best = g;
        cs->holder[p] = best - 1;
    }
    memset(ln->hold, 0, sizeof ln->hold);
    ln->head0 = head;
    ln->tail0 = tail;
}

/* Both engines through all cycles on one kinematic sequence: the analytic engine into
 * ideal[], the ODE engine (when ode) into cyc[]; the trace follows the engine that counts. */
static int simulate(const setup *s, int ode, FILE *trace, kc_cycle_stats *ideal,
                    kc_cycle_stats *cyc, kc_run_result *r)
{
    const kc_scene *sc = s->sc;
    int n = sc->n_segments, dir = 1, st;
    double dt = sc->drive_dt, T = sc->drive_cycle_time, t_kin = 0.0, w0 = kc_wall_time();
    kc_tracker tr;
    kc_path ev;
    memset(&ev, 0, sizeof ev);
    kc_tracker_start(&tr, &s->chain, KC_STRETCH);
    st = kc_tracker_move(&tr, s->lt_min, NULL);
    if (st)
        return st;
    kc_sample smp;
    kc_tracker_sample(&tr, &smp);
    double l[KC_CHAIN_MAX], lprev[KC_CHAIN_MAX], sb[KC_CHAIN_MAX], sa[KC_CHAIN_MAX], lt = smp.lt;
    memcpy(l, smp.l, sizeof l);
    memcpy(lprev, smp.l, sizeof lprev);
    kc_shape prev, cur;
    kc_robot_shape(&s->robot, l, &prev);
    lane lanes[2];
    int n_lanes = ode ? 2 : 1;
    memset(lanes, 0, sizeof lanes);
    lanes[0].cyc = ideal;
    lanes[1].cyc = cyc;
    for (int k = 0; k < n_lanes && !st; k++) {
        st = engine_start(s, k == 1, prev.n_tips, &lanes[k].e);
        lanes[k].head0 = prev.x_head;
        lanes[k].tail0 = prev.x_tail;
    }
    lane *shown = &lanes[n_lanes - 1];
    if (!st && trace)
        trace_header(trace, s);
    double tau = 0.0, t = 0.0, t_start = 0.0;
    int snap_n = (int)ceil(sc->drive_snap_time / dt - 1e-9), snap_left = 0, snap_k = 0, c = 0;
    while (!st && c < sc->drive_cycles) {
        double k0 = kc_wall_time();
        int phase;
        if (snap_left > 0) {
            snap_k++;
            snap_left--;
            phase = dir > 0 ? 1 : 3;
        } else {
            int d;
            /* the last step of a cycle ends exactly on the cycle boundary */
            double step = fmin(dt, (c + 1) * T - tau);
            if (!(step > 1e-9 * T))
                step = dt;
            double target = drive_lt(s, tau + step, &d);
            st = kc_tracker_move(&tr, target, &ev);
            if (st)
                break;
            dir = d;
            if (ev.n_jumps > 0) { /* hold l_t at the jump; the lengths snap over snap_time */
                const kc_jump *J = &ev.jumps[0];
                st = kc_tracker_move(&tr, J->lt, NULL); /* back along the landed branch */
                if (st)
                    break;
                memcpy(sb, J->before.l, sizeof sb);
                memcpy(sa, J->after.l, sizeof sa);
                tau = drive_time_at(s, tau + 0.5 * step, dir, J->lt);
                lt = J->lt;
                snap_k = 1;
                snap_left = snap_n - 1;
                phase = dir > 0 ? 1 : 3;
            } else {
                tau += step;
                phase = dir > 0 ? 0 : 2;
            }
        }
        if (phase == 1 || phase == 3) {
            double f = (double)snap_k / snap_n;
            for (int i = 0; i < n; i++)
                l[i] = sb[i] + f * (sa[i] - sb[i]);
        } else {
            kc_tracker_sample(&tr, &smp);
            memcpy(l, smp.l, sizeof l);
            lt = smp.lt;
        }
        t += dt;
        kc_robot_shape(&s->robot, l, &cur);
        t_kin += kc_wall_time() - k0;
        for (int k = 0; k < n_lanes && !st; k++) {
            lane *ln = &lanes[k];
            double e0 = kc_wall_time(), head_before = ln->e.x + prev.x_head;
            contacts ct;
            st = engine_step(s, &ln->e, lprev, l, &prev, &cur, dt, &ct);
            ln->wall += kc_wall_time() - e0;
            if (st)
                break;
            lane_step_stats(ln, c, phase, n, head_before, &cur, &ct, dt);
            if (trace && ln == shown)
                trace_row(trace, s, t, phase, lt, l, &cur, &ln->e, &ct);
        }
        memcpy(lprev, l, sizeof lprev);
        r->steps++;
        prev = cur;
        if (!st && snap_left == 0 && tau >= (c + 1) * T - 1e-9 * T) { /* the cycle ends */
            for (int k = 0; k < n_lanes; k++)
                lane_end_cycle(&lanes[k], c, n, &cur, t - t_start);
            t_start = t;
            c++;
        }
    }
    kc_path_free(&ev);
    for (int k = 0; k < n_lanes; k++)
        kc_world_destroy(lanes[k].e.w);
    r->t_kinematics = t_kin;
    r->t_ideal = lanes[0].wall;
    r->t_ode = ode ? lanes[1].wall : 0.0;
    r->t_simulate = kc_wall_time() - w0;
    return st;
}

static double mean_gait(const kc_cycle_stats *c, int n)
{
    double s = 0.0;
    for (int k = 0; k < n; k++)
        s += c[k].gait;
    return s / n;
}

int kc_run(const kc_scene *sc, FILE *trace, kc_run_result *r, char *err, size_t errlen)
{
    memset(r, 0, sizeof *r);
    setup s;
    int st = make_setup(sc, &s, r, err, errlen);
    if (st)
        return st;
    int nc = sc->drive_cycles;
    r->n_cycles = nc;
    r->cycle = calloc((size_t)nc, sizeof *r->cycle);
    kc_cycle_stats *ideal = calloc((size_t)nc, sizeof *ideal);
    if (!r->cycle || !ideal) {
        free(ideal);
        snprintf(err, errlen, "out of memory");
        return KC_ENOMEM;
    }
    /* the ode engine needs a pipe; without one nothing can touch and ODE is not started */
    r->ode = strcmp(sc->engine, "ode") == 0 && isfinite(s.pipe_radius);
    st = simulate(&s, r->ode, trace, ideal, r->cycle, r);
    if (!st && !r->ode)
        memcpy(r->cycle, ideal, (size_t)nc * sizeof *ideal);
    if (st) {
        free(ideal);
        snprintf(err, errlen, "%s: the crawl simulation failed: %s", sc->file, kc_strerror(st));
        return st;
    }
    r->gait_ideal = mean_gait(ideal, nc);
    free(ideal);
    r->gait_mean = mean_gait(r->cycle, nc);
    double var = 0.0, tsum = 0.0, gsum = 0.0;
    for (int k = 0; k < nc; k++) {
        var += (r->cycle[k].gait - r->gait_mean) * (r->cycle[k].gait - r->gait_mean);
        tsum += r->cycle[k].time;
        gsum += r->cycle[k].gait;
        for (int g = 0; g < sc->n_segments; g++) {
            r->slip_axial[g] += r->cycle[k].slip_axial[g] / nc;
            r->slip_circ[g] += r->cycle[k].slip_circ[g] / nc;
        }
    }
    r->gait_sd = nc > 1 ? sqrt(var / (nc - 1)) : 0.0;
    r->cycle_time = tsum / nc;
    r->speed = gsum / tsum;
    return KC_OK;
}

void kc_run_free(kc_run_result *r)
{
    free(r->cycle);
    r->cycle = NULL;
}
