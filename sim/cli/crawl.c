/* crawl: the command-line front end. A thin layer: scene -> model -> report. */
#define _POSIX_C_SOURCE 200809L
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "model/cycle.h"
#include "sim/io/report.h"
#include "sim/io/runs.h"
#include "sim/engine/engine.h"
#include "sim/io/scene.h"
#include "sim/study/fit.h"
#include "sim/study/study_report.h"
#include "sim/engine/limits.h"
#include "sim/engine/paths.h"
#include "sim/engine/schema.h"
#include "sim/study/sweep.h"
#include "sim/cli/plot_module.h"
#include "sim/cli/sweep_mpi.h"

/* Exit statuses: the one place they are defined (README and --help quote this table). */
#define KC_EXIT_TABLE(X)                                                                           \
    X(EXIT_OK, 0, "success")                                                                       \
    X(EXIT_SOLVER, 1, "the solver or an output file failed (message on stderr)")                  \
    X(EXIT_USAGE, 2, "bad command line or invalid scene (message names file, line and key)")

enum {
#define KC_EXIT_ENUM(name, code, text) name = code,
    KC_EXIT_TABLE(KC_EXIT_ENUM)
#undef KC_EXIT_ENUM
};

#define KC_STR2(x) #x
#define KC_STR(x) KC_STR2(x)

static void usage(FILE *f)
{
    fputs("usage:\n"
          "  crawl path SCENE [--set KEY=VALUE]... [--json] [--csv FILE] [--landscape FILE]\n"
          "             [--plot FILE.png|FILE.svg]\n"
          "      Equilibrium paths of the scene's segments in series: exact jump locations,\n"
          "      and for two segments the actuation cycle. Prints a summary, or one JSON\n"
          "      document with --json. --csv writes the sampled paths (or, with\n"
          "      analysis = \"segment\", the energy/force curves of each segment);\n"
          "      --landscape writes E_t(l_t, l_I) for two segments. --plot draws the\n"
          "      landscape with both paths (paper fig. 3b) and the anchor radii (fig. 5c).\n"
          "  crawl run SCENE [--cycles N] [--set KEY=VALUE]... [--json] [--trace FILE]\n"
          "            [--cycles-csv FILE] [--plot FILE.png|FILE.svg]\n"
          "      The robot crawling in the pipe for drive.cycles cycles: gait, speed and slip\n"
          "      per anchor, beside the scene's measured values. --trace writes every time\n"
          "      step, --cycles-csv one row per cycle. engine = \"ode\" (contacts and\n"
          "      friction) or \"analytic\" (the ideal gait). --plot draws head and tail\n"
          "      against time with the phases shaded (fig. 6b).\n"
          "  crawl sweep SCENE --grid KEY=START:STOP:COUNT... [--set KEY=VALUE]...\n"
          "              [--engine analytic|ode] [--csv FILE|-] [--json] [--plot FILE]\n"
          "      The scene over the cartesian grid of the keys (first grid slowest): per\n"
          "      point the jumps, cycle class, stroke, cut-offs, ideal gait and (ode) gait and\n"
          "      slip; failed points keep their error. Parallel (OpenMP) with analytic.\n"
          "      --plot (one or two grids) maps the gait over the keys (fig. 6d).\n"
          "  crawl compare SCENE --measured FILE.csv [--period S] [--set KEY=VALUE]... [--json]\n"
          "                [--plot FILE.png|FILE.svg]\n"
          "      A measured head position against time (CSV: t_s, head_mm[, tail_mm]) split\n"
          "      into cycles beside the simulation: gait, speed, cycle time, per-cycle gaits\n"
          "      and the RMS trajectory error.\n"
          "  crawl fit SCENE --free KEY[:LO:HI]... [--measured FILE.csv] [--period S]\n"
          "            [--set KEY=VALUE]... [--out FITTED.cfg] [--json]\n"
          "      Fit scene keys to the measured record (or to the scene's measured values)\n"
          "      by GSL nonlinear least squares; reports identifiability, writes the scene.\n"
          "  crawl schema [--markdown]\n"
          "      Every scene key with type, unit, default and allowed range.\n"
          "  crawl --help\n\n"
          "--set KEY=VALUE overrides one scene key; KEY is a dotted path, list entries are\n"
          "0-based (segments.0.lambda=0.7, path.step=0.01, analysis=segment).\n"
          "Units: lengths mm, angles rad, forces N, energies N mm, stiffness N/mm.\n"
          "At most " KC_STR(KC_MAX_SETS) " overrides per scene: the --set options with --cycles, a sweep point's\n"
          "engine and grid values, the fitted values (more: exit 2).\n\n"
          "Outputs (--csv, --landscape, --trace, --cycles-csv, --plot, --out) are all opened\n"
          "before the work starts and moved into place together once the command succeeded\n"
          "(a failure leaves none of them; a sweep whose every point failed writes them and\n"
          "exits 1). A regular file is written beside itself and\n"
          "renamed (a symbolic link is followed and stays); a device or FIFO is written in\n"
          "place; '-' is standard output (crawl sweep --csv only). An output that is an input\n"
          "(the scene, --measured) or another output of the same command is refused (exit 2).\n\n"
          "exit status:\n",
          f);
#define KC_EXIT_HELP(name, code, text) fprintf(f, "  %d  %s\n", code, text);
    KC_EXIT_TABLE(KC_EXIT_HELP)
#undef KC_EXIT_HELP
}


