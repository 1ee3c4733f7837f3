/* Benchmark of the start-up of the `crawl` tool against a bare C program (README "Start-up
 * time").
 *
 *   bench_startup [--crawl BINARY] [--bare BINARY] [--against BINARY] [--reps N]
 *                 [--out FILE.csv]
 *
 * Run from the source root (the commands read scenes/prototype.cfg). Cases, each a whole
 * process (posix_spawn to waitpid, CLOCK_MONOTONIC; stdout and stderr on /dev/null):
 *   bare      build/bench_bare, `int main(void) { return 0; }` built with the project: the
 *             floor (the kernel's exec, the dynamic loader, libc)
 *   help      crawl --help
 *   version   crawl --version
 *   path      crawl path scenes/prototype.cfg --json (the target: within 2.5 x bare)
 *   against   the same with --against BINARY (another build of crawl), when given: a change
 *             measured side by side with what it changes, in the same rounds
 * Paired: every round runs each case once, in an order rotated from round to round, and the
 * ratio of each case to the bare run of the same round is taken; reported are the medians of
 * the times and of those ratios over N rounds (--reps, default 300) after 10 untimed ones.
 * BINARY defaults to crawl and bench_bare beside this executable. A case that fails in the
 * first round is left out (e.g. --version of a crawl older than it).
 *
 * Output: a Markdown table on stdout; the same numbers as CSV in --out (default
 * bench_startup.csv in the current directory), written to FILE.tmp and renamed.
 * Exit status: 0 ok (the path target met or not: see the table), 1 a command failed, 2 usage,
 * 3 output error. */
#define _POSIX_C_SOURCE 200809L

#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define TARGET_RATIO 2.5

extern char **environ;

