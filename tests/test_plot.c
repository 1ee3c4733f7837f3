/* test_plot: the PLplot outputs of sim/plot.h, kc_plot_compare above all (its command is
 * written elsewhere): a complete PNG / SVG for each extension, errors for a bad extension, bad
 * data and an unwritable place, never a partial or temporary file left behind. Set
 * KC_TEST_PLOT_DIR to keep the plots in that directory. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "model/status.h"
#include "sim/io/plot.h"
#include "tests/check.h"

static char dir[512];

static const char *path_in(const char *name)
{
    return check_file_in(dir, name);
}

static long file_size(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 ? (long)st.st_size : -1;
}

/* 1 when the file starts with the PNG signature (png) or an XML declaration and holds <svg. */
static int has_format(const char *p, int png)
{
    FILE *f = fopen(p, "rb");
    if (!f)
        return 0;
    char buf[512] = {0};
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    if (png)
        return n >= 8 && !memcmp(buf, "\x89PNG\r\n\x1a\n", 8);
    return n >= 5 && !memcmp(buf, "<?xml", 5) && strstr(buf, "<svg") != NULL;
}

/* kc_plot_compare as crawl compare --plot calls it: the extension checked, the output opened
 * (KC_OUT_NAMED), drawn, committed or aborted. */
static int compare_plot(const char *file, const double *ts, const double *xs, int ns,
                        const double *tm, const double *xm, int nm, char *err, size_t n)
{
    if (kc_plot_check(file, err, n))
        return KC_EDOM;
    kc_out o;
    int st = kc_out_open(&o, "--plot", file, KC_OUT_NAMED, err, n);
    if (!st)
        st = kc_plot_compare(&o, ts, xs, ns, tm, xm, nm, err, n);
    if (!st)
        st = kc_out_commit(&o, err, n);
    else
        kc_out_abort(&o);
    return st;
}

/* Files in dir whose name contains ".tmp." (kc_out's temporary names). */
static int temporaries(void)
{
    DIR *d = opendir(dir);
    int k = 0;
    for (struct dirent *e; d && (e = readdir(d));)
        k += strstr(e->d_name, ".tmp.") != NULL;
    if (d)
        closedir(d);
    return k;
}

/* a simulated head advancing 36 mm per 6.8 s cycle against a "measured" 22 mm per 6.7 s,
 * sampled like a 10 Hz video, with one lost frame (NAN) */
enum { NS = 700, NM = 140 };
static double ts[NS], xs[NS], tm[NM], xm[NM];
static const char *keep; /* KC_TEST_PLOT_DIR */

static int setup(void)
{
    keep = getenv("KC_TEST_PLOT_DIR");
    if (keep && *keep) {
        snprintf(dir, sizeof dir, "%s", keep);
        mkdir(dir, 0777);
    } else {
        snprintf(dir, sizeof dir, "/tmp/kc_test_plot.XXXXXX");
        if (!mkdtemp(dir)) {
            perror("mkdtemp");
            return 1;
        }
    }
    for (int k = 0; k < NS; k++) {
        ts[k] = 0.1 * k;
        double c = ts[k] / 6.8, ph = c - floor(c);
        xs[k] = 36.0 * floor(c) + 36.0 * fmin(1.0, 2.0 * ph);
    }
    for (int k = 0; k < NM; k++) {
        tm[k] = 0.1 * 5 * k;
        double c = tm[k] / 6.7, ph = c - floor(c);
        xm[k] = 22.0 * floor(c) + 22.0 * fmin(1.0, 2.0 * ph) + 0.8 * sin(3.0 * k);
    }
    xm[40] = NAN;
    return 0;
}

static void test_formats(void)
{
    char err[512];
    const char *png = path_in("compare.png"), *svg = path_in("compare.svg");
    CHECK(compare_plot(png, ts, xs, NS, tm, xm, NM, err, sizeof err) == KC_OK);
    CHECK(file_size(png) > 1000 && has_format(png, 1));
    CHECK(compare_plot(svg, ts, xs, NS, tm, xm, NM, err, sizeof err) == KC_OK);
    CHECK(file_size(svg) > 1000 && has_format(svg, 0));
    /* upper-case extension; a second plot in the same process */
    const char *up = path_in("COMPARE.PNG");
    CHECK(compare_plot(up, ts, xs, NS, tm, xm, NM, err, sizeof err) == KC_OK);
    CHECK(has_format(up, 1));
    /* an existing plot is replaced */
    CHECK(compare_plot(png, ts, xs, NS / 2, tm, xm, NM / 2, err, sizeof err) == KC_OK);
    CHECK(has_format(png, 1));
}

/* bad extension: KC_EDOM naming the allowed ones, nothing written */
static void test_bad_extension(void)
{
    char err[512];
    const char *pdf = path_in("compare.pdf");
    err[0] = '\0';
    CHECK(compare_plot(pdf, ts, xs, NS, tm, xm, NM, err, sizeof err) == KC_EDOM);
    CHECK(strstr(err, ".png") && strstr(err, ".svg") && strstr(err, "compare.pdf"));
    CHECK(file_size(pdf) < 0);
    CHECK(kc_plot_check(path_in("noext"), err, sizeof err) == KC_EDOM);
    CHECK(kc_plot_check(path_in("x.png"), err, sizeof err) == KC_OK);
    CHECK(kc_plot_check(path_in("x.Svg"), err, sizeof err) == KC_OK);
}

/* no finite point in a series: KC_EDOM, nothing written */
static void test_no_finite_point(void)
{
    char err[512];
    double nan2[2] = {NAN, NAN};
    const char *bad = path_in("bad.png");
    CHECK(compare_plot(bad, ts, xs, NS, nan2, nan2, 2, err, sizeof err) == KC_EDOM);
    CHECK(strstr(err, "measured") != NULL);
    CHECK(compare_plot(bad, ts, xs, 0, tm, xm, NM, err, sizeof err) == KC_EDOM);
    CHECK(strstr(err, "simulated") != NULL);
    CHECK(file_size(bad) < 0);
}

/* unwritable place: KC_EIO naming the file */
static void test_unwritable(void)
{
    char err[512];
    err[0] = '\0';
    CHECK(compare_plot("/nonexistent_dir/x.png", ts, xs, NS, tm, xm, NM, err, sizeof err) ==
          KC_EIO);
    CHECK(strstr(err, "/nonexistent_dir/x.png") != NULL);
    /* onto a directory: the rename fails, the temporary file is removed */
    const char *sub = path_in("adir.png");
    mkdir(sub, 0777);
    CHECK(compare_plot(sub, ts, xs, NS, tm, xm, NM, err, sizeof err) == KC_EIO);
    rmdir(sub);
}

/* after the cases that ran: no temporary file left; the plots removed unless kept */
static void teardown(void)
{
    CHECK(temporaries() == 0);
    if (!(keep && *keep)) {
        remove(path_in("compare.png"));
        remove(path_in("compare.svg"));
        remove(path_in("COMPARE.PNG"));
        rmdir(dir);
    }
}

static const check_case cases[] = {
    CHECK_CASE(test_formats),
    CHECK_CASE(test_bad_extension),
    CHECK_CASE(test_no_finite_point),
    CHECK_CASE(test_unwritable),
};

int main(int argc, char **argv)
{
    return check_run(argc, argv, cases, CHECK_COUNT(cases), setup, teardown);
}
