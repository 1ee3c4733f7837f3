/* `crawl compare` (see compare.h). */
#define _POSIX_C_SOURCE 200809L
#include "sim/compare.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model/status.h"

#define MAX_FIELDS 64

/* Split line (modified in place) at commas; fields trimmed of blanks and double quotes. */
static int split(char *line, char *field[MAX_FIELDS])
{
    int n = 0;
    char *p = line;
    for (;;) {
        char *c = strchr(p, ',');
        if (c)
            *c = '\0';
        while (*p && (isspace((unsigned char)*p) || *p == '"'))
            p++;
        char *e = p + strlen(p);
        while (e > p && (isspace((unsigned char)e[-1]) || e[-1] == '"'))
            *--e = '\0';
        if (n < MAX_FIELDS)
            field[n++] = p;
        if (!c)
            return n;
        p = c + 1;
    }
}

static int push(kc_measured *m, int *cap, double t, double h, double tl)
{
    if (m->n == *cap) {
        int c = *cap ? 2 * *cap : 1024;
        double *a = realloc(m->t, (size_t)c * sizeof *a);
        if (a)
            m->t = a;
        double *b = a ? realloc(m->head, (size_t)c * sizeof *b) : NULL;
        if (b)
            m->head = b;
        double *d = b ? realloc(m->tail, (size_t)c * sizeof *d) : NULL;
        if (d)
            m->tail = d;
        if (!d)
            return KC_ENOMEM;
        *cap = c;
    }
    m->t[m->n] = t;
    m->head[m->n] = h;
    m->tail[m->n++] = tl;
    return KC_OK;
}

int kc_measured_read(const char *file, kc_measured *m, char *err, size_t n)
{
    static const char *const names[3] = {"t_s", "head_mm", "tail_mm"};
    memset(m, 0, sizeof *m);
    FILE *f = fopen(file, "r");
    if (!f) {
        snprintf(err, n, "%s: cannot read: %s", file, strerror(errno));
        return KC_ESCENE;
    }
    char *line = NULL;
    size_t cap_line = 0;
    int lineno = 0, col[3] = {-1, -1, -1}, n_header = 0, cap = 0, st = KC_OK;
    while (!st && getline(&line, &cap_line, f) > 0) {
        lineno++;
        line[strcspn(line, "\r\n")] = '\0';
        const char *q = line;
        while (isspace((unsigned char)*q))
            q++;
        if (!*q || *q == '#')
            continue;
        char *field[MAX_FIELDS];
        int nf = split(line, field);
        if (n_header == 0) { /* the header */
            n_header = nf;
            for (int i = 0; i < nf; i++)
                for (int k = 0; k < 3; k++)
                    if (!strcmp(field[i], names[k]))
                        col[k] = i;
            for (int k = 0; k < 2 && !st; k++)
                if (col[k] < 0) {
                    snprintf(err, n, "%s:%d: missing column %s (the header must name t_s and "
                             "head_mm; tail_mm is optional)", file, lineno, names[k]);
                    st = KC_ESCENE;
                }
            continue;
        }
        double v[3] = {0.0, 0.0, NAN};
        for (int k = 0; k < 3 && !st; k++) {
            if (col[k] < 0)
                continue;
            if (col[k] >= nf) {
                snprintf(err, n, "%s:%d: %d fields, but column %s is field %d of the header",
                         file, lineno, nf, names[k], col[k] + 1);
                st = KC_ESCENE;
                break;
            }
            char *end;
            errno = 0;
            v[k] = strtod(field[col[k]], &end);
            if (end == field[col[k]] || *end || !isfinite(v[k])) {
                snprintf(err, n, "%s:%d: column %s: '%s' is not a finite number", file, lineno,
                         names[k], field[col[k]]);
                st = KC_ESCENE;
            }
        }
        if (!st && m->n > 0 && !(v[0] > m->t[m->n - 1])) {
            snprintf(err, n, "%s:%d: t_s = %.10g is not after the previous sample's %.10g (time "
                     "must increase)", file, lineno, v[0], m->t[m->n - 1]);
            st = KC_ESCENE;
        }
        if (!st)
            st = push(m, &cap, v[0], v[1], v[2]);
    }
    free(line);
    fclose(f);
    if (!st && n_header == 0) {
        snprintf(err, n, "%s: empty (expected a header row naming t_s and head_mm)", file);
        st = KC_ESCENE;
    }
    if (!st && m->n < 2) {
        snprintf(err, n, "%s: %d sample%s: at least 2 are needed", file, m->n,
                 m->n == 1 ? "" : "s");
        st = KC_ESCENE;
    }
    if (!st && col[2] < 0) {
        free(m->tail);
        m->tail = NULL;
    }
    if (st == KC_ENOMEM)
        snprintf(err, n, "%s: out of memory", file);
    if (st)
        kc_measured_free(m);
    return st;
}

