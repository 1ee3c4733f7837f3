/* `crawl sweep` (see sweep.h). */
#include "sim/study/sweep.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model/status.h"
#include "sim/io/report.h"
#include "sim/engine/engine.h"
#include "sim/io/runs.h"
#include "sim/engine/schema.h"

int kc_grid_parse(const char *spec, kc_grid *g, char *err, size_t n)
{
    memset(g, 0, sizeof *g);
    const char *eq = strchr(spec, '=');
    char pat[160], rest[256], *end;
    if (!eq || (size_t)(eq - spec) >= sizeof g->key || strlen(eq + 1) >= sizeof rest) {
        snprintf(err, n, "--grid %s: expected KEY=START:STOP:COUNT", spec);
        return KC_ESCENE;
    }
    memcpy(g->key, spec, (size_t)(eq - spec));
    const kc_schema_entry *e = NULL;
    if (kc_schema_pattern(g->key, pat, sizeof pat) == 0)
        e = kc_schema_find(pat);
    if (!e || (e->type != KC_TYPE_FLOAT && e->type != KC_TYPE_INT)) {
        snprintf(err, n, "--grid %s: %s is not a numeric scene key (see crawl schema)", spec,
                 g->key);
        return KC_ESCENE;
    }
    g->is_int = e->type == KC_TYPE_INT;
    strcpy(rest, eq + 1);
    double v[3];
    char *p = rest;
    for (int k = 0; k < 3; k++) {
        char *colon = strchr(p, ':');
        if ((k < 2) != (colon != NULL)) {
            snprintf(err, n, "--grid %s: expected KEY=START:STOP:COUNT", spec);
            return KC_ESCENE;
        }
        if (colon)
            *colon = '\0';
        v[k] = strtod(p, &end);
        if (end == p || *end || !isfinite(v[k])) {
            snprintf(err, n, "--grid %s: '%s' is not a finite number", spec, p);
            return KC_ESCENE;
        }
        p = colon ? colon + 1 : p;
    }
    if (!isfinite(v[1] - v[0])) { /* every grid value start + k (stop - start) / (count - 1) */
        snprintf(err, n, "--grid %s: STOP - START overflows (allowed: a finite span)", spec);
        return KC_ESCENE;
    }
    if (!(v[2] >= 1 && v[2] <= KC_SWEEP_MAX_POINTS && v[2] == floor(v[2]))) {
        snprintf(err, n, "--grid %s: COUNT %g is not an integer in [1, %d]", spec, v[2],
                 KC_SWEEP_MAX_POINTS);
        return KC_ESCENE;
    }
    g->start = v[0];
    g->stop = v[1];
    g->count = (int)v[2];
    for (int k = 0; g->is_int && k < g->count; k++) {
        double x = g->count == 1 ? g->start : g->start + (g->stop - g->start) * k / (g->count - 1);
        if (fabs(x - round(x)) > 1e-9 * fmax(1.0, fabs(x))) {
            snprintf(err, n, "--grid %s: %s is an integer key, but point %d is %.10g", spec,
                     g->key, k, x);
            return KC_ESCENE;
        }
    }
    if (g->is_int) { /* the integers meant (3e-39 is 0), so that every point lies within */
        g->start = round(g->start);
        g->stop = round(g->stop);
    }
    return KC_OK;
}

