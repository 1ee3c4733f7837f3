/* `crawl sweep` across processes with MPI (Open MPI's mpirun), rows identical to a serial run.
 *
 * Two builds of this interface: crawl links sweep_serial.c (no MPI library at all, for its
 * start-up time), crawl-mpi links sweep_mpi.c (Open MPI). Both are the whole tool.
 *
 * When: MPI is used only when the process was started by an MPI launcher (mpirun, mpiexec),
 * recognised by the environment variable it sets for every process it starts
 * (kc_mpi_launcher, sim/cli/companion.h). Then `crawl sweep` hands over to crawl-mpi: it
 * execv()s the crawl-mpi beside it (same process, same arguments and environment; found by
 * kc_companion_path), and crawl-mpi runs the sweep across the ranks. Without a launcher (a
 * plain `crawl sweep`) MPI is never initialised and the sweep is exactly kc_sweep_run.
 *
 * How: with P processes, rank r runs the points k with k % P == r (interleaved, so that cheap
 * and costly regions of the grid are spread over the ranks; inside a rank OpenMP still runs the
 * analytic engine's points in parallel). Each point is deterministic, so its row does not depend
 * on the rank that ran it. Rank 0 receives every other rank's rows straight into row order (a
 * row is plain data and is sent as its bytes: all ranks run the same binary on the same
 * architecture) and alone writes the outputs. The other ranks run the command with stdout and
 * stderr on /dev/null: every message comes from rank 0 (a failure on another rank included),
 * and all ranks exit with the same status. */
#ifndef KC_SWEEP_MPI_H
#define KC_SWEEP_MPI_H

#include "sim/study/sweep.h"

/* Run cmd(argc - 2, argv + 2), the `sweep` command (argv: the whole command line, `crawl sweep
 * ARGS...`). Under mpirun: crawl hands over to crawl-mpi (returns exit_output_failed with a
 * message only when that cannot be started); crawl-mpi initialises MPI first, silences the
 * ranks other than 0 while cmd runs, flushes stdout on rank 0 (a failed write gives
 * exit_output_failed), agrees the exit status on all ranks (the largest), finalises MPI.
 * Without mpirun: just cmd(argc - 2, argv + 2). */
int kc_sweep_mpi_main(int (*cmd)(int, char **), int argc, char **argv, int exit_output_failed);

/* This process's rank while MPI is active, else 0: only rank 0 writes outputs. */
int kc_sweep_mpi_rank(void);

/* The largest of every rank's status while MPI is active (a check that only rank 0 made, such
 * as opening the outputs, stops every rank), else status itself. */
int kc_sweep_mpi_agree(int status);

/* kc_sweep_run, its points shared by the MPI ranks when MPI is active (else kc_sweep_run
 * itself). rows[] (all the points) is filled on rank 0 only; progress counts rank 0's share.
 * A failure on any rank (KC_ESCENE base scene, KC_ENOMEM) is returned on every rank, with the
 * message of the lowest failing rank in err. */
int kc_sweep_mpi_run(const char *scene, const char *const *sets, int n_sets, const kc_grid *g,
                     int n_grids, const char *engine, kc_sweep_row *rows, FILE *progress,
                     char *err, size_t n);

#endif