/* One JSON document on stdout (the document is freed). */
static void print_json(json_t *doc)
{
    json_dumpf(doc, stdout, JSON_INDENT(2) | JSON_REAL_PRECISION(15));
    fputc('\n', stdout);
    json_decref(doc);
}

/* Options of the commands; each command accepts the ones named in its `allowed`. */
typedef struct {
    const char *cmd, *scene, *csv, *landscape, *trace, *cycles_csv, *cycles, *engine;
    const char *measured, *period, *out, *plot;
    const char *grids[KC_SWEEP_MAX_GRIDS], *frees[KC_FIT_MAX_FREE];
    kc_sets sets; /* --set options, then what the command adds (--cycles) */
    int n_grids, n_frees, json;
} cmd_args;

static int parse_args(const char *cmd, const char *allowed, int argc, char **argv, cmd_args *a)
{
    memset(a, 0, sizeof *a);
    kc_sets_init(&a->sets);
    a->cmd = cmd;
    for (int i = 0; i < argc; i++) {
        const char *s = argv[i];
        int more = i + 1 < argc, known = s[0] == '-' && strstr(allowed, s) != NULL;
        const char **value = NULL;
        if (known && !strcmp(s, "--json")) {
            a->json = 1;
            continue;
        }
        if (known && !strcmp(s, "--set") && more) {
            char err[512];
            if (kc_sets_add(&a->sets, argv[++i], err, sizeof err)) {
                fprintf(stderr, "crawl %s: --set %s\n", cmd, err);
                return -1;
            }
            continue;
        }
        if (known && !strcmp(s, "--grid") && more) {
            if (a->n_grids == KC_SWEEP_MAX_GRIDS) {
                fprintf(stderr, "crawl: too many --grid options (at most %d)\n", KC_SWEEP_MAX_GRIDS);
                return -1;
            }
            a->grids[a->n_grids++] = argv[++i];
            continue;
        }
        if (known && !strcmp(s, "--free") && more) {
            if (a->n_frees == KC_FIT_MAX_FREE) {
                fprintf(stderr, "crawl: too many --free options (at most %d)\n", KC_FIT_MAX_FREE);
                return -1;
            }
            a->frees[a->n_frees++] = argv[++i];
            continue;
        }
        if (known && more)
            value = !strcmp(s, "--csv")          ? &a->csv
                    : !strcmp(s, "--measured")   ? &a->measured
                    : !strcmp(s, "--period")     ? &a->period
                    : !strcmp(s, "--out")        ? &a->out
                    : !strcmp(s, "--engine")     ? &a->engine
                    : !strcmp(s, "--landscape")  ? &a->landscape
                    : !strcmp(s, "--trace")      ? &a->trace
                    : !strcmp(s, "--cycles-csv") ? &a->cycles_csv
                    : !strcmp(s, "--cycles")     ? &a->cycles
                    : !strcmp(s, "--plot")       ? &a->plot
                                                 : NULL;
        if (value) {
            *value = argv[++i];
        } else if (s[0] == '-' || a->scene) {
            fprintf(stderr, "crawl %s: unexpected argument '%s'%s\n", cmd, s,
                    known && !more ? " (missing value)" : "");
            return -1;
        } else {
            a->scene = s;
        }
    }
    if (!a->scene) {
        fprintf(stderr, "crawl %s: missing SCENE\n", cmd);
        return -1;
    }
    return 0;
}

