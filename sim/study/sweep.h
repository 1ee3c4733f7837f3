/* `crawl sweep`: a scene over the cartesian grid of some of its keys (paper figure 6d/6e).
 *
 * Each grid point is the scene loaded with the base overrides, then one KEY=VALUE per grid
 * (exactly as --set), then run (kc_run, which solves the paths, the cycle and the crawl) with
 * the chosen engine. A point that fails keeps its error text and the sweep goes on. Points are
 * independent and each is deterministic, so the rows do not depend on how many threads run
 * them (OpenMP, analytic engine only: ODE is initialised per process and not thread-safe) nor
 * on how many MPI processes share them (sim/sweep_mpi.h).
 * Row order: the first grid varies slowest. Units as in the scene (mm, s, g, N). */
#ifndef KC_SWEEP_H
#define KC_SWEEP_H

#include <stddef.h>
#include <stdio.h>

#include "sim/io/output.h"
#include "sim/io/scene.h"

#define KC_SWEEP_MAX_GRIDS 4
#define KC_SWEEP_MAX_POINTS 1000000

typedef struct {
    char key[128];        /* a scalar scene key, as for --set */
    double start, stop;   /* in the key's unit */
    int count;            /* >= 1; 1: start only */
    int is_int;           /* the key is an integer: every value must be one */
} kc_grid;

typedef struct {
    double value[KC_SWEEP_MAX_GRIDS]; /* the point's grid values */
    int status;           /* KC_OK or the failure (path or run) */
    char error[512];      /* "" or the message */
    int has_cycle;        /* two segments: the cycle fields are set */
    int n_jumps[2];       /* discernible jumps: stretch, compress */
    int cls;              /* kc_cycle_class */
    double stroke;        /* mm */
    double cutoff[2];     /* mm: I at c, II at d */
    double gait_ideal;    /* mm per cycle, NAN unless the run succeeded */
    double gait;          /* mm per cycle (ode engine), NAN otherwise */
    double slip[KC_MAX_SEGMENTS]; /* mm per cycle along the pipe, per segment (ode), NAN */
} kc_sweep_row;

/* Parse "KEY=START:STOP:COUNT" (COUNT >= 1; KEY a scalar key of the schema). KC_ESCENE with a
 * message naming the spec when malformed. */
int kc_grid_parse(const char *spec, kc_grid *g, char *err, size_t n);

/* Run every point: rows[] must hold the product of the counts. engine: "analytic" or "ode".
 * progress: NULL or a terminal stream for a progress line. Returns KC_OK (failed points are
 * reported in their rows), or KC_ESCENE when the base scene itself does not load or a point's
 * override list (sets, engine, grid values) would exceed KC_MAX_SETS (checked before any
 * point runs). */
int kc_sweep_run(const char *scene, const char *const *sets, int n_sets, const kc_grid *g,
                 int n_grids, const char *engine, kc_sweep_row *rows, FILE *progress, char *err,
                 size_t n);

/* The share first, first + stride, ... (< the number of points) of the sweep, into rows[0],
 * rows[1], ... (one process of an MPI sweep: sim/sweep_mpi.h); progress counts the share.
 * kc_sweep_run is kc_sweep_run_part(..., 0, 1, ...). Same returns as kc_sweep_run. */
int kc_sweep_run_part(const char *scene, const char *const *sets, int n_sets, const kc_grid *g,
                      int n_grids, const char *engine, long first, long stride,
                      kc_sweep_row *rows, FILE *progress, char *err, size_t n);

/* kc_sweep_run of the scene text (NUL-terminated; name stands for the file in messages), or of
 * the file name when text is NULL; no progress line. */
int kc_sweep_run_src(const char *name, const char *text, const char *const *sets, int n_sets,
                     const kc_grid *g, int n_grids, const char *engine, kc_sweep_row *rows,
                     char *err, size_t n);

/* The rows as numbers: the columns of the CSV (kc_sweep_csv) but error (in the row's error),
 * status as the status code (model/status.h, 0: ok), class as the kc_cycle_class (the CSV's
 * kc_cycle_class_name), NAN for an empty CSV field. kc_sweep_column: column col's name into
 * buf, nonzero when col exists; kc_sweep_values: row w's values. */
#define KC_SWEEP_COLUMNS(n_grids, n_segments) ((n_grids) + 9 + (n_segments))
int kc_sweep_column(const kc_grid *g, int n_grids, int n_segments, int col, char *buf,
                    size_t len);
void kc_sweep_values(const kc_sweep_row *w, int n_grids, int n_segments, double *row);

long kc_sweep_points(const kc_grid *g, int n_grids);
/* Point k (0 <= k < count) of a grid as the text given to --set, which is exactly the value
 * used, written in the CSV and quoted in errors: start + k (stop - start) / (count - 1) (the
 * ends exactly start and stop), snapped to the decimal with the fewest digits within 4 ulps of
 * the grid's scale max(|start|, |stop|) and within a thousandth of the step (0.55:0.8:6 gives
 * 0.6, not 0.6000000000000001; the middle of -0.1:0.2:4 is 0); integer keys rounded to an
 * integer. kc_grid_value: that text's value. */
void kc_grid_text(const kc_grid *g, int k, char *buf, size_t n);
double kc_grid_value(const kc_grid *g, int k);

/* The CSV: one column per grid key (named by the key; the value exactly as it was given to
 * --set, the shortest decimal that reads back to it), then status, error, n_stretch,
 * n_compress, class, stroke_mm, cutoff_I_mm, cutoff_II_mm, gait_ideal_mm, gait_mm,
 * slip{i}_mm for the n_segments segments. */
void kc_sweep_csv(FILE *f, const kc_grid *g, int n_grids, const kc_sweep_row *rows, long n_rows,
                  int n_segments);

/* `crawl sweep --plot` (one or two grids): paper figure 6d, the gait (gait_mm with the ode
 * engine, else gait_ideal_mm) as a map over the two grid keys, or against the one key; points
 * that failed or have no valid four-phase cycle (figure 6e) are hatched and explained in the
 * legend. */
int kc_plot_sweep(const kc_scene *sc, const kc_grid *g, int n_grids, const kc_sweep_row *rows,
                  long n_rows, const char *engine, kc_out *out, char *err, size_t n);

#endif
