/* crawl: the command-line front end. A thin layer: scene -> model -> report. */
#define _POSIX_C_SOURCE 200809L
#include <jansson.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "model/cycle.h"
#include "sim/io/replay.h"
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
#include "sim/io/provenance.h"
#include "sim/cli/sweep_mpi.h"

/* Exit statuses: the one place they are defined (README and --help quote this table). */
#define KC_EXIT_TABLE(X)                                                                           \
    X(EXIT_OK, 0, "success")                                                                       \
    X(EXIT_SOLVER, 1, "the solver or an output file failed, or the plot module or crawl-mpi is "  \
                      "missing (message on stderr)")                                             \
    X(EXIT_USAGE, 2, "bad command line or invalid scene (message names file, line and key)")

enum {
#define KC_EXIT_ENUM(name, code, text) name = code,
    KC_EXIT_TABLE(KC_EXIT_ENUM)
#undef KC_EXIT_ENUM
};

#define KC_STR2(x) #x
#define KC_STR(x) KC_STR2(x)

/* The options: the one place each is described. A command lists the ones it accepts in its
 * row of `commands` below; usage, per-command --help and the parser all read these tables. */
enum { O_JSON, O_SET, O_CSV, O_LANDSCAPE, O_TRACE, O_CYCLES_CSV, O_CYCLES, O_ENGINE, O_GRID,
       O_MEASURED, O_PERIOD, O_FREE, O_OUT, O_PLOT, O_ANIMATE, O_FRAME, N_OPTS };
typedef struct {
    const char *name, *arg; /* arg NULL: a flag */
    int output;             /* an output file: '-' is standard output (but --plot) */
    const char *help;
} opt_doc;
static const opt_doc opts[N_OPTS] = {
    [O_JSON] = {"--json", NULL, 0, "one JSON document on standard output (with provenance)"},
    [O_SET] = {"--set", "KEY=VALUE", 0, "override one scene key (see below)"},
    [O_CSV] = {"--csv", "FILE|-", 1, "the command's table as CSV"},
    [O_LANDSCAPE] = {"--landscape", "FILE|-", 1, "E_t(l_t, l_I) on the landscape grid, CSV"},
    [O_TRACE] = {"--trace", "FILE|-", 1, "every time step, CSV"},
    [O_CYCLES_CSV] = {"--cycles-csv", "FILE|-", 1, "one row per cycle, CSV"},
    [O_CYCLES] = {"--cycles", "N", 0, "the number of cycles (--set drive.cycles=N)"},
    [O_ENGINE] = {"--engine", "analytic|ode", 0, "the engine of every point (default analytic)"},
    [O_GRID] = {"--grid", "KEY=START:STOP:COUNT", 0, "one grid axis (first grid slowest)"},
    [O_MEASURED] = {"--measured", "FILE.csv", 0, "the measured record: t_s, head_mm[, tail_mm]"},
    [O_PERIOD] = {"--period", "S", 0, "the actuation period in s (default: detected)"},
    [O_FREE] = {"--free", "KEY[:LO:HI]", 0, "a scene key to fit, within [LO, HI]"},
    [O_OUT] = {"--out", "FITTED.cfg|-", 1, "the scene with the identifiable fitted values"},
    [O_PLOT] = {"--plot", "FILE.png|FILE.svg", 1,
                "the command's figure (PNG or SVG by the extension; not '-')"},
    [O_ANIMATE] = {"--animate", "FILE.html|FILE.glb|FILE.gltf", 1,
                   "the 3D replay: a self-contained page (three.js inlined) or glTF 2.0"},
    [O_FRAME] = {"--frame", "T", 0, "with --plot: the still of the 3D view at time T (s)"},
};

/* The commands: their text and accepted options (in the order usage shows them), each with
 * a flag: ' ' optional, '+' optional and repeatable, '!' required, '*' required and
 * repeatable. */
