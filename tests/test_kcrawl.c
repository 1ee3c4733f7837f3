/* The C API of the library (sim/kcrawl/kcrawl.h), also under ASan+UBSan (its leaks and
 * overruns on every path, failures included): scenes from a file and from its text give the
 * same documents; errors carry the key and crawl's message; the trace table's head column
 * advances by the per-cycle gaits of the JSON; the sweep's table has the grid's shape and
 * the rows' errors; two ODE runs in two threads give the serial tables bit for bit. */
#define _POSIX_C_SOURCE 200809L
#include <jansson.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "sim/kcrawl/kcrawl.h"
#include "tests/check.h"
#include "tests/install/slurp.h"

#define PROTO KC_SRC("scenes/prototype.cfg")

/* Remove every "seconds" member (the wall times) from a parsed document. */
static void strip_seconds(json_t *j)
{
    const char *k;
    json_t *v;
    size_t i;
    if (json_is_object(j)) {
        json_object_del(j, "seconds");
        json_object_foreach(j, k, v) strip_seconds(v);
    } else if (json_is_array(j)) {
        json_array_foreach(j, i, v) strip_seconds(v);
    }
}

/* The resolved scene's hash in a document's provenance (NULL: none). */
static const char *resolved_hash(json_t *doc)
{
    json_t *p = json_object_get(json_object_get(doc, "provenance"), "scene");
    return json_string_value(json_object_get(p, "resolved_sha256"));
}

/* The documents of two results are equal but for the wall times and the provenance, whose
 * resolved scene hashes are equal (a file and its text: the file's own hash differs). */
static int same_doc(const kcrawl_result *a, const kcrawl_result *b)
{
    json_t *x = json_loads(kcrawl_result_json(a), 0, NULL);
    json_t *y = json_loads(kcrawl_result_json(b), 0, NULL);
    const char *hx = resolved_hash(x), *hy = resolved_hash(y);
    int eq = hx && hy && !strcmp(hx, hy) && strlen(hx) == 64;
    json_object_del(x, "provenance");
    json_object_del(y, "provenance");
    strip_seconds(x);
    strip_seconds(y);
    eq = eq && x && y && json_equal(x, y);
    json_decref(x);
    json_decref(y);
    return eq;
}

static void test_version(void)
{
    CHECK(!strcmp(kcrawl_version(), KCRAWL_VERSION_STRING));
    CHECK(!strcmp(kcrawl_strerror(KCRAWL_ESCENE), "invalid scene"));
    CHECK(!strcmp(kcrawl_cycle_class_name(0), "valid"));
}

static void test_sources(void)
{
    kcrawl_error err;
    const char *sets[] = {"segments.0.lambda=0.72"};
    char *text = slurp(PROTO);
    CHECK(text != NULL);
    kcrawl_scene *a = kcrawl_scene_file(PROTO, sets, 1, &err);
    kcrawl_scene *b = kcrawl_scene_string(text, PROTO, sets, 1, &err);
    kcrawl_scene *c = kcrawl_scene_string(text, NULL, NULL, 0, &err);
    free(text); /* the scene keeps its own copy */
    CHECK(a && b && c);
    kcrawl_result *ra = NULL, *rb = NULL, *rc = NULL;
    CHECK(kcrawl_path(a, &ra, &err) == KCRAWL_OK);
    CHECK(kcrawl_path(b, &rb, &err) == KCRAWL_OK);
    CHECK(kcrawl_path(c, &rc, &err) == KCRAWL_OK);
    CHECK(ra && rb && same_doc(ra, rb));
    CHECK(rc && strstr(kcrawl_result_json(rc), "\"scene\": \"<string>\""));
    CHECK(ra && strstr(kcrawl_result_json(ra), "\"lambda\": 0.72"));
    kcrawl_table t = kcrawl_result_table(ra);
    CHECK(t.n_rows == 0 && t.n_cols == 0 && !t.data && !kcrawl_result_row_error(ra, 0));
    kcrawl_result_free(ra);
    kcrawl_result_free(rb);
    kcrawl_result_free(rc);
    kcrawl_scene_free(a);
    kcrawl_scene_free(b);
    kcrawl_scene_free(c);
}