/* The files of the running command (sim/report.h): every output is opened before the work
 * starts and committed together once everything succeeded; run() aborts whatever is left. */
static kc_io io;

/* Open one output (NULL name: none). 0, or the exit status after the message. */
static int open_output(const char *opt, const char *name, int flags, kc_out **o)
{
    char err[KC_OUT_PATH + 512];
    int st = kc_io_output(&io, opt, name, flags, o, err, sizeof err);
    if (st == KC_OK)
        return EXIT_OK;
    fprintf(stderr, "crawl: %s\n", err);
    return st == KC_EIO ? EXIT_SOLVER : EXIT_USAGE;
}

/* The plot module (sim/cli/plot_module.h), loaded by the first --plot: plot_check. */
static const kc_plot_module *plots;

/* --plot FILE: load the plot module and check FILE's extension. 0, or the exit status after
 * the message (PREFIX: "crawl" or "crawl COMMAND"). */
static int plot_check(const char *prefix, const char *file)
{
    char err[16384];
    if (!file)
        return EXIT_OK;
    if (!plots && !(plots = kc_plot_module_load(err, sizeof err))) {
        fprintf(stderr, "%s: --plot %s: %s\n", prefix, file, err);
        return EXIT_SOLVER;
    }
    if (plots->check(file, err, sizeof err)) {
        fprintf(stderr, "%s: --plot %s\n", prefix, err);
        return EXIT_USAGE;
    }
    return EXIT_OK;
}

/* Move every output into place; 0, or EXIT_SOLVER after the message (nothing was moved). */
static int commit_outputs(void)
{
    char err[KC_OUT_PATH + 512];
    if (kc_io_commit(&io, err, sizeof err) == KC_OK)
        return EXIT_OK;
    fprintf(stderr, "crawl: %s\n", err);
    return EXIT_SOLVER;
}

