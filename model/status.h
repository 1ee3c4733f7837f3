/* The project's status codes: one table generates the enum and the text. The model reports
 * GSL's failures as these: GSL's error handler (which aborts by default) is off while model
 * code runs and the caller's is restored when it returns (model/gsl_quiet.h). */
#ifndef KC_STATUS_H
#define KC_STATUS_H

#define KC_STATUS_TABLE(X)                                                                         \
    X(KC_OK, 0, "ok")                                                                              \
    X(KC_EDOM, 1, "parameter outside its allowed range")                                          \
    X(KC_ENOTBISTABLE, 2, "segment is not bistable (lambda <= 0.5)")                              \
    X(KC_ERANGE, 3, "total length outside the feasible range of the chain")                       \
    X(KC_ENOCONV, 4, "numerical solver did not converge")                                         \
    X(KC_EUNSTABLE, 5, "state is not a stable energy minimum")                                    \
    X(KC_ENOMEM, 6, "out of memory")                                                              \
    X(KC_EINVARIANT, 7, "equilibrium invariant violated")                                         \
    X(KC_EIO, 8, "input/output error")                                                            \
    X(KC_ESCENE, 9, "invalid scene")                                                               \
    X(KC_EJUMPS, 10, "more jumps in one direction than a path records (KC_MAX_JUMPS = 16)")       \
    X(KC_ELOAD, 11, "segment load not finite, or its force has more monotone pieces than tracked (KC_MAX_INTERVALS = 12)")

typedef enum {
#define KC_STATUS_ENUM(name, code, text) name = code,
    KC_STATUS_TABLE(KC_STATUS_ENUM)
#undef KC_STATUS_ENUM
} kc_status;

const char *kc_strerror(int status);

#endif
