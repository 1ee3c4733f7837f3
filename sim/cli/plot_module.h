/* The plot module: sim/io/plot.c, sim/study/sweep_plot.c and sim/io/replay_plot.c (PLplot, cairo) built as
 * kcrawl_plot.so, which `crawl` loads (dlopen) on the first --plot, so that a command without
 * --plot never loads PLplot and its ~20 shared libraries (README "Start-up time"). The module
 * exports one symbol, KC_PLOT_MODULE_SYMBOL, the table below; its own references to the layers
 * (kc_out_detach, kc_schema_find, ...) resolve against the executable that loads it, which
 * exports its kc_* symbols (CMakeLists.txt kc_add_crawl). */
#ifndef KC_PLOT_MODULE_H
#define KC_PLOT_MODULE_H

#include "sim/io/plot.h"
#include "sim/io/replay.h"
#include "sim/study/sweep.h"

#define KC_PLOT_MODULE_SYMBOL "kc_plot_module_table"
/* Raised whenever the table changes: a module of another build is refused. */
#define KC_PLOT_MODULE_ABI 2

typedef struct {
    int abi; /* KC_PLOT_MODULE_ABI */
    int (*check)(const char *file, char *err, size_t n);
    int (*path)(const kc_report *r, const kc_chain *c, kc_out *out, char *err, size_t n);
    int (*run)(const kc_scene *sc, const kc_run_result *r, const kc_trace *tr, kc_out *out,
               char *err, size_t n);
    int (*compare)(kc_out *out, const double *t_sim, const double *x_sim, int n_sim,
                   const double *t_meas, const double *x_meas, int n_meas, char *err, size_t n);
    int (*sweep)(const kc_scene *sc, const kc_grid *g, int n_grids, const kc_sweep_row *rows,
                 long n_rows, const char *engine, kc_out *out, char *err, size_t n);
    int (*replay_still)(const kc_def *d, const kc_run_result *r, kc_replay *rp, double t,
                        kc_out *out, char *err, size_t n);
} kc_plot_module;

/* The module's table, loaded on the first call (sim/cli/companion.h says where from); NULL
 * with a message in err naming the module's path and the reason when it cannot be loaded. */
const kc_plot_module *kc_plot_module_load(char *err, size_t n);

#endif
