/* Design studies: the sweep against the paper's statements (figure 6d/6e), threads against
 * a serial run; the measured-gait comparison and the calibration against a simulated
 * measurement whose parameters are known. Lengths in mm, time in s. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "model/cycle.h"
#include "sim/study/compare.h"
#include "sim/study/fit.h"
#include "sim/study/sweep.h"
#include "tests/check.h"

#define PROTO KC_SRC("scenes/prototype.cfg")
/* The studies below check the paper's statements and the fitting machinery on the paper's
 * model: rigid anchors, free paths (the coupled model changes the parametric study:
 * README, "Elastic anchors"). */
#define RIGID "anchors.0.model=rigid", "anchors.1.model=rigid"
static const char *const rigid[] = {RIGID};

/* The cases' scratch files, in a directory of this process's own (test_study and
 * test_study_san may run at the same time), removed by the tear-down. */
static char scratch[64];

static const char *scratch_file(const char *name)
{
    return check_file_in(scratch, name);
}

/* The table 1 family over (lambda_I, lambda_II). */
static void test_sweep_claims(void)
{
    kc_grid g[2];
    char err[1024];
    CHECK(kc_grid_parse("segments.0.lambda=0.8:0.9:2", &g[0], err, sizeof err) == KC_OK);
    CHECK(kc_grid_parse("segments.1.lambda=0.55:0.75:5", &g[1], err, sizeof err) == KC_OK);
    kc_sweep_row rows[10], serial[10];
    omp_set_num_threads(2);
    CHECK(kc_sweep_run(PROTO, rigid, 2, g, 2, "analytic", rows, NULL, err, sizeof err) == KC_OK);
    omp_set_num_threads(1);
    CHECK(kc_sweep_run(PROTO, rigid, 2, g, 2, "analytic", serial, NULL, err, sizeof err) == KC_OK);
    /* threads change nothing, row order included */
    CHECK(memcmp(rows, serial, sizeof rows) == 0);
    for (int k = 0; k < 10; k++)
        CHECK(rows[k].status == KC_OK && rows[k].cls == KC_CYCLE_VALID);
    for (int i = 0; i < 2; i++)
        for (int j = 0; j + 1 < 5; j++) /* the gait grows with the weaker segment's lambda */
            CHECK(rows[5 * i + j + 1].gait_ideal > rows[5 * i + j].gait_ideal + 5.0);
    /* ... and hardly depends on the stronger one's (to 0.65): 5.0 % at most, from the middle
     * plate's recoil in the phase II jump, which grows with segment I's jump */
    for (int j = 0; j < 3; j++)
        CHECK_REL(rows[j].gait_ideal, rows[5 + j].gait_ideal, 0.06);
    /* row order: the first grid varies slowest */
    CHECK(rows[4].value[0] == 0.8 && rows[5].value[0] == 0.9);
    CHECK_NEAR(rows[1].value[1], 0.6, 1e-15);

    /* close lambdas: several jumps (case ii); equal ones: no four-phase cycle (case iii);
     * failed points keep their error and the sweep goes on */
    CHECK(kc_grid_parse("segments.1.lambda=0.78:0.8:2", &g[1], err, sizeof err) == KC_OK);
    CHECK(kc_grid_parse("segments.0.lambda=0.8:0.8:1", &g[0], err, sizeof err) == KC_OK);
    CHECK(kc_sweep_run(PROTO, NULL, 0, g, 2, "analytic", rows, NULL, err, sizeof err) == KC_OK);
    CHECK(rows[0].has_cycle && rows[0].cls == KC_CYCLE_MULTIPLE_JUMPS &&
          (rows[0].n_jumps[0] > 1 || rows[0].n_jumps[1] > 1));
    CHECK(rows[1].has_cycle && rows[1].cls != KC_CYCLE_VALID); /* L0 differ: "irregular" */
    CHECK(rows[0].status != KC_OK && strstr(rows[0].error, "cycle") && isnan(rows[0].gait_ideal));

    /* grid errors */
    CHECK(kc_grid_parse("segments.0.lambda=0.8:0.9", &g[0], err, sizeof err) == KC_ESCENE);
    CHECK(kc_grid_parse("nosuch.key=1:2:3", &g[0], err, sizeof err) == KC_ESCENE &&
          strstr(err, "nosuch.key"));
    CHECK(kc_grid_parse("segments.0.N=3:8:4", &g[0], err, sizeof err) == KC_ESCENE &&
          strstr(err, "integer"));
    CHECK(kc_grid_parse("segments.0.N=3:9:4", &g[0], err, sizeof err) == KC_OK);
}