typedef struct {
    const char *name, *opts, *text;
    int (*run)(int argc, char **argv);
} cmd_doc;
static int cmd_path(int argc, char **argv);
static int cmd_run(int argc, char **argv);
static int cmd_sweep_mpi(int argc, char **argv);
static int cmd_compare(int argc, char **argv);
static int cmd_fit(int argc, char **argv);
static int cmd_schema(int argc, char **argv);
#define OPT(o, flags) ((char)('A' + (o))), flags
static const struct {
    cmd_doc doc;
    const char list[2 * N_OPTS + 1]; /* pairs (option 'A' + O_..., flag) */
} commands[] = {
    {{"path", NULL,
      "Equilibrium paths of the scene's segments in series: exact jump locations,\n"
      "and for two segments the actuation cycle. Prints a summary, or one JSON\n"
      "document with --json. --csv writes the sampled paths (or, with\n"
      "analysis = \"segment\", the energy/force curves of each segment);\n"
      "--landscape writes E_t(l_t, l_I) for two segments. --plot draws the\n"
      "landscape with both paths (paper fig. 3b) and the anchor radii (fig. 5c).",
      cmd_path},
     {OPT(O_SET, '+'), OPT(O_JSON, ' '), OPT(O_CSV, ' '), OPT(O_LANDSCAPE, ' '),
      OPT(O_PLOT, ' '), 0}},
    {{"run", NULL,
      "The robot crawling in the pipe for drive.cycles cycles: gait, speed and slip\n"
      "per anchor, beside the scene's measured values. --trace writes every time\n"
      "step, --cycles-csv one row per cycle. engine = \"ode\" (contacts and\n"
      "friction) or \"analytic\" (the ideal gait). --plot draws head and tail\n"
      "against time with the phases shaded (fig. 6b); with --frame T (s) it draws\n"
      "the 3D view at time T instead. --animate writes the 3D replay: a\n"
      "self-contained page (three.js inlined) or glTF 2.0 (README \"3D replay\").",
      cmd_run},
     {OPT(O_CYCLES, ' '), OPT(O_SET, '+'), OPT(O_JSON, ' '), OPT(O_TRACE, ' '),
      OPT(O_CYCLES_CSV, ' '), OPT(O_PLOT, ' '), OPT(O_ANIMATE, ' '), OPT(O_FRAME, ' '), 0}},
    {{"sweep", NULL,
      "The scene over the cartesian grid of the keys (first grid slowest): per\n"
      "point the jumps, cycle class, stroke, cut-offs, ideal gait and (ode) gait and\n"
      "slip; failed points keep their error. Parallel (OpenMP) with analytic; under\n"
      "mpirun across processes (crawl-mpi). --plot (one or two grids) maps the gait\n"
      "over the keys (fig. 6d).",
      cmd_sweep_mpi},
     {OPT(O_GRID, '*'), OPT(O_SET, '+'), OPT(O_ENGINE, ' '), OPT(O_CSV, ' '), OPT(O_JSON, ' '),
      OPT(O_PLOT, ' '), 0}},
    {{"compare", NULL,
      "A measured head position against time (CSV: t_s, head_mm[, tail_mm]) split\n"
      "into cycles beside the simulation: gait, speed, cycle time, per-cycle gaits\n"
      "and the RMS trajectory error.",
      cmd_compare},
     {OPT(O_MEASURED, '!'), OPT(O_PERIOD, ' '), OPT(O_SET, '+'), OPT(O_JSON, ' '),
      OPT(O_PLOT, ' '), 0}},
    {{"fit", NULL,
      "Fit scene keys to the measured record (or to the scene's measured values)\n"
      "by GSL nonlinear least squares; reports identifiability, writes the scene.",
      cmd_fit},
     {OPT(O_FREE, '*'), OPT(O_MEASURED, ' '), OPT(O_PERIOD, ' '), OPT(O_SET, '+'),
      OPT(O_OUT, ' '), OPT(O_JSON, ' '), 0}},
    {{"schema", NULL, "Every scene key with type, unit, default and allowed range.", cmd_schema},
     {0}},
};
#undef OPT
#define N_COMMANDS ((int)(sizeof commands / sizeof commands[0]))

/* The option of command k named s, or -1. */
static int cmd_option(int k, const char *s)
{
    for (const char *p = commands[k].list; *p; p += 2)
        if (!strcmp(opts[*p - 'A'].name, s))
            return *p - 'A';
    return -1;
}

/* "crawl NAME SCENE [--opt ARG]... " wrapped at 90 columns, each line indented. */
static void print_synopsis(FILE *f, int k)
{
    char line[256];
    int col = snprintf(line, sizeof line, "  crawl %s%s", commands[k].doc.name,
                       commands[k].list[0] ? " SCENE" : " [--markdown]");
    fputs(line, f);
    int indent = (int)strlen(commands[k].doc.name) + 9;
    for (const char *p = commands[k].list; *p; p += 2) {
        const opt_doc *o = &opts[p[0] - 'A'];
        int req = p[1] == '!' || p[1] == '*', rep = p[1] == '+' || p[1] == '*';
        snprintf(line, sizeof line, " %s%s%s%s%s%s", req ? "" : "[", o->name, o->arg ? " " : "",
                 o->arg ? o->arg : "", req ? "" : "]", rep ? "..." : "");
        if (col + (int)strlen(line) > 90) {
            fprintf(f, "\n%*s", indent - 1, "");
            col = indent - 1;
        }
        fputs(line, f);
        col += (int)strlen(line);
    }
    fputc('\n', f);
}