static int cmd_path(int argc, char **argv)
{
    static cmd_args a;
    if (parse_args("path", "--json --set --csv --landscape --plot", argc, argv, &a)) {
        usage(stderr);
        return EXIT_USAGE;
    }
    static kc_scene sc;
    char err[KC_ERROR_TEXT + 1200];
    kc_error e;
    if (kc_scene_load(&sc, a.scene, a.sets.v, a.sets.n, err, sizeof err) != KC_OK) {
        fprintf(stderr, "crawl: %s\n", err);
        return EXIT_USAGE;
    }
    int n = sc.def.n_segments, want_path = sc.def.analysis == KC_ANALYSIS_PATH;
    static kc_paths p;
    if (kc_paths_segments(&sc.def, &p, &e)) {
        kc_scene_error(&sc, &e, err, sizeof err);
        fprintf(stderr, "crawl: %s\n", err);
        return EXIT_USAGE;
    }
    const kc_segment *seg = p.seg;
    for (int i = 0; !want_path && a.csv && i < n; i++) { /* the segment curves of --csv */
        char what[64];
        snprintf(what, sizeof what, "for segment %d", i);
        if (kc_limit_path(&sc.def, seg[i].hi - seg[i].lo, what, &e)) {
            kc_scene_error(&sc, &e, err, sizeof err);
            fprintf(stderr, "crawl: %s\n", err);
            return EXIT_USAGE;
        }
    }
    if (a.landscape && (!want_path || n != 2)) {
        fprintf(stderr, "crawl: --landscape needs analysis = \"path\" and exactly 2 segments\n");
        return EXIT_USAGE;
    }
    int plot_st = plot_check("crawl", a.plot);
    if (plot_st)
        return plot_st;
    if (a.plot && (!want_path || n != 2)) {
        fprintf(stderr, "crawl: --plot needs analysis = \"path\" and exactly 2 segments\n");
        return EXIT_USAGE;
    }
    kc_out *csv, *land, *plot;
    kc_io_input(&io, "the scene", a.scene);
    int rc = open_output("--csv", a.csv, 0, &csv);
    if (!rc)
        rc = open_output("--landscape", a.landscape, 0, &land);
    if (!rc)
        rc = open_output("--plot", a.plot, KC_OUT_NAMED, &plot);
    if (rc)
        return rc;
    /* the paths are sampled every path.step only for the CSV and the plot; otherwise event
     * to event */
    int st = kc_paths_run(&sc.def, a.csv || a.plot ? sc.def.path_step : 0.0, &p, &e);
    static kc_report r;
    r = kc_report_of(&sc, &p);
    if (!p.anchors && p.no_anchors.status) { /* the paths stand on their own, without radii */
        kc_scene_error(&sc, &p.no_anchors, err, sizeof err);
        fprintf(stderr, "crawl: note: no anchor radii: %s\n", err);
    }
    if (st) {
        kc_scene_error(&sc, &e, err, sizeof err);
        fprintf(stderr, "crawl: %s\n", err);
        rc = st == KC_ESCENE ? EXIT_USAGE : EXIT_SOLVER;
    } else if (p.status) { /* identical segments: the paths branch symmetrically */
        fprintf(stderr, "crawl: %s: identical segments (cycle class \"degenerate\"): the "
                        "equilibrium paths bifurcate symmetrically; reported up to where "
                        "tracing stopped (%s)\n",
                sc.file, kc_strerror(p.status));
    }
    double t_out = kc_wall_time();
    if (!rc && csv) {
        if (want_path)
            kc_write_path_csv(&r, csv->f);
        else
            kc_write_segment_csv(&r, csv->f);
        kc_stage_ran(&r.stages, "csv", kc_wall_time() - t_out);
    }
    t_out = kc_wall_time();
    if (!rc && land && kc_write_landscape_csv(&r, &p.chain, land->f, err, sizeof err)) {
        fprintf(stderr, "crawl: %s\n", err);
        rc = EXIT_SOLVER;
    }
    if (land)
        kc_stage_ran(&r.stages, "landscape", kc_wall_time() - t_out);
    else if (want_path && n == 2)
        kc_stage_skipped(&r.stages, "landscape", "no --landscape");
    t_out = kc_wall_time();
    if (!rc && plot && plots->path(&r, &p.chain, plot, err, sizeof err)) {
        fprintf(stderr, "crawl: %s\n", err);
        rc = EXIT_SOLVER;
    }
    if (plot)
        kc_stage_ran(&r.stages, "plot", kc_wall_time() - t_out);
    if (!rc)
        rc = commit_outputs();
    if (!rc) {
        if (a.json) {
            print_json(kc_report_json(&r));
        } else {
            kc_report_text(&r, stdout);
        }
    }
    kc_paths_free(&p);
    return rc;
}

