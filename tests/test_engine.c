/* The engine's API (sim/engine/engine.h): definitions made by hand, the handle's life cycle,
 * observers, errors that name keys and the io layer's file and line for them. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model/status.h"
#include "sim/engine/engine.h"
#include "sim/engine/paths.h"
#include "sim/engine/schema.h"
#include "sim/io/runs.h"
#include "tests/check.h"

#define PROTO KC_SRC("scenes/prototype.cfg")

static kc_def proto(void)
{
    kc_scene sc;
    char err[1024];
    const char *sets[] = {"drive.cycles=2"};
    int st = kc_scene_load(&sc, PROTO, sets, 1, err, sizeof err);
    if (st)
        fprintf(stderr, "  %s\n", err);
    CHECK(st == KC_OK);
    return sc.def;
}

/* The enums are the schema's choices, in order. */
static void test_choices(void)
{
    CHECK(!strcmp(kc_def_choice_name("engine", KC_ENGINE_ODE), "ode"));
    CHECK(!strcmp(kc_def_choice_name("engine", KC_ENGINE_ANALYTIC), "analytic"));
    CHECK(!strcmp(kc_def_choice_name("dynamics", KC_DYNAMICS_QUASI_STATIC), "quasi_static"));
    CHECK(!strcmp(kc_def_choice_name("dynamics", KC_DYNAMICS_DYNAMIC), "dynamic"));
    CHECK(!strcmp(kc_def_choice_name("analysis", KC_ANALYSIS_PATH), "path"));
    CHECK(!strcmp(kc_def_choice_name("analysis", KC_ANALYSIS_SEGMENT), "segment"));
    CHECK(!strcmp(kc_def_choice_name("anchors.*.model", KC_ANCHOR_ELASTIC), "elastic"));
    CHECK(!strcmp(kc_def_choice_name("anchors.*.model", KC_ANCHOR_RIGID), "rigid"));
    CHECK(!strcmp(kc_def_choice_name("anchors.*.edge", KC_EDGE_TOP), "top"));
    CHECK(!strcmp(kc_def_choice_name("anchors.*.edge", KC_EDGE_BOTTOM), "bottom"));
    CHECK(!strcmp(kc_def_choice_name("engine", 2), "?"));
    CHECK(!strcmp(kc_def_choice_name("no.such.key", 0), "?"));
}

/* kc_def_default holds the schema's default of every key (parsed here from the table's own
 * text), and no segments: a run of it names the segments key. */
static void test_defaults(void)
{
    kc_def d;
    kc_def_default(&d);
    size_t n;
    const kc_schema_entry *t = kc_schema_table(&n);
    int checked = 0;
    for (size_t i = 0; i < n; i++) {
        if (kc_schema_list_of(&t[i]) || t[i].type == KC_TYPE_LIST)
            continue;
        double want = NAN;
        if (t[i].def_kind == KC_DEF_VALUE) {
            char str[64], problem[128];
            CHECK(kc_schema_parse(&t[i], t[i].def, &want, str, sizeof str, problem,
                                  sizeof problem) == 0);
            if (t[i].type == KC_TYPE_STRING) { /* the enum: the default's place in the choices */
                want = NAN;
                for (int k = 0; t[i].choices[k]; k++)
                    if (!strcmp(t[i].choices[k], t[i].def))
                        want = k;
                CHECK(!strcmp(kc_def_choice_name(t[i].key, (int)want), t[i].def));
            }
        }
        double got = kc_schema_get_num(&t[i], &d);
        CHECK((isnan(want) && isnan(got)) || got == want);
        checked++;
    }
    CHECK(checked > 20);
    CHECK(d.n_segments == 0 && d.n_anchors == 0);
    kc_engine *e = kc_engine_create();
    kc_run_result r;
    kc_error err;
    CHECK(e && kc_engine_run(e, &d, NULL, 0, &r, &err) == KC_ESCENE);
    CHECK(!strcmp(err.key, "segments"));
    kc_run_free(&r);
    kc_engine_destroy(e);
}