void kc_grid_text(const kc_grid *g, int k, char *buf, size_t n)
{
    double x = g->count == 1 || k == 0 ? g->start
               : k == g->count - 1     ? g->stop
                                       : g->start + (g->stop - g->start) * ((double)k / (g->count - 1));
    if (g->is_int) {
        snprintf(buf, n, "%.0f", round(x));
        return;
    }
    /* the decimal with the fewest digits (counted from the grid's scale, so that the middle
     * of -0.1:0.2:4 is 0) within 4 ulps of that scale, and then exactly that decimal: the
     * text is the value (0.55:0.8:6 gives 0.6, not 0.6000000000000001). Never more than a
     * thousandth of the step away: a grid finer than that keeps its computed values. */
    double scale = fmax(fabs(g->start), fabs(g->stop)), step = fabs(g->stop - g->start);
    double tol = fmin(4 * DBL_EPSILON * scale, 1e-3 * step / (g->count > 1 ? g->count - 1 : 1));
    int e = scale > 0 ? (int)floor(log10(scale)) : 0;
    double y = x;
    /* START and STOP are the values the user wrote (1e-39:60:2 keeps 1e-39, not 0); an
     * interior value moves by at most a thousandth of the step, so it stays inside */
    int end = g->count == 1 || k == 0 || k == g->count - 1;
    for (int p = 1; p <= 17 && !end; p++) {
        char t[512];
        int dec = p - 1 - e;
        if (dec > 60)
            break; /* tiny values: the computed value */
        snprintf(t, sizeof t, "%.*f", dec > 0 ? dec : 0, x);
        double c = strtod(t, NULL);
        if (fabs(c - x) <= tol) {
            y = c;
            break;
        }
    }
    kc_num_shortest(buf, n, y);
}

double kc_grid_value(const kc_grid *g, int k)
{
    char buf[64];
    kc_grid_text(g, k, buf, sizeof buf);
    return strtod(buf, NULL);
}

long kc_sweep_points(const kc_grid *g, int n_grids)
{
    long n = 1;
    for (int k = 0; k < n_grids; k++)
        n *= g[k].count;
    return n;
}

/* The override list of point index: the base sets, the engine, then one KEY=VALUE per grid
 * (the value's text is the point's value: kc_grid_text). values[]: the grid values, or NULL. */
static int point_sets(const char *const *sets, int n_sets, const kc_grid *g, int n_grids,
                      const char *engine, long index, kc_sets *all, double *values, char *err,
                      size_t n)
{
    kc_sets_init(all);
    if (kc_sets_add_all(all, sets, n_sets, err, n) ||
        kc_sets_addf(all, err, n, "engine=%s", engine))
        return KC_ESCENE;
    char text[KC_SWEEP_MAX_GRIDS][64];
    long rest = index;
    for (int k = n_grids - 1; k >= 0; k--) { /* the first grid varies slowest */
        int i = (int)(rest % g[k].count);
        rest /= g[k].count;
        kc_grid_text(&g[k], i, text[k], sizeof text[k]);
        if (values)
            values[k] = strtod(text[k], NULL);
    }
    for (int k = 0; k < n_grids; k++)
        if (kc_sets_addf(all, err, n, "%s=%s", g[k].key, text[k]))
            return KC_ESCENE;
    return KC_OK;
}

/* One point: load, run, fill the row. */
static void run_point(const char *scene, const char *text, const char *const *sets, int n_sets,
                      const kc_grid *g, int n_grids, const char *engine, long index,
                      kc_engine *cache, kc_sweep_row *row)
{
    memset(row, 0, sizeof *row);
    row->gait_ideal = row->gait = NAN;
    for (int s = 0; s < KC_MAX_SEGMENTS; s++)
        row->slip[s] = NAN;
    kc_sets all;
    row->status = point_sets(sets, n_sets, g, n_grids, engine, index, &all, row->value,
                             row->error, sizeof row->error);
    if (row->status)
        return;
    kc_scene *sc = malloc(sizeof *sc);
    if (!sc) {
        row->status = KC_ENOMEM;
        snprintf(row->error, sizeof row->error, "out of memory");
        return;
    }
    kc_error e;
    row->status = kc_scene_load_src(sc, scene, text, all.v, all.n, &e);
    if (row->status) { /* the message as kc_scene_load writes it into the row (truncated) */
        memcpy(row->error, e.text, sizeof row->error - 1);
        row->error[sizeof row->error - 1] = '\0';
    }
    if (!row->status) {
        kc_run_result r;
        row->status = kc_scene_run(sc, cache, NULL, NULL, &r, row->error, sizeof row->error);
        if (r.path_status >= 0) {
            row->has_cycle = 1;
            row->cls = r.cy.cls;
            row->n_jumps[0] = r.n_jumps[0];
            row->n_jumps[1] = r.n_jumps[1];
            row->stroke = r.cy.stroke;
            row->cutoff[0] = r.cy.cutoff[0];
            row->cutoff[1] = r.cy.cutoff[1];
        }
        if (!row->status) {
            row->gait_ideal = r.gait_ideal;
            if (r.ode) {
                row->gait = r.gait_mean;
                for (int s = 0; s < sc->def.n_segments; s++)
                    row->slip[s] = r.slip_axial[s];
            }
        }
        kc_run_free(&r);
    }
    if (!row->status)
        row->error[0] = '\0';
    free(sc);
}