/* The general notes of the usage text. */
static void print_notes(FILE *f)
{
    fputs("--set KEY=VALUE overrides one scene key; KEY is a dotted path, list entries are\n"
          "0-based (segments.0.lambda=0.7, path.step=0.01, analysis=segment).\n"
          "Units: lengths mm, angles rad, forces N, energies N mm, stiffness N/mm.\n"
          "At most " KC_STR(KC_MAX_SETS) " overrides per scene: the --set options with --cycles, a sweep point's\n"
          "engine and grid values, the fitted values (more: exit 2).\n\n"
          "Outputs (--csv, --landscape, --trace, --cycles-csv, --plot, --out) are all opened\n"
          "before the work starts and moved into place together once the command succeeded\n"
          "(a failure leaves none of them; a sweep whose every point failed writes them and\n"
          "exits 1). A regular file is written beside itself and\n"
          "renamed (a symbolic link is followed and stays); a device or FIFO is written in\n"
          "place; '-' is standard output (every output but --plot; the summary is then not\n"
          "printed, and two outputs on standard output, --json included, are refused: exit 2).\n"
          "An output that is an input (the scene, --measured) or another output of the same\n"
          "command is refused (exit 2). Every JSON document carries \"provenance\": the tool's\n"
          "version and git revision, the libraries, the command line, the scene's SHA-256.\n\n"
          "exit status:\n",
          f);
#define KC_EXIT_HELP(name, code, text) fprintf(f, "  %d  %s\n", code, text);
    KC_EXIT_TABLE(KC_EXIT_HELP)
#undef KC_EXIT_HELP
}

static void print_text_indented(FILE *f, const char *text, int indent)
{
    for (const char *p = text; *p;) {
        const char *e = strchr(p, '\n');
        int len = e ? (int)(e - p) : (int)strlen(p);
        fprintf(f, "%*s%.*s\n", indent, "", len, p);
        p += len + (e != NULL);
    }
}

static void usage(FILE *f)
{
    fputs("usage:\n", f);
    for (int k = 0; k < N_COMMANDS; k++) {
        print_synopsis(f, k);
        print_text_indented(f, commands[k].doc.text, 6);
    }
    fputs("  crawl COMMAND --help\n      That command's usage and options.\n"
          "  crawl --help | --version\n\n",
          f);
    print_notes(f);
}

/* `crawl COMMAND --help`: the command's synopsis, text and options. */
static void usage_command(FILE *f, int k)
{
    fputs("usage:\n", f);
    print_synopsis(f, k);
    print_text_indented(f, commands[k].doc.text, 6);
    if (commands[k].list[0])
        fputs("\noptions:\n", f);
    for (const char *p = commands[k].list; *p; p += 2) {
        const opt_doc *o = &opts[p[0] - 'A'];
        char head[64];
        snprintf(head, sizeof head, "%s%s%s", o->name, o->arg ? " " : "", o->arg ? o->arg : "");
        fprintf(f, "  %-30s %s%s\n", head, o->help,
                p[1] == '!' ? " (required)" : p[1] == '*' ? " (required, repeatable)"
                : p[1] == '+' ? " (repeatable)" : "");
    }
    if (!strcmp(commands[k].doc.name, "schema"))
        fputs("\noptions:\n  --markdown                     the README's Markdown table\n", f);
    fputc('\n', f);
    print_notes(f);
}

/* The whole command line, for the provenance of the JSON outputs. */
static int cl_argc;
static char **cl_argv;

/* One JSON document on stdout with its provenance (the document is freed): SCENE the scene
 * file, DEF its resolved definition (NULL: not loaded), THREADS the threads it ran on. */
static void print_json(json_t *doc, const char *scene, const kc_def *def, int threads)
{
    json_object_set_new(doc, "provenance",
                        kc_provenance_json(cl_argc, cl_argv, scene, def, threads));
    json_dumpf(doc, stdout, KC_JSON_FLAGS);
    fputc('\n', stdout);
    json_decref(doc);
}

