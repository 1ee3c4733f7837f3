/* kresling-crawl as a library: the `crawl` commands path, run and sweep for other programs
 * (C, C++, Python through cffi: sim/python/kcrawl). Installed as <kcrawl/kcrawl.h>; link with
 * `pkg-config --cflags --libs kcrawl` or CMake's find_package(kcrawl CONFIG) and kcrawl::kcrawl.
 *
 * A scene is loaded once (from a file or from a string, with overrides "KEY=VALUE" exactly as
 * `crawl --set`), then run any number of times. A run gives a result: the JSON document the
 * command prints with --json (a string owned by the result: no JSON library is needed to get
 * it) and, for run with KCRAWL_TRACE and for sweep, a table of plain doubles with the column
 * names of the command's CSV (--trace, --csv). Failures fill a kcrawl_error: the status
 * (kcrawl_strerror), the scene key at fault ("" when none) and the message `crawl` prints
 * after "crawl: ". Units: lengths mm, angles rad, forces N, times s, masses g.
 *
 * Threads: the functions may be called from several threads at once on different results;
 * a scene is read-only once loaded and may be shared. Every call releases what it allocated
 * (kcrawl_scene_free, kcrawl_result_free free the rest). */
#ifndef KCRAWL_KCRAWL_H
#define KCRAWL_KCRAWL_H

#include <kcrawl/version.h>

#ifdef __cplusplus
extern "C" {
#endif

#define KCRAWL_KEY_MAX 128      /* bytes of kcrawl_error.key */
#define KCRAWL_MESSAGE_MAX 1024 /* bytes of kcrawl_error.message */

/* Statuses (the simulator's model/status.h): 0 success, KCRAWL_ESCENE an invalid scene or
 * argument (`crawl` exits 2), any other a solver or memory failure (`crawl` exits 1). */
#define KCRAWL_OK 0
#define KCRAWL_ESCENE 9

typedef struct {
    int status;                    /* KCRAWL_OK when nothing failed */
    char key[KCRAWL_KEY_MAX];      /* the dotted scene key at fault ("segments.0.lambda"), "" */
    char message[KCRAWL_MESSAGE_MAX]; /* "FILE:LINE: KEY: problem (allowed: RANGE)", ... */
} kcrawl_error;

/* The library's version at run time (KCRAWL_VERSION_STRING of the build). */
const char *kcrawl_version(void);
/* The text of a status ("invalid scene", ...). */
const char *kcrawl_strerror(int status);
/* The name of a cycle class (the sweep table's class column): "valid", ... */
const char *kcrawl_cycle_class_name(int cls);

/* ---- scenes */
typedef struct kcrawl_scene kcrawl_scene;
/* Load the scene file path with the overrides sets[0..n_sets) ("KEY=VALUE"). NULL on failure
 * (err filled; err may be NULL). */
kcrawl_scene *kcrawl_scene_file(const char *path, const char *const *sets, int n_sets,
                                kcrawl_error *err);
/* The same from the scene's libconfig text; name stands for the file in messages (NULL:
 * "<string>"). */
kcrawl_scene *kcrawl_scene_string(const char *text, const char *name, const char *const *sets,
                                  int n_sets, kcrawl_error *err);
void kcrawl_scene_free(kcrawl_scene *sc);

/* ---- runs: KCRAWL_OK and *out (free with kcrawl_result_free), or the status with err filled
 * and *out NULL (but see kcrawl_sweep) */
typedef struct kcrawl_result kcrawl_result;
/* `crawl path SCENE --json`: the equilibrium paths, jumps and (two segments) the cycle. */
int kcrawl_path(const kcrawl_scene *sc, kcrawl_result **out, kcrawl_error *err);
/* `crawl run SCENE --json`; flags KCRAWL_TRACE: also the table of every time step (the columns
 * of --trace, phase 0..3 for I..IV). The number of cycles is the scene's drive.cycles (the
 * command's --cycles N is the override "drive.cycles=N"). */
#define KCRAWL_TRACE 1u
int kcrawl_run(const kcrawl_scene *sc, unsigned flags, kcrawl_result **out, kcrawl_error *err);
/* `crawl sweep SCENE --grid G... --engine ENGINE --json` (engine NULL: "analytic"; grids
 * "KEY=START:STOP:COUNT", the first varies slowest), with the table of the points (the
 * columns of --csv but error, which kcrawl_result_row_error gives; status and class as
 * numbers, NAN for an empty field). When every point failed the command fails: the status of
 * the first point and its message, and *out is set all the same. The sweep runs in the
 * threads of OpenMP (OMP_NUM_THREADS) with the analytic engine. */
int kcrawl_sweep(const kcrawl_scene *sc, const char *const *grids, int n_grids,
                 const char *engine, kcrawl_result **out, kcrawl_error *err);

/* The JSON document (as `crawl ... --json` prints it, without the final newline). */
const char *kcrawl_result_json(const kcrawl_result *r);
/* The table: n_rows rows of n_cols doubles, row-major (data[i * n_cols + j]); names[j] the
 * column names. No table (kcrawl_path, kcrawl_run without KCRAWL_TRACE): 0 rows, 0 columns. The
 * pointers live as long as the result. */
typedef struct {
    long n_rows;
    int n_cols;
    const char *const *names;
    const double *data;
} kcrawl_table;
kcrawl_table kcrawl_result_table(const kcrawl_result *r);
/* A sweep's row i (0 <= i < n_rows): "" when the point succeeded, else why it failed; NULL
 * when the result has no such row. */
const char *kcrawl_result_row_error(const kcrawl_result *r, long i);
void kcrawl_result_free(kcrawl_result *r);

#ifdef __cplusplus
}
#endif

#endif