static int cmd_run(int argc, char **argv)
{
    static cmd_args a;
    if (parse_args("run", "--json --set --cycles --trace --cycles-csv --plot", argc, argv, &a)) {
        usage(stderr);
        return EXIT_USAGE;
    }
    char err[KC_OUT_PATH + 512];
    /* --cycles N is --set drive.cycles=N, validated by the schema */
    if (a.cycles && kc_sets_addf(&a.sets, err, sizeof err, "drive.cycles=%s", a.cycles)) {
        fprintf(stderr, "crawl run: --cycles %s\n", err);
        return EXIT_USAGE;
    }
    static kc_scene sc;
    if (kc_scene_load(&sc, a.scene, a.sets.v, a.sets.n, err, sizeof err) != KC_OK) {
        fprintf(stderr, "crawl: %s\n", err);
        return EXIT_USAGE;
    }
    if (sc.def.engine == KC_ENGINE_ODE && isnan(sc.def.pipe_radius))
        fprintf(stderr, "crawl: %s: no pipe.radius: nothing can touch, the analytic engine "
                        "runs (ODE is not started)\n", sc.file);
    int plot_st = plot_check("crawl", a.plot);
    if (plot_st)
        return plot_st;
    /* --plot: the head and tail positions of every step, collected during the run */
    kc_out *trace, *cycles_csv, *plot;
    kc_io_input(&io, "the scene", a.scene);
    int rc = open_output("--trace", a.trace, 0, &trace);
    if (!rc)
        rc = open_output("--cycles-csv", a.cycles_csv, 0, &cycles_csv);
    if (!rc)
        rc = open_output("--plot", a.plot, KC_OUT_NAMED, &plot);
    if (rc)
        return rc;
    kc_run_result r;
    static kc_trace steps;
    int st = kc_scene_run(&sc, NULL, trace ? trace->f : NULL, plot ? &steps : NULL, &r, err,
                          sizeof err);
    if (st) {
        kc_trace_free(&steps);
        fprintf(stderr, "crawl: %s\n", err);
        kc_run_free(&r);
        return st == KC_ESCENE ? EXIT_USAGE : EXIT_SOLVER;
    }
    if (cycles_csv)
        kc_write_cycles_csv(&sc, &r, cycles_csv->f);
    if (plot) {
        double t_plot = kc_wall_time();
        if (plots->run(&sc, &r, &steps, plot, err, sizeof err)) {
            fprintf(stderr, "crawl: %s\n", err);
            rc = EXIT_SOLVER;
        }
        kc_stage_ran(&r.stages, "plot", kc_wall_time() - t_plot);
    }
    kc_trace_free(&steps);
    if (!rc)
        rc = commit_outputs();
    if (!rc) {
        if (a.json) {
            print_json(kc_run_json(&sc, &r));
        } else {
            kc_run_text(&sc, &r, stdout);
        }
    }
    kc_run_free(&r);
    return rc;
}