enum { EXIT_OK = 0, EXIT_FAILED = 1, EXIT_USAGE = 2, EXIT_IO = 3 };
enum { BARE, HELP, VERSION, PATH, AGAINST, N_CASES };
static const char *const case_name[N_CASES] = {"bare", "help", "version", "path", "against"};

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* One whole process: its wall time in s, or -1 when it could not run or exited non-zero. */
static double time_one(char *const argv[])
{
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
    pid_t pid;
    int st;
    double t0 = now();
    int rc = posix_spawn(&pid, argv[0], &fa, NULL, argv, environ);
    if (rc == 0 && waitpid(pid, &st, 0) == pid) {
        double t = now() - t0;
        posix_spawn_file_actions_destroy(&fa);
        return WIFEXITED(st) && WEXITSTATUS(st) == 0 ? t : -1.0;
    }
    posix_spawn_file_actions_destroy(&fa);
    return -1.0;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* DIR/NAME, DIR the directory of this executable */
static void beside_me(char *out, size_t n, const char *name)
{
    char self[4096];
    ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
    self[len > 0 ? len : 0] = '\0';
    char *slash = strrchr(self, '/');
    if (slash)
        slash[1] = '\0';
    snprintf(out, n, "%s%s", slash ? self : "./", name);
}

int main(int argc, char **argv)
{
    char crawl[4096], bare[4096], against[4096] = "";
    const char *out = "bench_startup.csv";
    int reps = 300;
    beside_me(crawl, sizeof crawl, "crawl");
    beside_me(bare, sizeof bare, "bench_bare");
    for (int i = 1; i < argc; i++) {
        int more = i + 1 < argc;
        if (!strcmp(argv[i], "--crawl") && more)
            snprintf(crawl, sizeof crawl, "%s", argv[++i]);
        else if (!strcmp(argv[i], "--bare") && more)
            snprintf(bare, sizeof bare, "%s", argv[++i]);
        else if (!strcmp(argv[i], "--against") && more)
            snprintf(against, sizeof against, "%s", argv[++i]);
        else if (!strcmp(argv[i], "--out") && more)
            out = argv[++i];
        else if (!strcmp(argv[i], "--reps") && more && (reps = atoi(argv[++i])) > 0)
            continue;
        else {
            fprintf(stderr, "usage: bench_startup [--crawl BINARY] [--bare BINARY] "
                            "[--against BINARY] [--reps N] [--out FILE.csv]\n(N > 0; run from "
                            "the source root)\n");
            return EXIT_USAGE;
        }
    }
    char scene[] = "scenes/prototype.cfg", path_cmd[] = "path", json[] = "--json",
         help[] = "--help", version[] = "--version";
    char *cmds[N_CASES][5] = {{bare, NULL},
                              {crawl, help, NULL},
                              {crawl, version, NULL},
                              {crawl, path_cmd, scene, json, NULL},
                              {against, path_cmd, scene, json, NULL}};
    double *t[N_CASES], *ratio[N_CASES];
    for (int c = 0; c < N_CASES; c++) {
        t[c] = malloc((size_t)reps * sizeof **t);
        ratio[c] = malloc((size_t)reps * sizeof **ratio);
        if (!t[c] || !ratio[c]) {
            fprintf(stderr, "bench_startup: out of memory\n");
            return EXIT_FAILED;
        }
    }
    /* a case that fails in the first round is left out (an older crawl without --version);
     * bare and path must run */
    int on[N_CASES];
    for (int c = 0; c < N_CASES; c++) {
        on[c] = (c != AGAINST || against[0]) && time_one(cmds[c]) >= 0;
        if (!on[c] && (c != AGAINST || against[0]))
            fprintf(stderr, "bench_startup: %s %s failed: %s\n", cmds[c][0],
                    cmds[c][1] ? cmds[c][1] : "",
                    c == BARE || c == PATH || c == AGAINST
                        ? "stopped (a crawl binary? run from the source root)"
                        : "left out");
    }
    if (!on[BARE] || !on[PATH] || (against[0] && !on[AGAINST]))
        return EXIT_FAILED;
    for (int r = -10; r < reps; r++) {
        double round[N_CASES] = {0};
        for (int k = 0; k < N_CASES; k++) {
            int c = (k + (r < 0 ? 0 : r)) % N_CASES; /* rotated order */
            if (on[c] && (round[c] = time_one(cmds[c])) < 0) {
                fprintf(stderr, "bench_startup: %s %s failed\n", cmds[c][0],
                        cmds[c][1] ? cmds[c][1] : "");
                return EXIT_FAILED;
            }
        }
        if (r < 0)
            continue;
        for (int c = 0; c < N_CASES; c++) {
            t[c][r] = round[c];
            ratio[c][r] = round[c] / round[BARE];
        }
    }
    double med_t[N_CASES], med_ratio[N_CASES];
    for (int c = 0; c < N_CASES; c++) {
        med_t[c] = on[c] ? median(t[c], reps) : NAN;
        med_ratio[c] = on[c] ? median(ratio[c], reps) : NAN;
    }
    printf("crawl: %s, %d paired rounds\n\n| case | median ms | median ratio to bare |\n"
           "|---|---|---|\n", crawl, reps);
    for (int c = 0; c < N_CASES; c++)
        if (on[c])
            printf("| %s | %.3f | %.2f |\n", case_name[c], 1e3 * med_t[c], med_ratio[c]);
    printf("\ntarget: path within %.1f x bare: %s\n", TARGET_RATIO,
           med_ratio[PATH] <= TARGET_RATIO ? "met" : "not met");
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp", out);
    FILE *f = fopen(tmp, "w");
    int ok = f != NULL;
    if (f) {
        fprintf(f, "case,rounds,median_ms,median_ratio_to_bare\n");
        for (int c = 0; c < N_CASES; c++)
            if (on[c])
                fprintf(f, "%s,%d,%.6f,%.6f\n", case_name[c], reps, 1e3 * med_t[c],
                        med_ratio[c]);
        ok = fclose(f) == 0 && rename(tmp, out) == 0;
    }
    if (!ok) {
        perror(out);
        remove(tmp);
        return EXIT_IO;
    }
    printf("CSV: %s\n", out);
    for (int c = 0; c < N_CASES; c++) {
        free(t[c]);
        free(ratio[c]);
    }
    return EXIT_OK;
}