static void test_errors(void)
{
    kcrawl_error err;
    const char *bad[] = {"segments.0.lambda=0.3"};
    CHECK(!kcrawl_scene_file(PROTO, bad, 1, &err));
    CHECK(err.status == KCRAWL_ESCENE && !strcmp(err.key, "segments.0.lambda"));
    CHECK(!strncmp(err.message, "--set segments.0.lambda=0.3: segments.0.lambda: 0.3 ", 52));
    CHECK(!kcrawl_scene_string("pipe = {", NULL, NULL, 0, &err));
    CHECK(err.status == KCRAWL_ESCENE && err.key[0] == '\0');
    CHECK(!strncmp(err.message, "<string>:1: ", 12));
    CHECK(!kcrawl_scene_file(KC_SRC("no/such.cfg"), NULL, 0, NULL)); /* err may be NULL */
    CHECK(!kcrawl_scene_file(NULL, NULL, 0, &err) && err.status == KCRAWL_ESCENE);
    const char *null_set[] = {NULL};
    CHECK(!kcrawl_scene_file(PROTO, null_set, 1, &err) && err.status == KCRAWL_ESCENE);
    /* an error found by the engine, located at its key's line */
    const char *fast[] = {"drive.lt_min=60", "drive.lt_max=59"};
    kcrawl_scene *sc = kcrawl_scene_file(PROTO, fast, 2, &err);
    kcrawl_result *r = (kcrawl_result *)&err; /* set to NULL by the failing call */
    if (sc) {
        CHECK(kcrawl_run(sc, 0, &r, &err) != KCRAWL_OK && r == NULL && err.key[0]);
    } else {
        CHECK(err.key[0] && !strncmp(err.message, "--set drive.", 12));
    }
    kcrawl_scene_free(sc);
    sc = kcrawl_scene_file(PROTO, NULL, 0, &err);
    const char *grid[] = {"segments.0.lambda=0.6:0.7"};
    CHECK(kcrawl_sweep(sc, grid, 1, NULL, &r, &err) == KCRAWL_ESCENE && !r);
    CHECK(strstr(err.message, "--grid segments.0.lambda=0.6:0.7") == err.message);
    CHECK(kcrawl_sweep(sc, grid, 0, NULL, &r, &err) == KCRAWL_ESCENE && !r);
    CHECK(kcrawl_sweep(sc, grid, 1, "euler", &r, &err) == KCRAWL_ESCENE && !r);
    CHECK(kcrawl_path(NULL, &r, &err) == KCRAWL_ESCENE && !r);
    kcrawl_scene_free(sc);
}

static int column(kcrawl_table t, const char *name)
{
    for (int j = 0; j < t.n_cols; j++)
        if (!strcmp(t.names[j], name))
            return j;
    return -1;
}

static void test_trace(void)
{
    kcrawl_error err;
    const char *sets[] = {"drive.cycles=2", "engine=analytic"};
    kcrawl_scene *sc = kcrawl_scene_file(PROTO, sets, 2, &err);
    kcrawl_result *r = NULL;
    CHECK(sc && kcrawl_run(sc, KCRAWL_TRACE, &r, &err) == KCRAWL_OK && r);
    if (!r) {
        kcrawl_scene_free(sc);
        return;
    }
    kcrawl_table t = kcrawl_result_table(r);
    CHECK(t.n_cols == 6 + 7 * 2 && t.n_rows > 100);
    CHECK(!strcmp(t.names[0], "t_s") && !strcmp(t.names[1], "phase"));
    CHECK(!strcmp(t.names[t.n_cols - 1], "slip_circ1_mm_s"));
    int head = column(t, "head_mm"), phase = column(t, "phase");
    CHECK(head > 0 && phase == 1);
    /* the head's advance over the trace: the per-cycle gaits of the document */
    json_t *doc = json_loads(kcrawl_result_json(r), 0, NULL);
    json_t *per = json_object_get(json_object_get(doc, "gait"), "per_cycle");
    CHECK(json_array_size(per) == 2);
    double sum = json_real_value(json_array_get(per, 0)) + json_real_value(json_array_get(per, 1));
    json_decref(doc);
    double moved = t.data[(t.n_rows - 1) * t.n_cols + head] - t.data[head];
    CHECK(sum > 10);
    CHECK_NEAR(moved, sum, 0.02 * sum); /* the first row is the end of the first step */
    int phases_ok = 1;
    for (long i = 0; i < t.n_rows; i++)
        phases_ok &= t.data[i * t.n_cols + phase] >= 0 && t.data[i * t.n_cols + phase] <= 3;
    CHECK(phases_ok);
    kcrawl_result_free(r);
    kcrawl_scene_free(sc);
}