/* Options of the commands; each command accepts the ones of its row in `commands`. */
typedef struct {
    const char *cmd, *scene, *csv, *landscape, *trace, *cycles_csv, *cycles, *engine;
    const char *measured, *period, *out, *plot;
    const char *animate, *frame; /* crawl run: the 3D replay (sim/io/replay.h) */
    const char *grids[KC_SWEEP_MAX_GRIDS], *frees[KC_FIT_MAX_FREE];
    kc_sets sets; /* --set options, then what the command adds (--cycles) */
    int n_grids, n_frees, json;
    const char *to_stdout; /* the option writing to standard output ("--json", "--csv -") */
} cmd_args;

/* Record that option OPT writes to standard output; -1 after the message when another
 * already does (two formats on one stream). */
static int claim_stdout(cmd_args *a, const char *opt)
{
    if (a->to_stdout) {
        fprintf(stderr, "crawl %s: %s and %s both write to standard output (give one of them a "
                        "file name)\n", a->cmd, a->to_stdout, opt);
        return -1;
    }
    a->to_stdout = opt;
    return 0;
}

/* The command's row in `commands`, or -1. */
static int find_command(const char *name)
{
    for (int k = 0; k < N_COMMANDS; k++)
        if (!strcmp(commands[k].doc.name, name))
            return k;
    return -1;
}

static int parse_args_(const char *cmd, int argc, char **argv, cmd_args *a);

/* Parse the options of command CMD into a: 0; 1 for --help (the command's usage printed);
 * -1 after the message and the command's usage on stderr. */
static int parse_args(const char *cmd, int argc, char **argv, cmd_args *a)
{
    for (int i = 0; i < argc; i++)
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            usage_command(stdout, find_command(cmd));
            return 1;
        }
    if (parse_args_(cmd, argc, argv, a) == 0)
        return 0;
    usage_command(stderr, find_command(cmd));
    return -1;
}

static int parse_args_(const char *cmd, int argc, char **argv, cmd_args *a)
{
    memset(a, 0, sizeof *a);
    kc_sets_init(&a->sets);
    a->cmd = cmd;
    int k = find_command(cmd);
    static char stdout_names[N_OPTS][32];
    for (int i = 0; i < argc; i++) {
        const char *s = argv[i];
        int o = s[0] == '-' ? cmd_option(k, s) : -1, more = i + 1 < argc;
        if (o == O_JSON) {
            if (!a->json && claim_stdout(a, "--json"))
                return -1;
            a->json = 1;
            continue;
        }
        if (o >= 0 && !more) {
            fprintf(stderr, "crawl %s: unexpected argument '%s' (missing value)\n", cmd, s);
            return -1;
        }
        const char *v = o >= 0 ? argv[++i] : NULL;
        if (o >= 0 && opts[o].output && !strcmp(v, "-") && o != O_PLOT) {
            snprintf(stdout_names[o], sizeof stdout_names[o], "%s -", opts[o].name);
            if (claim_stdout(a, stdout_names[o]))
                return -1;
        }
        char err[512];
        switch (o) {
        case O_SET:
            if (kc_sets_add(&a->sets, v, err, sizeof err)) {
                fprintf(stderr, "crawl %s: --set %s\n", cmd, err);
                return -1;
            }
            break;
        case O_GRID:
            if (a->n_grids == KC_SWEEP_MAX_GRIDS) {
                fprintf(stderr, "crawl: too many --grid options (at most %d)\n", KC_SWEEP_MAX_GRIDS);
                return -1;
            }
            a->grids[a->n_grids++] = v;
            break;
        case O_FREE:
            if (a->n_frees == KC_FIT_MAX_FREE) {
                fprintf(stderr, "crawl: too many --free options (at most %d)\n", KC_FIT_MAX_FREE);
                return -1;
            }
            a->frees[a->n_frees++] = v;
            break;
        case O_CSV: a->csv = v; break;
        case O_LANDSCAPE: a->landscape = v; break;
        case O_TRACE: a->trace = v; break;
        case O_CYCLES_CSV: a->cycles_csv = v; break;
        case O_CYCLES: a->cycles = v; break;
        case O_ENGINE: a->engine = v; break;
        case O_MEASURED: a->measured = v; break;
        case O_PERIOD: a->period = v; break;
        case O_OUT: a->out = v; break;
        case O_PLOT: a->plot = v; break;
        case O_ANIMATE: a->animate = v; break;
        case O_FRAME: a->frame = v; break;
        default:
            if (s[0] == '-' || a->scene) {
                fprintf(stderr, "crawl %s: unexpected argument '%s'\n", cmd, s);
                return -1;
            }
            a->scene = s;
        }
    }
    if (a->plot && !strcmp(a->plot, "-")) {
        fprintf(stderr, "crawl %s: --plot -: a plot needs a file name (its extension picks PNG "
                        "or SVG: " KC_PLOT_ALLOWED ")\n", cmd);
        return -1;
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
    int pa = parse_args("path", argc, argv, &a);
    if (pa)
        return pa > 0 ? EXIT_OK : EXIT_USAGE;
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
    int rc = open_output("--csv", a.csv, KC_OUT_STDOUT_OK, &csv);
    if (!rc)
        rc = open_output("--landscape", a.landscape, KC_OUT_STDOUT_OK, &land);
    if (!rc)
        rc = open_output("--plot", a.plot, KC_OUT_NAMED, &plot);
    if (rc)
        return rc;
    /* the paths are sampled every path.step only for the CSV and the plot; otherwise event
     * to event */
    int st = kc_paths_trace(&sc.def, a.csv || a.plot ? sc.def.path_step : 0.0, &p, &e);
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
            print_json(kc_report_json(&r), a.scene, &sc.def, 1);
        } else if (!a.to_stdout) {
            kc_report_text(&r, stdout);
        }
    }
    kc_paths_free(&p);
    return rc;
}