/* A simulated measurement: the head of a traced run with the given overrides, from time t0
 * on (so the record starts at an arbitrary phase), shifted in position, written as CSV. */
static void make_measurement(const char *file, const char *const *sets, int n, double t0)
{
    kc_scene sc;
    char err[1024];
    CHECK(kc_scene_load(&sc, PROTO, sets, n, err, sizeof err) == KC_OK);
    FILE *tr = tmpfile(), *out = fopen(file, "w");
    kc_run_result r;
    CHECK(tr && out && kc_scene_run(&sc, NULL, tr, NULL, &r, err, sizeof err) == KC_OK);
    kc_run_free(&r);
    rewind(tr);
    char line[4096];
    fprintf(out, "# simulated\ntail_mm,t_s,head_mm\n"); /* any column order */
    if (fgets(line, sizeof line, tr))
        while (fgets(line, sizeof line, tr)) {
            double v[9];
            char ph[8];
            if (sscanf(line, "%lf,%7[^,],%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], ph, &v[2], &v[3],
                       &v[4], &v[5], &v[6], &v[7], &v[8]) == 9 && v[0] > t0)
                fprintf(out, "%.9f,%.9f,%.9f\n", v[7] + 3.0, v[0] - t0 + 0.5, v[8] + 3.0);
        }
    fclose(tr);
    fclose(out);
}

