/* `crawl sweep` across MPI processes (see sweep_mpi.h): crawl-mpi only. The only file that
 * calls MPI. */
#define _POSIX_C_SOURCE 200809L
#include "sim/cli/sweep_mpi.h"

#include <fcntl.h>
#include <mpi.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "model/status.h"
#include "sim/cli/companion.h"

enum { ROWS_TAG = 1 };

static int mpi_active(void)
{
    int on = 0, off = 0;
    MPI_Initialized(&on);
    if (on)
        MPI_Finalized(&off);
    return on && !off;
}

int kc_sweep_mpi_rank(void)
{
    int rank = 0;
    if (mpi_active())
        MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    return rank;
}

int kc_sweep_mpi_agree(int status)
{
    int all = status;
    if (mpi_active())
        MPI_Allreduce(&status, &all, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return all;
}

/* Point stdout and stderr at /dev/null (saved[] keeps the originals), or back. */
static void silence(int saved[2])
{
    fflush(stdout);
    fflush(stderr);
    int nul = open("/dev/null", O_WRONLY);
    for (int k = 0; k < 2; k++) {
        saved[k] = dup(k + 1);
        if (nul >= 0)
            dup2(nul, k + 1);
    }
    if (nul >= 0)
        close(nul);
}

static void unsilence(const int saved[2])
{
    fflush(stdout);
    fflush(stderr);
    for (int k = 0; k < 2; k++)
        if (saved[k] >= 0) {
            dup2(saved[k], k + 1);
            close(saved[k]);
        }
}

int kc_sweep_mpi_main(int (*cmd)(int, char **), int argc, char **argv, int exit_output_failed)
{
    if (!kc_mpi_launcher())
        return cmd(argc - 2, argv + 2);
    int provided, rank, saved[2] = {-1, -1};
    /* OpenMP threads never call MPI: only the main thread does */
    MPI_Init_thread(NULL, NULL, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    if (rank)
        silence(saved);
    int rc = cmd(argc - 2, argv + 2);
    if (rank)
        unsilence(saved);
    else if ((fflush(stdout) != 0 || ferror(stdout)) && rc == 0)
        rc = exit_output_failed; /* main() reports the failed write */
    int all = rc;
    MPI_Allreduce(&rc, &all, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    MPI_Finalize();
    return all;
}

int kc_sweep_mpi_run(const char *scene, const char *const *sets, int n_sets, const kc_grid *g,
                     int n_grids, const char *engine, kc_sweep_row *rows, FILE *progress,
                     char *err, size_t n)
{
    if (!mpi_active())
        return kc_sweep_run(scene, sets, n_sets, g, n_grids, engine, rows, progress, err, n);
    int rank, size;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    long total = kc_sweep_points(g, n_grids);
    /* rank r: the points r, r + size, r + 2 size, ... */
#define SHARE(r) ((r) < total ? (total - (r) + size - 1) / size : 0)
    long mine = SHARE(rank); /* counts fit an int: at most KC_SWEEP_MAX_POINTS */
    kc_sweep_row *part = malloc((size_t)(mine > 0 ? mine : 1) * sizeof *part);
    struct {
        int status, rank; /* MPI_2INT */
    } in = {KC_ENOMEM, rank}, out;
    if (part)
        in.status = kc_sweep_run_part(scene, sets, n_sets, g, n_grids, engine, rank, size, part,
                                      rank == 0 ? progress : NULL, err, n);
    else
        snprintf(err, n, "sweep: out of memory for %ld points", mine);
    /* agree: the largest status, from the lowest rank that has it; its message to all */
    MPI_Allreduce(&in, &out, 1, MPI_2INT, MPI_MAXLOC, MPI_COMM_WORLD);
    if (out.status != KC_OK) {
        char msg[1024] = "";
        if (rank == out.rank)
            snprintf(msg, sizeof msg, "%s", err);
        MPI_Bcast(msg, (int)sizeof msg, MPI_CHAR, out.rank, MPI_COMM_WORLD);
        if (out.rank != 0)
            snprintf(err, n, "MPI rank %d: %s", out.rank, msg);
        free(part);
        return out.status;
    }
    /* rank 0 receives rank r's rows into rows[r], rows[r + size], ...: a row-sized type whose
     * extent is size rows */
    MPI_Datatype row, strided;
    MPI_Type_contiguous((int)sizeof(kc_sweep_row), MPI_BYTE, &row);
    MPI_Type_create_resized(row, 0, (MPI_Aint)size * (MPI_Aint)sizeof(kc_sweep_row), &strided);
    MPI_Type_commit(&row);
    MPI_Type_commit(&strided);
    if (rank == 0) {
        for (long i = 0; i < mine; i++)
            rows[i * size] = part[i];
        for (int r = 1; r < size; r++)
            if (SHARE(r) > 0)
                MPI_Recv(&rows[r], (int)SHARE(r), strided, r, ROWS_TAG, MPI_COMM_WORLD,
                         MPI_STATUS_IGNORE);
    } else if (mine > 0) {
        MPI_Send(part, (int)mine, row, 0, ROWS_TAG, MPI_COMM_WORLD);
    }
#undef SHARE
    MPI_Type_free(&strided);
    MPI_Type_free(&row);
    free(part);
    return KC_OK;
}
