/* Minimal test harness: CHECK(cond), CHECK_NEAR(a, b, tol), CHECK_REL(a, b, rtol), and named
 * cases. A test file lists its cases (functions void f(void)) in order and hands them to
 * check_main, which runs them and returns the exit status:
 *
 *     static const check_case cases[] = {CHECK_CASE(test_states), CHECK_CASE(test_inverse)};
 *     int main(int argc, char **argv) { return check_main(argc, argv, cases, CHECK_COUNT(cases)); }
 *
 * check_run is the same with a set-up run once before the first selected case (nonzero:
 * stop, exit 1) and a tear-down run once after the last one; either may be NULL, and their
 * checks count like a case's.
 *
 * Command line of every test binary:  test_x [--list] [FILTER...]
 *   no FILTER   every case, in the order of the list
 *   FILTER      the case of that name; else, when FILTER holds * or ?, the cases whose whole
 *               name matches it as a glob (* any characters, ? one); else the cases whose
 *               name contains it. With several FILTERs the cases any of them selects, still
 *               in list order. A FILTER that selects nothing is an error (exit 2): a typo
 *               must not pass as "0 failed".
 *   --list      the case names, one a line, and exit 0
 * Each case prints "NAME: N passed, M failed (T s)" after it ran (a failed check's message,
 * on stderr, comes before); the last line is the total "N passed, M failed". Exit 0 when no
 * check failed, 1 when one did, 2 for a bad command line. The data files are found from any
 * working directory: KC_SOURCE_DIR (a string literal, from CMake) is the source tree, and
 * KC_SRC("scenes/prototype.cfg") is a file in it. */
#ifndef KC_CHECK_H
#define KC_CHECK_H

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#ifndef KC_SOURCE_DIR
#define KC_SOURCE_DIR "." /* tests/CMakeLists.txt defines it; "." runs from the source root */
#endif
#define KC_SRC(path) KC_SOURCE_DIR "/" path

static int check_pass_, check_fail_;

#define CHECK(cond)                                                                                \
    do {                                                                                           \
        if (cond) {                                                                                \
            check_pass_++;                                                                         \
        } else {                                                                                   \
            check_fail_++;                                                                         \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);               \
        }                                                                                          \
    } while (0)

#define CHECK_NEAR(a, b, tol)                                                                      \
    do {                                                                                           \
        double a_ = (a), b_ = (b), t_ = (tol);                                                     \
        if (fabs(a_ - b_) <= t_) {                                                                 \
            check_pass_++;                                                                         \
        } else {                                                                                   \
            check_fail_++;                                                                         \
            fprintf(stderr, "%s:%d: %s = %.17g, %s = %.17g, |diff| %.3g > %.3g\n", __FILE__,      \
                    __LINE__, #a, a_, #b, b_, fabs(a_ - b_), t_);                                  \
        }                                                                                          \
    } while (0)

#define CHECK_REL(a, b, rtol) CHECK_NEAR(a, b, (rtol) * fmax(fabs(a), fabs(b)))

/* dir/name in one of 16 rotating buffers (a case may hold several paths at once). */
static inline const char *check_file_in(const char *dir, const char *name)
{
    static char p[16][1024];
    static int k;
    k = (k + 1) % 16;
    snprintf(p[k], sizeof p[k], "%s/%s", dir, name);
    return p[k];
}

static inline int check_report(void)
{
    printf("%d passed, %d failed\n", check_pass_, check_fail_);
    return check_fail_ ? 1 : 0;
}

/* ---- named cases ------------------------------------------------------------------------ */

typedef struct {
    const char *name;
    void (*fn)(void);
} check_case;

#define CHECK_CASE(fn) {#fn, fn}
#define CHECK_COUNT(array) (sizeof(array) / sizeof(array)[0])

/* 1 when the whole of s matches the glob p (* any characters, ? one character). */
static inline int check_glob_(const char *p, const char *s)
{
    for (; *p; p++, s++) {
        if (*p == '*') {
            for (;; s++) {
                if (check_glob_(p + 1, s))
                    return 1;
                if (!*s)
                    return 0;
            }
        }
        if (!*s || (*p != '?' && *p != *s))
            return 0;
    }
    return !*s;
}

static inline int check_selects_(const char *filter, const char *name, const check_case *cases,
                                 size_t n)
{
    for (size_t k = 0; k < n; k++)
        if (!strcmp(filter, cases[k].name))
            return !strcmp(filter, name); /* a case's exact name: that case alone */
    if (strpbrk(filter, "*?"))
        return check_glob_(filter, name);
    return strstr(name, filter) != NULL;
}

static inline double check_now_(void)
{
    struct timespec ts;
    if (!timespec_get(&ts, TIME_UTC))
        return 0;
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Runs fn (a case, the set-up or the tear-down) and prints its line; returns fn's result
 * for a set-up (int), 0 otherwise. */
static inline int check_one_(const char *name, void (*fn)(void), int (*setup)(void))
{
    int p0 = check_pass_, f0 = check_fail_, rc = 0;
    double t0 = check_now_();
    if (setup)
        rc = setup();
    else
        fn();
    printf("%s: %d passed, %d failed (%.2f s)\n", name, check_pass_ - p0, check_fail_ - f0,
           check_now_() - t0);
    fflush(stdout);
    return rc;
}

static inline int check_run(int argc, char **argv, const check_case *cases, size_t n,
                            int (*setup)(void), void (*teardown)(void))
{
    const char *prog = argc > 0 && argv[0] ? argv[0] : "test";
    int nf = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--list")) {
            for (size_t k = 0; k < n; k++)
                printf("%s\n", cases[k].name);
            return 0;
        }
        if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) {
            printf("usage: %s [--list] [FILTER...]\n"
                   "  runs the case named FILTER, else the cases matching it as a glob (with * or\n"
                   "  ?), else those whose name contains it; all cases without a FILTER;\n"
                   "  --list prints the case names\n",
                   prog);
            return 0;
        }
        if (argv[i][0] == '-' && argv[i][1] != '\0') {
            fprintf(stderr, "%s: unknown option %s (allowed: --list, --help, or FILTER...)\n",
                    prog, argv[i]);
            return 2;
        }
        nf++;
    }
    for (int i = 1; i < argc; i++) {
        size_t k = 0;
        while (k < n && !check_selects_(argv[i], cases[k].name, cases, n))
            k++;
        if (k == n) {
            fprintf(stderr, "%s: no case matches \"%s\" (%s --list names the %zu cases)\n", prog,
                    argv[i], prog, n);
            return 2;
        }
    }
    int ran = 0;
    for (size_t k = 0; k < n; k++) {
        int sel = nf == 0;
        for (int i = 1; i < argc && !sel; i++)
            sel = check_selects_(argv[i], cases[k].name, cases, n);
        if (!sel)
            continue;
        if (!ran++ && setup && check_one_("(setup)", NULL, setup)) {
            fprintf(stderr, "%s: the set-up failed\n", prog);
            return 1;
        }
        check_one_(cases[k].name, cases[k].fn, NULL);
    }
    if (teardown)
        check_one_("(teardown)", teardown, NULL);
    return check_report();
}

static inline int check_main(int argc, char **argv, const check_case *cases, size_t n)
{
    return check_run(argc, argv, cases, n, NULL, NULL);
}

#endif
