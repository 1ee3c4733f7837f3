/* `crawl sweep` without MPI (see sweep_mpi.h): crawl's build of the interface. Under an MPI
 * launcher it hands the whole command over to crawl-mpi. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <string.h>
#include <unistd.h>

#include "sim/cli/companion.h"
#include "sim/cli/sweep_mpi.h"

int kc_sweep_mpi_main(int (*cmd)(int, char **), int argc, char **argv, int exit_output_failed)
{
    const char *launcher = kc_mpi_launcher();
    if (!launcher)
        return cmd(argc - 2, argv + 2);
    char path[4096], err[8192];
    if (kc_companion_path(KC_MPI_EXE, path, sizeof path, err, sizeof err) == 0) {
        execv(path, argv); /* argv[0] stays as given: the provenance's command line */
        snprintf(err, sizeof err, "%s: %s", path, strerror(errno));
    }
    fprintf(stderr, "crawl sweep: started by an MPI launcher (%s is set), but the MPI build "
                    "cannot be run: %s\n", launcher, err);
    return exit_output_failed;
}

int kc_sweep_mpi_rank(void)
{
    return 0;
}

int kc_sweep_mpi_agree(int status)
{
    return status;
}

int kc_sweep_mpi_run(const char *scene, const char *const *sets, int n_sets, const kc_grid *g,
                     int n_grids, const char *engine, kc_sweep_row *rows, FILE *progress,
                     char *err, size_t n)
{
    return kc_sweep_run(scene, sets, n_sets, g, n_grids, engine, rows, progress, err, n);
}