void kc_measured_free(kc_measured *m)
{
    free(m->t);
    free(m->head);
    free(m->tail);
    memset(m, 0, sizeof *m);
}

/* x(tq) by linear interpolation in the increasing t[0..n), clamped at the ends. */
static double interp(const double *t, const double *x, int n, double tq)
{
    if (tq <= t[0])
        return x[0];
    if (tq >= t[n - 1])
        return x[n - 1];
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (t[mid] <= tq)
            lo = mid;
        else
            hi = mid;
    }
    double u = (tq - t[lo]) / (t[hi] - t[lo]);
    return x[lo] + u * (x[hi] - x[lo]);
}

/* Head advance of the cycle starting at t0 (period T) at phase j / P. */
static void cycle_profile(const double *t, const double *x, int n, double t0, double T,
                          double *out)
{
    double x0 = interp(t, x, n, t0);
    for (int j = 0; j <= KC_COMPARE_PHASES; j++)
        out[j] = interp(t, x, n, t0 + T * j / KC_COMPARE_PHASES) - x0;
}

/* The period of the head motion: the lag (between lo and hi, s) of the largest normalised
 * autocorrelation of the head velocity, resampled uniformly. NAN if the record is too short. */
static double detect_period(const kc_measured *m, double lo, double hi)
{
    double dur = m->t[m->n - 1] - m->t[0], h = lo / 100.0;
    int ns = (int)(dur / h);
    if (!(dur >= 2.0 * lo) || ns < 4)
        return NAN;
    double *v = malloc((size_t)ns * sizeof *v);
    if (!v)
        return NAN;
    for (int i = 0; i < ns; i++)
        v[i] = (interp(m->t, m->head, m->n, m->t[0] + (i + 1) * h) -
                interp(m->t, m->head, m->n, m->t[0] + i * h)) / h;
    double mean = 0.0;
    for (int i = 0; i < ns; i++)
        mean += v[i] / ns;
    double best = -INFINITY, best_lag = NAN;
    for (int L = (int)ceil(lo / h); L <= (int)(hi / h) && L < ns / 2 + 1 && L < ns - 1; L++) {
        double s = 0.0, a = 0.0, b = 0.0;
        for (int i = 0; i + L < ns; i++) {
            s += (v[i] - mean) * (v[i + L] - mean);
            a += (v[i] - mean) * (v[i] - mean);
            b += (v[i + L] - mean) * (v[i + L] - mean);
        }
        double c = a > 0 && b > 0 ? s / sqrt(a * b) : 0.0;
        if (c > best) {
            best = c;
            best_lag = L * h;
        }
    }
    free(v);
    return best_lag;
}

