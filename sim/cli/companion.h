/* Where `crawl` finds its companions, and whether an MPI launcher started it.
 *
 * The companions: crawl-mpi (the MPI build of the tool, sim/cli/sweep_mpi.h) and the plot
 * module kcrawl_plot.so (sim/cli/plot_module.h). Both are searched, in this order, in
 *   1. the directory of the running executable (/proc/self/exe): the build tree, and an
 *      install's bin/ for crawl-mpi;
 *   2. the install's LIBDIR/kcrawl/ seen from its BINDIR (KC_COMPANION_LIBDIR, from CMake's
 *      GNUInstallDirs: ../lib/kcrawl/ for PREFIX/bin/crawl and PREFIX/lib/kcrawl/kcrawl_plot.so;
 *      ../lib/x86_64-linux-gnu/kcrawl/ with the prefix /usr on Debian).
 * The sanitized flavour (crawl_san) looks for crawl-mpi_san and kcrawl_plot_san.so: the
 * names are compiled in (KC_MPI_EXE, KC_PLOT_MODULE_FILE). */
#ifndef KC_COMPANION_H
#define KC_COMPANION_H

#include <stddef.h>

/* The path of the companion NAME in path[n]: the first search place where it exists (0),
 * else -1 with err naming every place looked at. */
int kc_companion_path(const char *name, char *path, size_t n, char *err, size_t n_err);

/* The name of the environment variable by which an MPI launcher marks the processes it
 * started (Open MPI: OMPI_COMM_WORLD_SIZE; MPICH, Intel MPI: PMI_SIZE; PMIx launchers such
 * as srun --mpi=pmix: PMIX_RANK), or NULL when none is set. */
const char *kc_mpi_launcher(void);

#endif