static int cmd_sweep(int argc, char **argv)
{
    static cmd_args a;
    if (parse_args("sweep", "--json --set --grid --engine --csv --plot", argc, argv, &a)) {
        usage(stderr);
        return EXIT_USAGE;
    }
    const char *engine = a.engine ? a.engine : "analytic";
    if (strcmp(engine, "analytic") && strcmp(engine, "ode")) {
        fprintf(stderr, "crawl sweep: --engine %s: expected analytic or ode\n", engine);
        return EXIT_USAGE;
    }
    if (a.n_grids == 0) {
        fprintf(stderr, "crawl sweep: at least one --grid KEY=START:STOP:COUNT\n");
        return EXIT_USAGE;
    }
    kc_grid g[KC_SWEEP_MAX_GRIDS];
    char err[KC_OUT_PATH + 512];
    for (int k = 0; k < a.n_grids; k++)
        if (kc_grid_parse(a.grids[k], &g[k], err, sizeof err)) {
            fprintf(stderr, "crawl: %s\n", err);
            return EXIT_USAGE;
        }
    double np = 1;
    for (int k = 0; k < a.n_grids; k++)
        np *= g[k].count;
    if (np > KC_SWEEP_MAX_POINTS) {
        fprintf(stderr, "crawl sweep: %.0f points (allowed: at most %d)\n", np, KC_SWEEP_MAX_POINTS);
        return EXIT_USAGE;
    }
    int plot_st = plot_check("crawl sweep", a.plot);
    if (plot_st)
        return plot_st;
    if (a.plot && a.n_grids > 2) {
        fprintf(stderr, "crawl sweep: --plot needs one or two --grid keys (got %d)\n", a.n_grids);
        return EXIT_USAGE;
    }
    static kc_scene sc;
    if (kc_scene_load(&sc, a.scene, a.sets.v, a.sets.n, err, sizeof err) != KC_OK) {
        fprintf(stderr, "crawl: %s\n", err);
        return EXIT_USAGE;
    }
    /* under mpirun rank 0 alone writes (sim/sweep_mpi.h): it opens the outputs, and every rank
     * stops when that failed */
    kc_out *csv = NULL, *plot = NULL;
    int rc = EXIT_OK;
    if (kc_sweep_mpi_rank() == 0) {
        kc_io_input(&io, "the scene", a.scene);
        rc = open_output("--csv", a.csv, KC_OUT_STDOUT_OK, &csv);
        if (!rc)
            rc = open_output("--plot", a.plot, KC_OUT_NAMED, &plot);
    }
    if ((rc = kc_sweep_mpi_agree(rc)))
        return rc;
    long n = kc_sweep_points(g, a.n_grids);
    kc_sweep_row *rows = calloc((size_t)n, sizeof *rows);
    if (!rows) {
        fprintf(stderr, "crawl sweep: out of memory for %ld points\n", n);
        return EXIT_SOLVER;
    }
    double t0 = kc_wall_time();
    int st = kc_sweep_mpi_run(a.scene, a.sets.v, a.sets.n, g, a.n_grids, engine, rows,
                              isatty(fileno(stderr)) ? stderr : NULL, err, sizeof err);
    double secs = kc_wall_time() - t0;
    rc = st ? EXIT_USAGE : EXIT_OK;
    if (kc_sweep_mpi_rank() != 0) {
        free(rows);
        return rc;
    }
    if (st)
        fprintf(stderr, "crawl: %s\n", err);
    if (!rc && csv)
        kc_sweep_csv(csv->f, g, a.n_grids, rows, n, sc.def.n_segments);
    if (!rc && plot && plots->sweep(&sc, g, a.n_grids, rows, n, engine, plot, err, sizeof err)) {
        fprintf(stderr, "crawl: %s\n", err);
        rc = EXIT_SOLVER;
    }
    long failed = 0, first = -1;
    for (long k = 0; k < n; k++)
        if (rows[k].status != KC_OK) {
            failed++;
            first = first < 0 ? k : first;
        }
    if (!rc)
        rc = commit_outputs();
    if (!rc && a.json) {
        json_t *doc = json_pack("{s:s, s:s, s:I, s:I, s:f}", "scene", sc.file, "engine", engine,
                                "points", (json_int_t)n, "failed", (json_int_t)failed, "seconds",
                                secs);
        json_t *grid = json_array();
        for (int k = 0; k < a.n_grids; k++)
            json_array_append_new(grid, json_pack("{s:s, s:f, s:f, s:i}", "key", g[k].key, "start",
                                                  g[k].start, "stop", g[k].stop, "count",
                                                  g[k].count));
        json_object_set_new(doc, "grid", grid);
        print_json(doc);
    } else if (!rc && !a.csv)
        printf("kresling-crawl sweep: %s, engine %s, %ld points (%ld failed) in %.3f s\n", sc.file,
               engine, n, failed, secs);
    if (!rc && failed == n) { /* the outputs say why each point failed; the sweep failed */
        fprintf(stderr, "crawl sweep: all %ld points failed (the first: %s)\n", n,
                rows[first].error);
        rc = EXIT_SOLVER;
    }
    free(rows);
    return rc;
}

