/* The library's C API (see kcrawl.h): the scene loader, the engine, the reports and the sweep
 * of the layers below, called as the commands of sim/cli/crawl.c call them. */
#include "sim/kcrawl/kcrawl.h"

#include <jansson.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model/cycle.h"
#include "model/status.h"
#include "sim/engine/engine.h"
#include "sim/engine/paths.h"
#include "sim/io/provenance.h"
#include "sim/io/report.h"
#include "sim/io/runs.h"
#include "sim/io/scene.h"
#include "sim/io/trace.h"
#include "sim/study/study_report.h"
#include "sim/study/sweep.h"

_Static_assert(KCRAWL_OK == KC_OK && KCRAWL_ESCENE == KC_ESCENE, "kcrawl.h's statuses");
_Static_assert(KCRAWL_KEY_MAX == KC_ERROR_KEY && KCRAWL_MESSAGE_MAX == KC_ERROR_TEXT,
               "kcrawl_error holds a kc_error");

struct kcrawl_scene {
    kc_scene sc;           /* sc.sets points to sets below */
    char *text;            /* the scene text, or NULL: the file sc.file */
    const char **sets;     /* copies of the overrides */
    int n_sets;
};

struct kcrawl_result {
    char *json;
    long n_rows;
    int n_cols;
    double *data;
    char **names;
    char (*errors)[sizeof ((kc_sweep_row *)0)->error]; /* sweep: per row */
};

const char *kcrawl_version(void)
{
    return KCRAWL_VERSION_STRING;
}

const char *kcrawl_strerror(int status)
{
    return kc_strerror(status);
}

const char *kcrawl_cycle_class_name(int cls)
{
    return kc_cycle_class_name(cls);
}

/* err (NULL-safe) from a kc_error; returns the status. */
static int fail_e(kcrawl_error *err, const kc_error *e)
{
    if (err) {
        err->status = e->status;
        memcpy(err->key, e->key, sizeof err->key);
        memcpy(err->message, e->text, sizeof err->message);
    }
    return e->status;
}

/* err (NULL-safe) from a status and a message; returns the status. */
static int fail(kcrawl_error *err, int status, const char *msg)
{
    kc_error e = {.status = status};
    snprintf(e.text, sizeof e.text, "%s", msg);
    return fail_e(err, &e);
}

static char *dup_text(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    return d ? memcpy(d, s, n) : NULL;
}

void kcrawl_scene_free(kcrawl_scene *s)
{
    if (!s)
        return;
    for (int i = 0; i < s->n_sets; i++)
        free((char *)s->sets[i]);
    free(s->sets);
    free(s->text);
    free(s);
}

static kcrawl_scene *scene_load(const char *name, const char *text, const char *const *sets,
                                int n_sets, kcrawl_error *err)
{
    if (!name || n_sets < 0 || (n_sets > 0 && !sets)) {
        fail(err, KC_ESCENE, "no scene (a NULL path or text, or a NULL override list)");
        return NULL;
    }
    kcrawl_scene *s = calloc(1, sizeof *s);
    int ok = s != NULL;
    if (ok && n_sets > 0 && !(s->sets = calloc((size_t)n_sets, sizeof *s->sets)))
        ok = 0;
    for (int i = 0; ok && i < n_sets; i++) {
        if (!sets[i]) {
            fail(err, KC_ESCENE, "an override is NULL (expected KEY=VALUE)");
            kcrawl_scene_free(s);
            return NULL;
        }
        ok = (s->sets[s->n_sets++] = dup_text(sets[i])) != NULL;
    }
    if (ok && text)
        ok = (s->text = dup_text(text)) != NULL;
    if (!ok) {
        kcrawl_scene_free(s);
        fail(err, KC_ENOMEM, "out of memory");
        return NULL;
    }
    kc_error e;
    if (kc_scene_load_src(&s->sc, name, s->text, s->sets, s->n_sets, &e)) {
        fail_e(err, &e);
        kcrawl_scene_free(s);
        return NULL;
    }
    return s;
}

kcrawl_scene *kcrawl_scene_file(const char *path, const char *const *sets, int n_sets,
                                kcrawl_error *err)
{
    return scene_load(path, NULL, sets, n_sets, err);
}

kcrawl_scene *kcrawl_scene_string(const char *text, const char *name, const char *const *sets,
                                  int n_sets, kcrawl_error *err)
{
    if (!text)
        return scene_load(NULL, NULL, sets, n_sets, err);
    return scene_load(name ? name : "<string>", text, sets, n_sets, err);
}