int kc_compare(const kc_scene *sc0, const kc_measured *m, double period, kc_run_cache *cache,
               kc_comparison *c, char *err, size_t n)
{
    memset(c, 0, sizeof *c);
    kc_scene *sc = malloc(sizeof *sc);
    if (!sc) {
        snprintf(err, n, "out of memory");
        return KC_ENOMEM;
    }
    *sc = *sc0;
    double dur = m->t[m->n - 1] - m->t[0];
    double T_est = sc->drive_cycle_time + 2.0 * sc->drive_snap_time; /* two jumps a cycle */
    if (period > 0) {
        c->period = period;
        c->period_source = "--period";
    } else if (!isnan(sc->measured_cycle_time)) {
        c->period = sc->measured_cycle_time;
        c->period_source = "measured.cycle_time";
    } else {
        c->period = detect_period(m, 0.5 * T_est, 2.0 * T_est);
        c->period_source = "detected";
        if (isnan(c->period)) {
            snprintf(err, n, "cannot detect the cycle time: the record (%.6g s) must span two "
                     "cycles of at least %.6g s; give --period or measured.cycle_time",
                     dur, 0.5 * T_est);
            free(sc);
            return KC_ESCENE;
        }
    }
    double T = c->period;
    int nmax = (int)floor(dur / T * (1.0 + 1e-12));
    if (nmax < 1) {
        snprintf(err, n, "the record (%.6g s) is shorter than one cycle (%.6g s, %s)", dur, T,
                 c->period_source);
        free(sc);
        return KC_ESCENE;
    }
    sc->drive_cycles = nmax;
    FILE *trace = tmpfile();
    int st = trace ? kc_run_cached(sc, trace, cache, &c->run, err, n) : KC_ENOMEM;
    if (!st)
        st = kc_trace_read(trace, &c->sim, err, n);
    if (trace)
        fclose(trace);
    if (!st) { /* the mean simulated cycle (the head starts where the first step ends) */
        double start = 0.0, q[KC_COMPARE_PHASES + 1];
        int ns = (int)c->sim.n;
        for (int k = 0; k < c->run.n_cycles; k++) {
            cycle_profile(c->sim.t, c->sim.head, ns, start, c->run.cycle[k].time, q);
            for (int j = 0; j <= KC_COMPARE_PHASES; j++)
                c->sim_profile[j] += q[j] / c->run.n_cycles;
            start += c->run.cycle[k].time;
        }
    }
    free(sc);
    if (st) {
        if (!err[0])
            snprintf(err, n, "the simulation failed: %s", kc_strerror(st));
        return st;
    }
    c->sim_gait = c->run.gait_mean;
    c->sim_speed = c->run.speed;
    c->sim_cycle_time = c->run.cycle_time;
    /* the phase offset that best aligns the measured cycles with the simulated one */
    double best = INFINITY, p[KC_COMPARE_PHASES + 1];
    for (int k = 0; k < 400; k++) { /* 200 offsets over the period, then 200 around the best */
        double off = k < 200 ? T * k / 200.0 : c->offset + T * (k - 300) / 20000.0;
        if (off < 0.0)
            continue;
        double mean[KC_COMPARE_PHASES + 1] = {0};
        int nc = (int)floor((dur - off) / T * (1.0 + 1e-12));
        if (nc < 1)
            continue;
        for (int i = 0; i < nc; i++) {
            cycle_profile(m->t, m->head, m->n, m->t[0] + off + i * T, T, p);
            for (int j = 0; j <= KC_COMPARE_PHASES; j++)
                mean[j] += p[j] / nc;
        }
        double cost = 0.0;
        for (int j = 0; j <= KC_COMPARE_PHASES; j++)
            cost += (mean[j] - c->sim_profile[j]) * (mean[j] - c->sim_profile[j]);
        if (cost < best) {
            best = cost;
            c->offset = off;
            c->n_cycles = nc;
            memcpy(c->profile, mean, sizeof mean);
        }
    }
    c->gait = calloc((size_t)c->n_cycles, sizeof *c->gait);
    if (!c->gait) {
        snprintf(err, n, "out of memory");
        return KC_ENOMEM;
    }
    double ss = 0.0;
    for (int i = 0; i < c->n_cycles; i++) {
        double t0 = m->t[0] + c->offset + i * T;
        cycle_profile(m->t, m->head, m->n, t0, T, p);
        c->gait[i] = p[KC_COMPARE_PHASES];
        c->gait_mean += c->gait[i] / c->n_cycles;
        for (int j = 0; j <= KC_COMPARE_PHASES; j++)
            ss += (p[j] - c->sim_profile[j]) * (p[j] - c->sim_profile[j]);
    }
    c->speed = c->gait_mean / T;
    c->trajectory_rms = sqrt(ss / (c->n_cycles * (KC_COMPARE_PHASES + 1)));
    return KC_OK;
}

void kc_comparison_free(kc_comparison *c)
{
    free(c->gait);
    kc_trace_free(&c->sim);
    kc_run_free(&c->run);
    c->gait = NULL;
}

int kc_comparison_align(const kc_measured *m, const kc_comparison *c, kc_aligned *a)
{
    a->t = malloc((size_t)m->n * sizeof *a->t);
    a->x = malloc((size_t)m->n * sizeof *a->x);
    a->x_sim = malloc((size_t)(c->sim.n > 0 ? c->sim.n : 1) * sizeof *a->x_sim);
    if (!a->t || !a->x || !a->x_sim) {
        kc_aligned_free(a);
        return KC_ENOMEM;
    }
    double t0 = m->t[0] + c->offset, x0 = interp(m->t, m->head, m->n, t0);
    for (int k = 0; k < m->n; k++) {
        a->t[k] = m->t[k] - t0;
        a->x[k] = a->t[k] < 0 ? NAN : m->head[k] - x0;
    }
    for (long k = 0; k < c->sim.n; k++)
        a->x_sim[k] = c->sim.head[k] - c->sim.head[0];
    return KC_OK;
}

void kc_aligned_free(kc_aligned *a)
{
    free(a->t);
    free(a->x);
    free(a->x_sim);
    a->t = a->x = a->x_sim = NULL;
}
