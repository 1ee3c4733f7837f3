/* Minimal test harness: CHECK(cond), CHECK_NEAR(a, b, tol), CHECK_REL(a, b, rtol).
 * Each test file ends with `return check_report();`, which prints "N passed, M failed". */
#ifndef KC_CHECK_H
#define KC_CHECK_H

#include <math.h>
#include <stdio.h>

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

static inline int check_report(void)
{
    printf("%d passed, %d failed\n", check_pass_, check_fail_);
    return check_fail_ ? 1 : 0;
}

#endif