static void test_compare(void)
{
    const char *file = scratch_file("test_study_measured.csv");
    const char *truth[] = {"segments.1.lambda=0.63", "drive.cycles=5", RIGID};
    make_measurement(file, truth, 4, 1.7);
    kc_measured m;
    char err[1024];
    CHECK(kc_measured_read(file, &m, err, sizeof err) == KC_OK && m.tail != NULL);
    kc_scene sc;
    const char *same[] = {"segments.1.lambda=0.63", RIGID};
    CHECK(kc_scene_load(&sc, PROTO, same, 3, err, sizeof err) == KC_OK);
    sc.def.measured_cycle_time = NAN; /* detect the period */
    kc_comparison c;
    CHECK(kc_compare(&sc, &m, 0.0, NULL, &c, err, sizeof err) == KC_OK);
    CHECK(!strcmp(c.period_source, "detected"));
    CHECK_REL(c.period, 6.8, 0.01);
    CHECK(c.n_cycles >= 3);
    CHECK_REL(c.gait_mean, c.sim_gait, 1e-3);
    CHECK(c.trajectory_rms < 0.05);
    kc_comparison_free(&c);
    /* another design: the comparison sees the difference */
    CHECK(kc_scene_load(&sc, PROTO, rigid, 2, err, sizeof err) == KC_OK);
    CHECK(kc_compare(&sc, &m, 6.8, NULL, &c, err, sizeof err) == KC_OK);
    CHECK(!strcmp(c.period_source, "--period"));
    CHECK(fabs(c.sim_gait - c.gait_mean) > 3.0 && c.trajectory_rms > 1.0);
    kc_comparison_free(&c);

    /* calibration: recover lambda_II from 0.6; mu does not show in this gait */
    kc_fit_result r;
    memset(&r, 0, sizeof r);
    r.n_free = 2;
    CHECK(kc_fit_parse("segments.1.lambda:0.58:0.7", &r.p[0], err, sizeof err) == KC_OK);
    CHECK(kc_fit_parse("pipe.mu:0.3:1.2", &r.p[1], err, sizeof err) == KC_OK);
    CHECK(kc_fit(PROTO, (const char *[]){"measured.cycle_time=6.8", RIGID}, 3, &m, 0.0, &r, err,
                 sizeof err) == KC_OK);
    CHECK_NEAR(r.p[0].value, 0.63, 1e-3);
    CHECK(r.p[0].identifiable && !r.p[1].identifiable);
    CHECK(r.ssr < 1e-3 * r.ssr0);
    kc_measured_free(&m);
    remove(file);

    /* malformed records: clear errors with the line */
    static const struct {
        const char *text, *want;
    } bad[] = {
        {"t_s,head\n0,1\n", ":1: missing column head_mm"},
        {"t_s,head_mm\n0,1\n1,abc\n", ":3: column head_mm (field 2): 'abc'"},
        {"t_s,head_mm\n0,1\n1,2\n1,3\n", ":4: column t_s: 1 is not after"},
        {"t_s,head_mm,tail_mm\n0,1,2\n1,2\n", ":3: 2 fields"},
        {"t_s,head_mm\n0,1\n", "at least 2"},
        {"", "empty"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof *bad; k++) {
        FILE *f = fopen(file, "w");
        fputs(bad[k].text, f);
        fclose(f);
        CHECK(kc_measured_read(file, &m, err, sizeof err) == KC_ESCENE);
        CHECK(strstr(err, file) && strstr(err, bad[k].want));
        if (!strstr(err, bad[k].want))
            fprintf(stderr, "  got: %s\n", err);
    }
    FILE *f = fopen(file, "w");
    fputs("t_s,head_mm\n0,0\n1,1\n2,2\n", f);
    fclose(f);
    CHECK(kc_measured_read(file, &m, err, sizeof err) == KC_OK);
    CHECK(kc_compare(&sc, &m, 0.0, NULL, &c, err, sizeof err) == KC_ESCENE && strstr(err, "shorter"));
    kc_comparison_free(&c);
    kc_measured_free(&m);
    remove(file);
    CHECK(kc_fit_parse("pipe.mu:2:1", &r.p[0], err, sizeof err) == KC_ESCENE);
    CHECK(kc_fit_parse("drive.cycles", &r.p[0], err, sizeof err) == KC_ESCENE);
}

/* Grid values are decimals (the text is the value), and the override list fails at its
 * capacity instead of dropping entries. */
static void test_grid_text_and_sets(void)
{
    char err[512], t[64];
    kc_grid g;
    CHECK(kc_grid_parse("segments.1.lambda=0.55:0.8:6", &g, err, sizeof err) == KC_OK);
    const char *want[] = {"0.55", "0.6", "0.65", "0.7", "0.75", "0.8"};
    for (int k = 0; k < 6; k++) {
        kc_grid_text(&g, k, t, sizeof t);
        CHECK(!strcmp(t, want[k]));
        CHECK(kc_grid_value(&g, k) == strtod(want[k], NULL)); /* 0.6, not 0.6000000000000001 */
    }
    CHECK(0.55 + (0.8 - 0.55) * 1 / 5 != 0.6); /* the unsnapped value is not the decimal */
    CHECK(kc_grid_parse("pipe.mu=0:1:11", &g, err, sizeof err) == KC_OK);
    kc_grid_text(&g, 3, t, sizeof t);
    CHECK(!strcmp(t, "0.3")); /* 3 * 0.1 = 0.30000000000000004 */
    CHECK(kc_grid_parse("pipe.mu=-0.1:0.2:4", &g, err, sizeof err) == KC_OK);
    kc_grid_text(&g, 1, t, sizeof t);
    CHECK(!strcmp(t, "0")); /* -0.1 + 0.1 on the grid's scale is 0 */
    /* a grid finer than the snapping: the computed value is kept, exactly */
    CHECK(kc_grid_parse("pipe.mu=0.1:0.10000000000000003:3", &g, err, sizeof err) == KC_OK);
    double x = 0.1 + (0.10000000000000003 - 0.1) * 1 / 2;
    CHECK(kc_grid_value(&g, 1) == x);

    static kc_sets s;
    kc_sets_init(&s);
    for (int k = 0; k < KC_MAX_SETS; k++)
        CHECK(kc_sets_add(&s, "path.step=0.1", err, sizeof err) == KC_OK);
    CHECK(s.n == KC_MAX_SETS);
    err[0] = '\0';
    CHECK(kc_sets_addf(&s, err, sizeof err, "drive.cycles=%d", 3) == KC_ESCENE);
    CHECK(strstr(err, "drive.cycles=3") && strstr(err, "at most 256"));
    CHECK(kc_sets_add(&s, "x=1", err, sizeof err) == KC_ESCENE && s.n == KC_MAX_SETS);
    kc_sets_init(&s);
    CHECK(kc_sets_addf(&s, err, sizeof err, "engine=%s", "ode") == KC_OK &&
          !strcmp(s.v[0], "engine=ode"));
}

/* text into file (binary: the bytes as given) */
static void write_file(const char *file, const char *text, size_t len)
{
    FILE *f = fopen(file, "wb");
    fwrite(text, 1, len, f);
    fclose(f);
}
#define WRITE(file, lit) write_file(file, lit, sizeof lit - 1)

/* The measured-record reader as a CSV reader (libcsv), against values written here. */
static void test_record_reader(void)
{
    const char *file = scratch_file("test_study_record.csv");
    kc_measured m;
    char err[1024];
    /* a UTF-8 BOM, CRLF, comments and blank lines between records, quoted fields (a comma, a
     * doubled quote and a line break inside an ignored column), columns in any order */
    WRITE(file, "\xEF\xBB\xBF# recorded at 10 fps\r\n"
                "note,head_mm,\"t_s\",tail_mm\r\n"
                "\r\n"
                "\"a, \"\"b\"\"\",1.5,0,-2\r\n"
                "# comment between samples\r\n"
                "\"two\nlines\",\" 2.5 \",0.1,-1\r\n"
                "x,3.5,0.2,0\r\n");
    CHECK(kc_measured_read(file, &m, err, sizeof err) == KC_OK);
    CHECK(m.n == 3 && m.tail != NULL);
    if (m.n == 3) {
        CHECK(m.t[0] == 0.0 && m.t[1] == 0.1 && m.t[2] == 0.2);
        CHECK(m.head[0] == 1.5 && m.head[1] == 2.5 && m.head[2] == 3.5);
        CHECK(m.tail[0] == -2.0 && m.tail[2] == 0.0);
    }
    CHECK(!strcmp(m.file, file));
    kc_measured_free(&m);

    /* more than 64 columns: the columns past the 64th are read */
    {
        static char buf[8192];
        size_t k = 0;
        for (int i = 0; i < 80; i++)
            k += (size_t)snprintf(buf + k, sizeof buf - k, "c%d,", i);
        k += (size_t)snprintf(buf + k, sizeof buf - k, "t_s,head_mm\n");
        for (int r = 0; r < 3; r++) {
            for (int i = 0; i < 80; i++)
                k += (size_t)snprintf(buf + k, sizeof buf - k, "%d,", i);
            k += (size_t)snprintf(buf + k, sizeof buf - k, "%d,%d\n", r, 10 * r);
        }
        write_file(file, buf, k);
        CHECK(kc_measured_read(file, &m, err, sizeof err) == KC_OK && m.n == 3 && !m.tail);
        if (m.n == 3)
            CHECK(m.t[2] == 2.0 && m.head[2] == 20.0);
        kc_measured_free(&m);
    }

    /* errors: the file, the line where the record starts, the column */
    static const struct {
        const char *text;
        size_t len;
        const char *want;
    } bad[] = {
#define B(lit, want) {lit, sizeof lit - 1, want}
        B("t_s,head_mm\n0,1\n\"x\ny\",2\n", ":3: column t_s (field 1): 'x?y' is not a finite number"),
        B("t_s,head_mm\n0,1\n1,2\"x\n", ":3: malformed CSV in field 2"),
        B("t_s,head_mm\n0,1\n1,\"2\n3,4\n", ":3: a quoted field is not closed"),
        B("t_s,head_mm,t_s\n0,1,2\n", ":1: column t_s appears twice (fields 1 and 3"),
        B("# only a comment\n\n", "no header row: only comments and blank lines"),
        B("\xFF\xFEt\0_\0s\0", "UTF-16"),
        B("t_s,head_mm\n0,1\n1,\0\n", ":3: a NUL byte"),
        B("\"t_s\",\"head_mm\"\n1,1\n\"1\",2\n", ":3: column t_s: 1 is not after"),
        B("t_s;head_mm\n0;1\n", ":1: missing column t_s"),
#undef B
    };
    for (size_t k = 0; k < sizeof bad / sizeof *bad; k++) {
        write_file(file, bad[k].text, bad[k].len);
        int st = kc_measured_read(file, &m, err, sizeof err);
        CHECK(st == KC_ESCENE && strstr(err, file) && strstr(err, bad[k].want));
        if (!strstr(err, bad[k].want))
            fprintf(stderr, "  record %zu: got: %s\n", k, err);
        CHECK(m.t == NULL && m.n == 0);
    }
    /* a line longer than KC_MEASURED_MAX_LINE */
    {
        size_t len = KC_MEASURED_MAX_LINE + 100;
        char *big = malloc(len);
        memcpy(big, "t_s,head_mm\n0,", 14);
        memset(big + 14, '1', len - 14);
        write_file(file, big, len);
        free(big);
        CHECK(kc_measured_read(file, &m, err, sizeof err) == KC_ESCENE &&
              strstr(err, ":2: line longer than"));
    }
    /* a directory */
    CHECK(kc_measured_read(KC_SRC("tests"), &m, err, sizeof err) == KC_ESCENE &&
          strstr(err, KC_SRC("tests") ": is a directory"));
    remove(file);
}

/* kc_compare refuses, before simulating, what it cannot do in bounded work. */
static void test_compare_limits(void)
{
    const char *file = scratch_file("test_study_limits.csv");
    kc_scene sc;
    kc_measured m;
    kc_comparison c;
    char err[1024];
    CHECK(kc_scene_load(&sc, PROTO, NULL, 0, err, sizeof err) == KC_OK);
    /* 7 s samples of the 6.7 s cycle: 0.957 samples per cycle, refused */
    FILE *f = fopen(file, "w");
    fprintf(f, "t_s,head_mm\n");
    for (int i = 0; i < 40; i++)
        fprintf(f, "%d,%d\n", 7 * i, 3 * i);
    fclose(f);
    CHECK(kc_measured_read(file, &m, err, sizeof err) == KC_OK);
    CHECK(kc_compare(&sc, &m, 0.0, NULL, &c, err, sizeof err) == KC_ESCENE &&
          strstr(err, "sampled every 7 s") && strstr(err, "measured.cycle_time"));
    kc_comparison_free(&c);
    /* ... and at exactly KC_COMPARE_MIN_SAMPLES_PER_CYCLE samples per cycle it is accepted */
    CHECK(kc_compare_check(&sc, &m, 7.0 * KC_COMPARE_MIN_SAMPLES_PER_CYCLE, err, sizeof err) ==
          KC_OK);
    CHECK(kc_compare_check(&sc, &m, 7.0 * KC_COMPARE_MIN_SAMPLES_PER_CYCLE * 0.99, err,
                           sizeof err) == KC_ESCENE && strstr(err, "samples per cycle"));
    kc_measured_free(&m);
    /* a 1e9 s record: the record is at fault (not the scene, not the memory) */
    WRITE(file, "t_s,head_mm\n0,0\n5e8,1\n1e9,2\n");
    CHECK(kc_measured_read(file, &m, err, sizeof err) == KC_OK);
    CHECK(kc_compare(&sc, &m, 0.0, NULL, &c, err, sizeof err) == KC_ESCENE &&
          strstr(err, file) == err && strstr(err, "sampled every 5e+08 s"));
    kc_comparison_free(&c);
    kc_measured_free(&m);
    /* 20000 s at 1 s, period 10 s: 2000 cycles, more than allowed, said before simulating */
    f = fopen(file, "w");
    fprintf(f, "t_s,head_mm\n");
    for (int i = 0; i <= 20000; i++)
        fprintf(f, "%d,%d\n", i, i);
    fclose(f);
    CHECK(kc_measured_read(file, &m, err, sizeof err) == KC_OK);
    CHECK(kc_compare(&sc, &m, 10.0, NULL, &c, err, sizeof err) == KC_ESCENE &&
          strstr(err, "holds 2000 cycles of 10 s (--period)") &&
          strstr(err, "at most 1000 cycles"));
    kc_comparison_free(&c);
    kc_measured_free(&m);
    /* 1e5 s at 0.5 s without a period: detection on a bounded window, then the cycle limit */
    f = fopen(file, "w");
    fprintf(f, "t_s,head_mm\n");
    for (int i = 0; i <= 200000; i++)
        fprintf(f, "%.1f,%.6f\n", 0.5 * i, 0.5 * i + 10.0 * sin(6.283185307179586 * 0.5 * i / 6.8));
    fclose(f);
    CHECK(kc_measured_read(file, &m, err, sizeof err) == KC_OK && m.n == 200001);
    sc.def.measured_cycle_time = NAN;
    double t0 = kc_wall_time();
    CHECK(kc_compare(&sc, &m, 0.0, NULL, &c, err, sizeof err) == KC_ESCENE &&
          strstr(err, "(detected)") && strstr(err, "at most 1000 cycles"));
    CHECK(kc_wall_time() - t0 < 10.0);
    kc_comparison_free(&c);
    kc_measured_free(&m);
    remove(file);

    /* fit: one key freed twice, however spelled */
    kc_fit_result r;
    memset(&r, 0, sizeof r);
    r.n_free = 2;
    CHECK(kc_fit_parse("segments.1.lambda", &r.p[0], err, sizeof err) == KC_OK);
    CHECK(kc_fit_parse("segments.01.lambda:0.55:0.7", &r.p[1], err, sizeof err) == KC_OK);
    CHECK(kc_fit(PROTO, NULL, 0, NULL, 0.0, &r, err, sizeof err) == KC_ESCENE &&
          strstr(err, "already free"));
}

static const check_case cases[] = {
    CHECK_CASE(test_grid_text_and_sets),
    CHECK_CASE(test_sweep_claims),
    CHECK_CASE(test_compare),
    CHECK_CASE(test_record_reader),
    CHECK_CASE(test_compare_limits),
};

static int setup(void)
{
    snprintf(scratch, sizeof scratch, "/tmp/kc_test_study.XXXXXX");
    if (!mkdtemp(scratch)) {
        perror("mkdtemp");
        return 1;
    }
    return 0;
}

static void teardown(void)
{
    rmdir(scratch);
}

int main(int argc, char **argv)
{
    return check_run(argc, argv, cases, CHECK_COUNT(cases), setup, teardown);
}