void kcrawl_result_free(kcrawl_result *r)
{
    if (!r)
        return;
    free(r->json);
    for (int j = 0; r->names && j < r->n_cols; j++)
        free(r->names[j]);
    free(r->names);
    free(r->data);
    free(r->errors);
    free(r);
}

/* A new result holding doc's text (doc released) with its provenance (sim/io/provenance.h:
 * the command line is the library's call, e.g. ["libkcrawl", "run"]; a scene given as text
 * has its text's hash); NULL when out of memory. */
static kcrawl_result *result_of(json_t *doc, const kcrawl_scene *s, const char *call,
                                int threads)
{
    char *argv[] = {"libkcrawl", (char *)call};
    if (doc)
        json_object_set_new(doc, "provenance",
                            kc_provenance_json_src(2, argv, s->sc.file, s->text, &s->sc.def,
                                                   threads));
    kcrawl_result *r = calloc(1, sizeof *r);
    if (r && doc)
        r->json = json_dumps(doc, KC_JSON_FLAGS);
    json_decref(doc);
    if (r && !r->json) {
        free(r);
        return NULL;
    }
    return r;
}

/* The table's column names (name(col) into a buffer); KC_OK or KC_ENOMEM. */
static int table_names(kcrawl_result *r, int n_cols, const kc_grid *g, int n_grids, int n_seg,
                       int sweep)
{
    r->names = calloc((size_t)n_cols, sizeof *r->names);
    if (!r->names)
        return KC_ENOMEM;
    r->n_cols = n_cols;
    for (int j = 0; j < n_cols; j++) {
        char buf[160];
        if (sweep)
            kc_sweep_column(g, n_grids, n_seg, j, buf, sizeof buf);
        else
            kc_trace_column(n_seg, j, buf, sizeof buf);
        if (!(r->names[j] = dup_text(buf)))
            return KC_ENOMEM;
    }
    return KC_OK;
}

int kcrawl_path(const kcrawl_scene *s, kcrawl_result **out, kcrawl_error *err)
{
    *out = NULL;
    if (!s)
        return fail(err, KC_ESCENE, "no scene");
    const kc_scene *sc = &s->sc;
    kc_paths *p = calloc(1, sizeof *p);
    if (!p)
        return fail(err, KC_ENOMEM, "out of memory");
    kc_error e;
    int st = kc_paths_segments(&sc->def, p, &e);
    if (!st)
        st = kc_paths_trace(&sc->def, 0.0, p, &e);
    if (st) { /* located as crawl path locates it */
        char msg[2 * KC_ERROR_TEXT + 8];
        kc_scene_error(sc, &e, msg, sizeof msg);
        snprintf(e.text, sizeof e.text, "%.*s", (int)sizeof e.text - 1, msg);
        fail_e(err, &e);
    } else {
        kc_report r = kc_report_of(sc, p);
        if (sc->def.analysis == KC_ANALYSIS_PATH && sc->def.n_segments == 2)
            kc_stage_skipped(&r.stages, "landscape", "no --landscape");
        if (!(*out = result_of(kc_report_json(&r), s, "path", 1)))
            st = fail(err, KC_ENOMEM, "out of memory");
    }
    kc_paths_free(p);
    free(p);
    return st;
}

int kcrawl_run(const kcrawl_scene *s, unsigned flags, kcrawl_result **out, kcrawl_error *err)
{
    *out = NULL;
    if (!s)
        return fail(err, KC_ESCENE, "no scene");
    kc_trace_table t = {0};
    kc_observer obs = kc_trace_table_collect(&t);
    kc_run_result r;
    kc_error e;
    int trace = (flags & KCRAWL_TRACE) != 0;
    int st = kc_scene_run_e(&s->sc, NULL, NULL, NULL, trace ? &obs : NULL, trace, &r, &e);
    kcrawl_result *res = NULL;
    if (st)
        fail_e(err, &e);
    else if (!(res = result_of(kc_run_json(&s->sc, &r), s, "run", 1)))
        st = fail(err, KC_ENOMEM, "out of memory");
    if (res && (flags & KCRAWL_TRACE)) {
        res->n_rows = t.n;
        res->data = t.v; /* the table's rows, handed over */
        t.v = NULL;
        if (table_names(res, t.n_cols, NULL, 0, t.n_segments, 0)) {
            kcrawl_result_free(res);
            res = NULL;
            st = fail(err, KC_ENOMEM, "out of memory");
        }
    }
    kc_trace_table_free(&t);
    kc_run_free(&r);
    *out = res;
    return st;
}