/* A definition changed by hand is checked as a scene file is: the key at fault is named. */
static void expect_key(const kc_def *d, const char *key)
{
    kc_engine *e = kc_engine_create();
    kc_run_result r;
    kc_error err;
    int st = kc_engine_run(e, d, NULL, 0, &r, &err);
    CHECK(st == KC_ESCENE);
    CHECK(!strcmp(err.key, key));
    CHECK(!strncmp(err.text, key, strlen(key)));
    if (strcmp(err.key, key))
        fprintf(stderr, "  expected key %s, got \"%s\": %s\n", key, err.key, err.text);
    kc_run_free(&r);
    kc_engine_destroy(e);
}

static void test_checks(void)
{
    kc_def d = proto(), b;
    b = d, b.pipe_mu = -1.0;
    expect_key(&b, "pipe.mu");
    b = d, b.engine = (kc_engine_kind)7;
    expect_key(&b, "engine");
    b = d, b.anchors[1].model = (kc_anchor_model)-1;
    expect_key(&b, "anchors.1.model");
    b = d, b.segments[1].p.lambda = 0.4;
    expect_key(&b, "segments.1.lambda");
    b = d, b.segments[0].p.K = NAN;
    expect_key(&b, "segments.0.K");
    b = d, b.anchors[1].segment = 0;
    expect_key(&b, "anchors.1.segment");
    b = d, b.drive_dt = 0.5;
    expect_key(&b, "drive.dt");
    b = d, b.n_segments = 9;
    expect_key(&b, "segments");
    b = d, b.drive_cycles = 1000000;
    expect_key(&b, "drive.cycles");
    b = d, b.plates[0].rim_radius = 48.0; /* wider than the 47.5 mm pipe */
    expect_key(&b, "robot.plates.0.rim_radius");
    b = d, b.plates[1].mass = -1.0;
    expect_key(&b, "robot.plates.1.mass");
    b = d, b.robot_mass = 70.0; /* given, and not the parts' sum (69.93 g) */
    expect_key(&b, "robot.mass");
}

/* kc_paths_segments then kc_paths_trace (crawl path: the segments set up once) is
 * kc_paths_run: the same segments, cycle, coupled paths and jumps, bit for bit. */
static void test_paths_trace(void)
{
    kc_def d = proto();
    static kc_paths a, b;
    kc_error e;
    CHECK(kc_paths_run(&d, 0.0, &a, &e) == KC_OK);
    CHECK(kc_paths_segments(&d, &b, &e) == KC_OK);
    CHECK(kc_paths_trace(&d, 0.0, &b, &e) == KC_OK);
    CHECK(a.traced && b.traced && a.coupled && b.coupled && a.has_cycle && b.has_cycle);
    CHECK(!memcmp(a.seg, b.seg, sizeof a.seg));
    CHECK(a.seg[0].n_infl >= 1 && isfinite(a.seg[0].l_top)); /* fully set up */
    CHECK(!memcmp(&a.cycle, &b.cycle, sizeof a.cycle));
    for (int k = 0; k < 2; k++) {
        CHECK(a.path[k].n_samples == b.path[k].n_samples && a.path[k].n_jumps == b.path[k].n_jumps);
        CHECK(!memcmp(a.path[k].jumps, b.path[k].jumps, sizeof a.path[k].jumps));
        CHECK(a.path[k].n_samples == b.path[k].n_samples &&
              !memcmp(a.path[k].samples, b.path[k].samples,
                      (size_t)a.path[k].n_samples * sizeof *a.path[k].samples));
    }
    CHECK(!memcmp(a.bend, b.bend, sizeof a.bend));
    kc_paths_free(&a);
    kc_paths_free(&b);
}

/* NULL handles: nothing happens, a run says so. */
static void test_null(void)
{
    kc_engine_destroy(NULL);
    kc_def d = proto();
    kc_run_result r;
    kc_error err;
    CHECK(kc_engine_run(NULL, &d, NULL, 0, &r, &err) == KC_EDOM);
    kc_engine *e = kc_engine_create();
    CHECK(kc_engine_run(e, NULL, NULL, 0, &r, &err) == KC_EDOM);
    kc_engine_destroy(e);
}