static int cmd_run(int argc, char **argv)
{
    static cmd_args a;
    int pa = parse_args("run", argc, argv, &a);
    if (pa)
        return pa > 0 ? EXIT_OK : EXIT_USAGE;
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
    /* --animate FILE, --frame T (--plot is then the still of the 3D view at T) */
    int anim_fmt = a.animate ? kc_replay_format(a.animate, err, sizeof err) : 0;
    double frame_t = 0.0;
    char *end = NULL;
    if (anim_fmt < 0) {
        fprintf(stderr, "crawl: --animate %s\n", err);
        return EXIT_USAGE;
    }
    if (a.frame && (!a.plot || (frame_t = strtod(a.frame, &end), end == a.frame || *end ||
                                !isfinite(frame_t) || frame_t < 0.0))) {
        fprintf(stderr, "crawl: --frame %s: %s\n", a.frame,
                !a.plot ? "needs --plot FILE.png|FILE.svg (the still of the 3D view)"
                        : "not a time (allowed: s, a finite number >= 0)");
        return EXIT_USAGE;
    }
    /* --plot: the head and tail positions of every step, collected during the run */
    kc_out *trace, *cycles_csv, *plot, *animate;
    kc_io_input(&io, "the scene", a.scene);
    int rc = open_output("--trace", a.trace, KC_OUT_STDOUT_OK, &trace);
    if (!rc)
        rc = open_output("--cycles-csv", a.cycles_csv, KC_OUT_STDOUT_OK, &cycles_csv);
    if (!rc)
        rc = open_output("--plot", a.plot, KC_OUT_NAMED, &plot);
    if (!rc)
        rc = open_output("--animate", a.animate, KC_OUT_STDOUT_OK, &animate);
    if (rc)
        return rc;
    kc_run_result r;
    static kc_trace steps;
    static kc_replay frames;
    kc_observer replay_obs = kc_replay_collect(&frames);
    int want_frames = animate || a.frame;
    int st = kc_scene_run_with(&sc, NULL, trace ? trace->f : NULL, plot && !a.frame ? &steps : NULL,
                               want_frames ? &replay_obs : NULL, want_frames, &r, err, sizeof err);
    if (st) {
        kc_trace_free(&steps);
        kc_replay_free(&frames);
        fprintf(stderr, "crawl: %s\n", err);
        kc_run_free(&r);
        return st == KC_ESCENE ? EXIT_USAGE : EXIT_SOLVER;
    }
    if (cycles_csv)
        kc_write_cycles_csv(&sc, &r, cycles_csv->f);
    if (plot) {
        double t_plot = kc_wall_time();
        if (a.frame ? plots->replay_still(&sc.def, &r, &frames, frame_t, plot, err, sizeof err)
                    : plots->run(&sc, &r, &steps, plot, err, sizeof err)) {
            fprintf(stderr, "crawl: %s\n", err);
            rc = EXIT_SOLVER;
        }
        kc_stage_ran(&r.stages, "plot", kc_wall_time() - t_plot);
    }
    if (animate && !rc) {
        double t_anim = kc_wall_time();
        if (kc_replay_save(&sc.def, &r, &frames, anim_fmt, animate->f, sc.file, err, sizeof err)) {
            fprintf(stderr, "crawl: %s\n", err);
            rc = EXIT_SOLVER;
        }
        kc_stage_ran(&r.stages, "animate", kc_wall_time() - t_anim);
    }
    kc_replay_free(&frames);
    kc_trace_free(&steps);
    if (!rc)
        rc = commit_outputs();
    if (!rc) {
        if (a.json) {
            print_json(kc_run_json(&sc, &r), a.scene, &sc.def, 1);
        } else if (!a.to_stdout) {
            kc_run_text(&sc, &r, stdout);
        }
    }
    kc_run_free(&r);
    return rc;
}