int kcrawl_sweep(const kcrawl_scene *s, const char *const *grids, int n_grids,
                 const char *engine, kcrawl_result **out, kcrawl_error *err)
{
    *out = NULL;
    char msg[KC_ERROR_TEXT];
    if (!s)
        return fail(err, KC_ESCENE, "no scene");
    engine = engine ? engine : "analytic";
    if (strcmp(engine, "analytic") && strcmp(engine, "ode")) {
        snprintf(msg, sizeof msg, "--engine %.200s: expected analytic or ode", engine);
        return fail(err, KC_ESCENE, msg);
    }
    if (n_grids < 1 || n_grids > KC_SWEEP_MAX_GRIDS || !grids) {
        snprintf(msg, sizeof msg, "%d grids (allowed: 1 to %d KEY=START:STOP:COUNT)", n_grids,
                 KC_SWEEP_MAX_GRIDS);
        return fail(err, KC_ESCENE, msg);
    }
    kc_grid g[KC_SWEEP_MAX_GRIDS];
    double np = 1;
    for (int k = 0; k < n_grids; k++) {
        if (!grids[k])
            return fail(err, KC_ESCENE, "a grid is NULL (expected KEY=START:STOP:COUNT)");
        if (kc_grid_parse(grids[k], &g[k], msg, sizeof msg))
            return fail(err, KC_ESCENE, msg);
        np *= g[k].count;
    }
    if (np > KC_SWEEP_MAX_POINTS) {
        snprintf(msg, sizeof msg, "%.0f points (allowed: at most %d)", np, KC_SWEEP_MAX_POINTS);
        return fail(err, KC_ESCENE, msg);
    }
    long n = kc_sweep_points(g, n_grids);
    int n_seg = s->sc.def.n_segments, nc = KC_SWEEP_COLUMNS(n_grids, n_seg);
    kc_sweep_row *rows = calloc((size_t)n, sizeof *rows);
    if (!rows)
        return fail(err, KC_ENOMEM, "out of memory");
    double t0 = kc_wall_time();
    int st = kc_sweep_run_src(s->sc.file, s->text, s->sets, s->n_sets, g, n_grids, engine, rows,
                              msg, sizeof msg);
    double secs = kc_wall_time() - t0;
    kcrawl_result *res = NULL;
    if (st)
        fail(err, st, msg);
    else if (!(res = result_of(kc_sweep_json(s->sc.file, engine, g, n_grids, rows, n, secs), s,
                                   "sweep", omp_get_max_threads())) ||
             table_names(res, nc, g, n_grids, n_seg, 1) ||
             !(res->data = malloc((size_t)n * (size_t)nc * sizeof *res->data)) ||
             !(res->errors = malloc((size_t)n * sizeof *res->errors))) {
        kcrawl_result_free(res);
        res = NULL;
        st = fail(err, KC_ENOMEM, "out of memory");
    }
    long failed = 0, first = -1;
    for (long k = 0; res && k < n; k++) {
        res->n_rows++;
        kc_sweep_values(&rows[k], n_grids, n_seg, res->data + k * nc);
        memcpy(res->errors[k], rows[k].error, sizeof res->errors[k]);
        if (rows[k].status != KC_OK) {
            failed++;
            first = first < 0 ? k : first;
        }
    }
    if (res && failed == n) { /* as `crawl sweep`: the outputs say why; the sweep failed */
        snprintf(msg, sizeof msg, "all %ld points failed (the first: %s)", n, rows[first].error);
        st = fail(err, rows[first].status, msg);
    }
    free(rows);
    *out = res;
    return st;
}

const char *kcrawl_result_json(const kcrawl_result *r)
{
    return r ? r->json : NULL;
}

kcrawl_table kcrawl_result_table(const kcrawl_result *r)
{
    kcrawl_table t = {0};
    if (r && r->data) {
        t.n_rows = r->n_rows;
        t.n_cols = r->n_cols;
        t.names = (const char *const *)r->names;
        t.data = r->data;
    }
    return t;
}

const char *kcrawl_result_row_error(const kcrawl_result *r, long i)
{
    return r && r->errors && i >= 0 && i < r->n_rows ? r->errors[i] : NULL;
}