int kc_sweep_run(const char *scene, const char *const *sets, int n_sets, const kc_grid *g,
                 int n_grids, const char *engine, kc_sweep_row *rows, FILE *progress, char *err,
                 size_t n)
{
    return kc_sweep_run_part(scene, sets, n_sets, g, n_grids, engine, 0, 1, rows, progress, err,
                             n);
}

static int sweep_part(const char *scene, const char *text, const char *const *sets, int n_sets,
                      const kc_grid *g, int n_grids, const char *engine, long first, long stride,
                      kc_sweep_row *rows, FILE *progress, char *err, size_t n)
{
    kc_scene *sc = malloc(sizeof *sc);
    kc_sets *all = malloc(sizeof *all);
    int st = sc && all ? KC_OK : KC_ENOMEM;
    if (st)
        snprintf(err, n, "out of memory");
    /* the point lists hold the same entries for every point: one that does not fit fails here,
     * before any point runs */
    if (!st)
        st = point_sets(sets, n_sets, g, n_grids, engine, 0, all, NULL, err, n);
    kc_error e;
    if (!st && (st = kc_scene_load_src(sc, scene, text, sets, n_sets, &e)))
        snprintf(err, n, "%s", e.text);
    free(sc);
    free(all);
    if (st)
        return st;
    long total = kc_sweep_points(g, n_grids), done = 0;
    long np = first < total && stride >= 1 ? (total - first + stride - 1) / stride : 0;
    /* both engines on every thread: each point's ODE world has its own threading object and
     * thread data (sim/engine/world.c), and the CSV does not depend on the thread count
     * (tests/test_sweep.sh) */
#pragma omp parallel
    {
        /* per thread: what a point leaves for the next one of the same design */
        kc_engine *cache = kc_engine_create();
#pragma omp for schedule(dynamic, 4)
        for (long k = 0; k < np; k++) {
            run_point(scene, text, sets, n_sets, g, n_grids, engine, first + k * stride, cache,
                      &rows[k]);
            if (progress) {
#pragma omp critical(kc_sweep_progress)
                {
                    done++;
                    if (done == np || done % (np / 100 + 1) == 0)
                        fprintf(progress, "\rsweep: %ld / %ld points", done, np);
                    if (done == np)
                        fprintf(progress, "\n");
                }
            }
        }
        kc_engine_destroy(cache);
    }
    return KC_OK;
}

int kc_sweep_run_part(const char *scene, const char *const *sets, int n_sets, const kc_grid *g,
                      int n_grids, const char *engine, long first, long stride,
                      kc_sweep_row *rows, FILE *progress, char *err, size_t n)
{
    return sweep_part(scene, NULL, sets, n_sets, g, n_grids, engine, first, stride, rows,
                      progress, err, n);
}

int kc_sweep_run_src(const char *name, const char *text, const char *const *sets, int n_sets,
                     const kc_grid *g, int n_grids, const char *engine, kc_sweep_row *rows,
                     char *err, size_t n)
{
    return sweep_part(name, text, sets, n_sets, g, n_grids, engine, 0, 1, rows, NULL, err, n);
}