static int cmd_sweep(int argc, char **argv)
{
    static cmd_args a;
    int pa = parse_args("sweep", argc, argv, &a);
    if (pa)
        return pa > 0 ? EXIT_OK : EXIT_USAGE;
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
        print_json(kc_sweep_json(sc.file, engine, g, a.n_grids, rows, n, secs), a.scene, &sc.def,
                   omp_get_max_threads());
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
    int pa = parse_args("compare", argc, argv, &a);
    if (pa)
        return pa > 0 ? EXIT_OK : EXIT_USAGE;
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
        print_json(kc_compare_json(&sc, a.measured, &m, &c), a.scene, &sc.def, 1);
    else if (!rc && !a.to_stdout)
        kc_compare_text(&sc, a.measured, &m, &c, stdout);
    kc_measured_free(&m);
    kc_comparison_free(&c);
    return rc;
}

static int cmd_fit(int argc, char **argv)
{
    static cmd_args a;
    int pa = parse_args("fit", argc, argv, &a);
    if (pa)
        return pa > 0 ? EXIT_OK : EXIT_USAGE;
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
    int rc = open_output("--out", a.out, KC_OUT_STDOUT_OK, &out);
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
    if (a.json) { /* the provenance's resolved scene: the scene with the --set options */
        static kc_scene sc;
        int loaded = kc_scene_load(&sc, a.scene, a.sets.v, a.sets.n, err, sizeof err) == KC_OK;
        print_json(kc_fit_json(a.scene, target, &r, written), a.scene, loaded ? &sc.def : NULL,
                   1);
    } else if (!a.to_stdout) {
        kc_fit_text(a.scene, target, &r, written, stdout);
    }
    return rc;
}

static int run(int argc, char **argv)
{
    if (argc == 2 && !strcmp(argv[1], "--version")) {
        kc_version_print(stdout);
        return EXIT_OK;
    }
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") ||
        !strcmp(argv[1], "help")) {
        usage(argc < 2 ? stderr : stdout);
        if (argc >= 2) {
            fputs("\nscene keys:\n", stdout);
            kc_schema_print_text(stdout);
        }
        return argc < 2 ? EXIT_USAGE : EXIT_OK;
    }
    int k = find_command(argv[1]);
    if (k >= 0)
        return commands[k].doc.run(argc - 2, argv + 2);
    fprintf(stderr, "crawl: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return EXIT_USAGE;
}

/* `crawl schema [--markdown]` */
static int cmd_schema(int argc, char **argv)
{
    if (argc == 1 && (!strcmp(argv[0], "--help") || !strcmp(argv[0], "-h"))) {
        usage_command(stdout, find_command("schema"));
        return EXIT_OK;
    }
    int md = argc > 0 && !strcmp(argv[0], "--markdown");
    if (argc > md) {
        fprintf(stderr, "crawl schema: unexpected argument '%s'\n", argv[md]);
        usage_command(stderr, find_command("schema"));
        return EXIT_USAGE;
    }
    if (md)
        kc_schema_print_markdown(stdout);
    else
        kc_schema_print_text(stdout);
    return EXIT_OK;
}

/* `crawl sweep`: under an MPI launcher across processes (sim/cli/sweep_mpi.h) */
static int cmd_sweep_mpi(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    return kc_sweep_mpi_main(cmd_sweep, cl_argc, cl_argv, EXIT_SOLVER);
}

int main(int argc, char **argv)
{
    cl_argc = argc;
    cl_argv = argv;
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