/* --period SECONDS: > 0 and finite, else -1 (message printed). 0 when not given. */
static double period_arg(const char *cmd, const char *s)
{
    if (!s)
        return 0.0;
    char *end;
    double v = strtod(s, &end);
    if (end == s || *end || !isfinite(v) || !(v > 0)) {
        fprintf(stderr, "crawl %s: --period %s: expected a time in s > 0\n", cmd, s);
        return -1.0;
    }
    return v;
}

static int cmd_compare(int argc, char **argv)
{
    static cmd_args a;
    if (parse_args("compare", "--json --set --measured --period --plot", argc, argv, &a)) {
        usage(stderr);
        return EXIT_USAGE;
    }
    double period = period_arg("compare", a.period);
    if (period < 0)
        return EXIT_USAGE;
    if (!a.measured) {
        fprintf(stderr, "crawl compare: --measured FILE.csv is required\n");
        return EXIT_USAGE;
    }
    char err[1024];
    int plot_st = plot_check("crawl", a.plot);
    if (plot_st)
        return plot_st;
    static kc_scene sc;
    if (kc_scene_load(&sc, a.scene, a.sets.v, a.sets.n, err, sizeof err) != KC_OK) {
        fprintf(stderr, "crawl: %s\n", err);
        return EXIT_USAGE;
    }
    kc_out *plot;
    kc_io_input(&io, "the scene", a.scene);
    kc_io_input(&io, "the record --measured", a.measured);
    int rc = open_output("--plot", a.plot, KC_OUT_NAMED, &plot);
    if (rc)
        return rc;
    kc_measured m;
    if (kc_measured_read(a.measured, &m, err, sizeof err)) {
        fprintf(stderr, "crawl: %s\n", err);
        return EXIT_USAGE;
    }
    kc_comparison c;
    int st = kc_compare(&sc, &m, period, NULL, &c, err, sizeof err);
    if (st) {
        fprintf(stderr, "crawl: %s\n", err); /* err names the record or the scene */
        kc_measured_free(&m);
        kc_comparison_free(&c);
        return st == KC_ESCENE ? EXIT_USAGE : EXIT_SOLVER;
    }
    if (plot) {
        kc_aligned al;
        if (kc_comparison_align(&m, &c, &al) ||
            plots->compare(plot, c.sim.t, al.x_sim, (int)c.sim.n, al.t, al.x, m.n, err,
                            sizeof err)) {
            fprintf(stderr, "crawl: %s\n", al.t ? err : "out of memory");
            rc = EXIT_SOLVER;
        }
        kc_aligned_free(&al);
    }
    if (!rc)
        rc = commit_outputs();
    if (!rc && a.json)
        print_json(kc_compare_json(&sc, a.measured, &m, &c));
    else if (!rc)
        kc_compare_text(&sc, a.measured, &m, &c, stdout);
    kc_measured_free(&m);
    kc_comparison_free(&c);
    return rc;
}