/* The numeric columns after the grid keys (kc_sweep_column) */
static const char *const value_names[] = {"status", "n_stretch", "n_compress", "class",
                                          "stroke_mm", "cutoff_I_mm", "cutoff_II_mm",
                                          "gait_ideal_mm", "gait_mm"};
#define N_VALUE_NAMES ((int)(sizeof value_names / sizeof *value_names))

int kc_sweep_column(const kc_grid *g, int n_grids, int n_segments, int col, char *buf, size_t len)
{
    if (col < 0 || col >= KC_SWEEP_COLUMNS(n_grids, n_segments))
        return 0;
    if (col < n_grids)
        snprintf(buf, len, "%s", g[col].key);
    else if (col < n_grids + N_VALUE_NAMES)
        snprintf(buf, len, "%s", value_names[col - n_grids]);
    else
        snprintf(buf, len, "slip%d_mm", col - n_grids - N_VALUE_NAMES);
    return 1;
}

void kc_sweep_values(const kc_sweep_row *w, int n_grids, int n_segments, double *row)
{
    int k = 0, valid = w->has_cycle && w->cls == KC_CYCLE_VALID;
    for (int i = 0; i < n_grids; i++)
        row[k++] = w->value[i];
    row[k++] = w->status;
    row[k++] = w->has_cycle ? (double)w->n_jumps[0] : NAN;
    row[k++] = w->has_cycle ? (double)w->n_jumps[1] : NAN;
    row[k++] = w->has_cycle ? (double)w->cls : NAN;
    row[k++] = valid ? w->stroke : NAN;
    row[k++] = valid ? w->cutoff[0] : NAN;
    row[k++] = valid ? w->cutoff[1] : NAN;
    row[k++] = w->gait_ideal;
    row[k++] = w->gait;
    for (int s = 0; s < n_segments; s++)
        row[k++] = w->slip[s];
}

static void csv_num(FILE *f, double x)
{
    if (isfinite(x))
        fprintf(f, ",%.10g", x);
    else
        fprintf(f, ",");
}

void kc_sweep_csv(FILE *f, const kc_grid *g, int n_grids, const kc_sweep_row *rows, long n_rows,
                  int n_segments)
{
    int nc = KC_SWEEP_COLUMNS(n_grids, n_segments), status = n_grids;
    char name[160];
    for (int c = 0; c < nc; c++) {
        kc_sweep_column(g, n_grids, n_segments, c, name, sizeof name);
        fprintf(f, "%s%s%s", c ? "," : "", name, c == status ? ",error" : "");
    }
    fprintf(f, "\n");
    double v[KC_SWEEP_COLUMNS(KC_SWEEP_MAX_GRIDS, KC_MAX_SEGMENTS)];
    for (long r = 0; r < n_rows; r++) {
        const kc_sweep_row *w = &rows[r];
        kc_sweep_values(w, n_grids, n_segments, v);
        for (int c = 0; c < nc; c++) {
            char num[64];
            if (c < n_grids) { /* exactly the value the point ran with */
                kc_num_shortest(num, sizeof num, v[c]);
                fprintf(f, "%s%s", c ? "," : "", num);
            } else if (c == status) {
                fprintf(f, ",%s,\"", w->status ? "error" : "ok");
                for (const char *t = w->error; *t; t++) /* CSV quoting: "" inside quotes */
                    fputs(*t == '"' ? "\"\"" : (char[2]){*t, 0}, f);
                fprintf(f, "\"");
            } else if (!isfinite(v[c]) || c > status + 3) {
                csv_num(f, v[c]);
            } else if (c == status + 3) {
                fprintf(f, ",%s", kc_cycle_class_name((int)v[c]));
            } else {
                fprintf(f, ",%d", (int)v[c]);
            }
        }
        fprintf(f, "\n");
    }
}