typedef struct {
    long steps, begun, stop_after;
    int n_segments, cycles_ended;
    double last_t, last_head;
    int ordered;
} counter;

static int count_begin(void *u, int n)
{
    counter *c = u;
    c->begun++;
    c->n_segments = n;
    return KC_OK;
}

static int count_step(void *u, const kc_step *s)
{
    counter *c = u;
    c->ordered &= s->t > c->last_t && s->n_segments == c->n_segments;
    c->last_t = s->t;
    c->last_head = s->head;
    c->cycles_ended += s->cycle_end;
    return ++c->steps == c->stop_after ? KC_EIO : KC_OK;
}

/* Observers see every step of the engine that counts, in time order; two observers see the
 * same; an observer's nonzero status stops the run with it. */
static void test_observers(void)
{
    kc_def d = proto();
    kc_engine *e = kc_engine_create();
    counter a = {.ordered = 1}, b = {.ordered = 1};
    kc_observer obs[2] = {{.begin = count_begin, .step = count_step, .user = &a},
                          {.begin = count_begin, .step = count_step, .user = &b}};
    kc_run_result r;
    kc_error err;
    CHECK(kc_engine_run(e, &d, obs, 2, &r, &err) == KC_OK);
    CHECK(a.begun == 1 && a.n_segments == 2 && a.ordered);
    CHECK(a.steps == r.steps && b.steps == r.steps && a.steps > 100);
    CHECK(a.cycles_ended == r.n_cycles);
    double t = 0.0;
    for (int k = 0; k < r.n_cycles; k++)
        t += r.cycle[k].time;
    CHECK_NEAR(a.last_t, t, 1e-9);
    kc_run_free(&r);
    /* the same definition again on the same handle (its cache): the same steps */
    counter c = {.ordered = 1};
    kc_observer one = {.begin = count_begin, .step = count_step, .user = &c};
    CHECK(kc_engine_run(e, &d, &one, 1, &r, &err) == KC_OK);
    CHECK(c.steps == a.steps && c.last_head == a.last_head);
    kc_run_free(&r);
    counter s = {.ordered = 1, .stop_after = 10};
    kc_observer stop = {.step = count_step, .user = &s};
    CHECK(kc_engine_run(e, &d, &stop, 1, &r, &err) == KC_EIO);
    CHECK(s.steps == 10 && err.status == KC_EIO);
    kc_run_free(&r);
    kc_engine_destroy(e);
}

/* The io layer locates the engine's key in the scene file: pipe.radius is on the line of
 * the file that sets "radius" (found here by reading the file). */
static void test_error_location(void)
{
    kc_scene sc;
    char err[2048], want[64], line[512];
    CHECK(kc_scene_load(&sc, PROTO, NULL, 0, err, sizeof err) == KC_OK);
    FILE *f = fopen(PROTO, "r");
    int ln = 0, found = 0;
    while (f && fgets(line, sizeof line, f)) {
        ln++;
        if (line[0] != '#' && strstr(line, "radius")) {
            found = ln;
            break;
        }
    }
    if (f)
        fclose(f);
    CHECK(found > 0);
    sc.def.pipe_radius = 30.0; /* narrower than the retracted robot */
    kc_run_result r;
    CHECK(kc_scene_run(&sc, NULL, NULL, NULL, &r, err, sizeof err) == KC_ESCENE);
    snprintf(want, sizeof want, "%s:%d: pipe.radius: ", PROTO, found);
    CHECK(!strncmp(err, want, strlen(want)));
    if (strncmp(err, want, strlen(want)))
        fprintf(stderr, "  expected \"%s...\", got \"%s\"\n", want, err);
    kc_run_free(&r);
}

static const check_case cases[] = {
    CHECK_CASE(test_choices),        CHECK_CASE(test_defaults),  CHECK_CASE(test_checks),
    CHECK_CASE(test_null),           CHECK_CASE(test_observers), CHECK_CASE(test_error_location),
    CHECK_CASE(test_paths_trace),
};

int main(int argc, char **argv)
{
    return check_main(argc, argv, cases, CHECK_COUNT(cases));
}