static int cmd_fit(int argc, char **argv)
{
    static cmd_args a;
    if (parse_args("fit", "--json --set --measured --period --free --out", argc, argv, &a)) {
        usage(stderr);
        return EXIT_USAGE;
    }
    double period = period_arg("fit", a.period);
    if (period < 0)
        return EXIT_USAGE;
    if (a.n_frees == 0) {
        fprintf(stderr, "crawl fit: at least one --free KEY[:LO:HI]\n");
        return EXIT_USAGE;
    }
    static kc_fit_result r;
    char err[KC_OUT_PATH + 512];
    memset(&r, 0, sizeof r);
    r.n_free = a.n_frees;
    for (int i = 0; i < a.n_frees; i++)
        if (kc_fit_parse(a.frees[i], &r.p[i], err, sizeof err)) {
            fprintf(stderr, "crawl: %s\n", err);
            return EXIT_USAGE;
        }
    kc_out *out; /* the scene with the fitted values */
    kc_io_input(&io, "the scene", a.scene);
    kc_io_input(&io, "the record --measured", a.measured);
    int rc = open_output("--out", a.out, 0, &out);
    if (rc)
        return rc;
    kc_measured m;
    if (a.measured && kc_measured_read(a.measured, &m, err, sizeof err)) {
        fprintf(stderr, "crawl: %s\n", err);
        return EXIT_USAGE;
    }
    int st = kc_fit(a.scene, a.sets.v, a.sets.n, a.measured ? &m : NULL, period, &r, err,
                    sizeof err);
    if (a.measured)
        kc_measured_free(&m);
    if (st) {
        fprintf(stderr, "crawl: %s\n", err);
        return st == KC_ESCENE ? EXIT_USAGE : EXIT_SOLVER;
    }
    if (out) {
        /* only the identifiable keys are written: a key the residuals do not decide keeps
         * the scene's value (the fit may have left it anywhere in its bounds) */
        static kc_sets fitted;
        static kc_fit_result id;
        id = r;
        id.n_free = 0;
        for (int i = 0; i < r.n_free; i++)
            if (r.p[i].identifiable)
                id.p[id.n_free++] = r.p[i];
        if (kc_fit_sets(a.sets.v, a.sets.n, &id, NULL, &fitted, err, sizeof err) ||
            kc_scene_write(a.scene, fitted.v, fitted.n, out->f, err, sizeof err)) {
            fprintf(stderr, "crawl: --out %s: %s\n", a.out, err);
            rc = EXIT_SOLVER;
        }
        if (!rc)
            rc = commit_outputs();
    }
    const char *target = a.measured ? a.measured : NULL, *written = a.out && !rc ? a.out : NULL;
    if (a.json)
        print_json(kc_fit_json(a.scene, target, &r, written));
    else
        kc_fit_text(a.scene, target, &r, written, stdout);
    return rc;
}

static int run(int argc, char **argv)
{
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") ||
        !strcmp(argv[1], "help")) {
        usage(argc < 2 ? stderr : stdout);
        if (argc >= 2) {
            fputs("\nscene keys:\n", stdout);
            kc_schema_print_text(stdout);
        }
        return argc < 2 ? EXIT_USAGE : EXIT_OK;
    }
    if (!strcmp(argv[1], "path"))
        return cmd_path(argc - 2, argv + 2);
    if (!strcmp(argv[1], "run"))
        return cmd_run(argc - 2, argv + 2);
    if (!strcmp(argv[1], "sweep"))
        return kc_sweep_mpi_main(cmd_sweep, argc, argv, EXIT_SOLVER);
    if (!strcmp(argv[1], "compare"))
        return cmd_compare(argc - 2, argv + 2);
    if (!strcmp(argv[1], "fit"))
        return cmd_fit(argc - 2, argv + 2);
    if (!strcmp(argv[1], "schema")) {
        int md = argc > 2 && !strcmp(argv[2], "--markdown");
        if (argc > 2 + md) {
            fprintf(stderr, "crawl schema: unexpected argument '%s'\n", argv[2 + md]);
            usage(stderr);
            return EXIT_USAGE;
        }
        if (md)
            kc_schema_print_markdown(stdout);
        else
            kc_schema_print_text(stdout);
        return EXIT_OK;
    }
    fprintf(stderr, "crawl: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return EXIT_USAGE;
}

int main(int argc, char **argv)
{
    kc_io_init(&io);
    int rc = run(argc, argv);
    kc_io_abort(&io); /* the outputs of a command that failed: removed */
    /* a summary or JSON document that did not reach stdout (disk full, closed pipe) is a
     * failed output */
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fprintf(stderr, "crawl: standard output: write failed\n");
        if (rc == EXIT_OK)
            rc = EXIT_SOLVER;
    }
    return rc;
}