static void test_sweep(void)
{
    kcrawl_error err;
    const char *sets[] = {"drive.cycles=1"};
    kcrawl_scene *sc = kcrawl_scene_file(PROTO, sets, 1, &err);
    const char *grid[] = {"segments.0.lambda=0.6:0.8:3", "segments.1.lambda=0.7:0.8:2"};
    kcrawl_result *r = NULL;
    CHECK(sc && kcrawl_sweep(sc, grid, 2, "analytic", &r, &err) == KCRAWL_OK && r);
    kcrawl_table t = kcrawl_result_table(r);
    CHECK(t.n_rows == 6 && t.n_cols == 2 + 9 + 2);
    CHECK(t.n_cols > 12 && !strcmp(t.names[0], "segments.0.lambda") &&
          !strcmp(t.names[2], "status") && !strcmp(t.names[12], "slip1_mm"));
    int gait = column(t, "gait_ideal_mm"), ok = 0;
    for (long i = 0; t.data && i < t.n_rows; i++) {
        const double *row = t.data + i * t.n_cols;
        const char *e = kcrawl_result_row_error(r, i);
        CHECK(e && (row[2] == 0) == (e[0] == '\0'));
        CHECK((row[2] == 0) == isfinite(row[gait]));
        ok += row[2] == 0;
        CHECK(row[0] == (i < 2 ? 0.6 : i < 4 ? 0.7 : 0.8)); /* the first grid slowest */
        CHECK(row[1] == (i % 2 ? 0.8 : 0.7));
    }
    CHECK(ok >= 2 && ok < 6 && !kcrawl_result_row_error(r, 6));
    CHECK(r && strstr(kcrawl_result_json(r), "\"points\": 6"));
    kcrawl_result_free(r);
    /* every point fails: the sweep fails, with its result */
    const char *none[] = {"segments.0.lambda=0.55:0.6:2"};
    CHECK(kcrawl_sweep(sc, none, 1, NULL, &r, &err) != KCRAWL_OK && r);
    CHECK(!strncmp(err.message, "all 2 points failed (the first: ", 32));
    CHECK(kcrawl_result_table(r).n_rows == 2);
    kcrawl_result_free(r);
    kcrawl_scene_free(sc);
}

/* ---- two threads: ODE runs (each its own world) */
typedef struct {
    const kcrawl_scene *sc;
    kcrawl_result *r;
    int st;
} job;

static void *run_job(void *p)
{
    job *j = p;
    kcrawl_error err;
    j->st = kcrawl_run(j->sc, KCRAWL_TRACE, &j->r, &err);
    return NULL;
}

static int same_table(const kcrawl_result *a, const kcrawl_result *b)
{
    kcrawl_table x = kcrawl_result_table(a), y = kcrawl_result_table(b);
    return x.n_rows == y.n_rows && x.n_cols == y.n_cols && x.n_rows > 0 &&
           !memcmp(x.data, y.data, (size_t)x.n_rows * (size_t)x.n_cols * sizeof *x.data);
}

static void test_threads(void)
{
    kcrawl_error err;
    const char *s0[] = {"drive.cycles=2", "engine=ode"};
    const char *s1[] = {"drive.cycles=2", "engine=ode", "segments.0.lambda=0.72"};
    kcrawl_scene *sc[2] = {kcrawl_scene_file(PROTO, s0, 2, &err),
                           kcrawl_scene_file(PROTO, s1, 3, &err)};
    CHECK(sc[0] && sc[1]);
    if (!sc[0] || !sc[1])
        return;
    job serial[2] = {{sc[0], NULL, -1}, {sc[1], NULL, -1}};
    run_job(&serial[0]);
    run_job(&serial[1]);
    /* a few rounds: ODE's shared default step threading failed about one round in three */
    for (int round = 0; round < 4; round++) {
        job par[2] = {{sc[0], NULL, -1}, {sc[1], NULL, -1}};
        pthread_t th[2];
        for (int k = 0; k < 2; k++)
            CHECK(pthread_create(&th[k], NULL, run_job, &par[k]) == 0);
        for (int k = 0; k < 2; k++)
            pthread_join(th[k], NULL);
        for (int k = 0; k < 2; k++) {
            CHECK(serial[k].st == KCRAWL_OK && par[k].st == KCRAWL_OK);
            CHECK(serial[k].r && par[k].r && same_table(serial[k].r, par[k].r));
            CHECK(serial[k].r && par[k].r && same_doc(serial[k].r, par[k].r));
            kcrawl_result_free(par[k].r);
        }
    }
    for (int k = 0; k < 2; k++) {
        kcrawl_result_free(serial[k].r);
        kcrawl_scene_free(sc[k]);
    }
}

static const check_case cases[] = {
    CHECK_CASE(test_version), CHECK_CASE(test_sources), CHECK_CASE(test_errors),
    CHECK_CASE(test_trace),   CHECK_CASE(test_sweep),   CHECK_CASE(test_threads),
};

int main(int argc, char **argv)
{
    return check_main(argc, argv, cases, CHECK_COUNT(cases));
}
