/* The actuation cycle of a two-segment driving module (paper section 3, figure 3b).
 *
 * Segment I is the one with the larger lambda (either order in the scene). Labelled
 * points, all exact equilibrium states:
 *   a   stretch start: both segments at state (0)
 *   g   landing state of the compress jump; the stretch path passes through it
 *   b   on the stretch path, zero force: I at state (0), II at state (1)
 *   c   stretch path, the state where the tracked minimum ends (start of the jump)
 *   d   landing state of the stretch jump; the compress path passes through it
 *   d*  on the compress path, zero force: I at state (1), II at state (0)
 *   e   compress start: both segments at state (1)
 *   f   compress path, the state where the jump starts
 * With loads on the segments (kc_chain_set_load) the states at the total lengths of b and
 * d* are shifted off the rest lengths (the chain force there is no longer zero): b and d*
 * are then the stretch and compress paths' states at those total lengths.
 * Phases (kc_phase, KC_PHASE_TABLE): I g->b->c (stretch, tail anchored), II c->d (jump),
 * III d->d*->f (compress, head anchored), IV f->g (jump). Cut-off lengths: l_I at c and l_II at d. Stroke:
 * l_t(c) - l_t(f).
 * Only discernible jumps count for the class and the points: a jump is discernible when
 * some segment length changes by at least min_jump (mm). With lambda = 1 a segment snaps by
 * a few hundredths of a mm when it leaves its contracted stop (E'' -> -inf at L0): a real
 * jump of the model, too small to reorganise the gait. */
#ifndef KC_CYCLE_H
#define KC_CYCLE_H

#include "model/chain.h"

#define KC_CYCLE_CLASS_TABLE(X)                                                                    \
    X(KC_CYCLE_VALID, "valid", "one jump per direction in the four-phase order")                  \
    X(KC_CYCLE_NO_JUMP, "no_jump", "no jump in at least one direction (paper 4.2 case i)")        \
    X(KC_CYCLE_MULTIPLE_JUMPS, "multiple_jumps", "several jumps in a direction (case ii)")        \
    X(KC_CYCLE_DEGENERATE, "degenerate", "identical segments (case iii)")                         \
    X(KC_CYCLE_IRREGULAR, "irregular", "one jump each, but not the order I extends / II contracts")

typedef enum {
#define KC_CYCLE_ENUM(name, text, doc) name,
    KC_CYCLE_CLASS_TABLE(KC_CYCLE_ENUM)
#undef KC_CYCLE_ENUM
    KC_CYCLE_N_CLASSES
} kc_cycle_class;

const char *kc_cycle_class_name(int cls);
const char *kc_cycle_class_doc(int cls);

enum { KC_PT_A, KC_PT_B, KC_PT_C, KC_PT_D, KC_PT_DSTAR, KC_PT_E, KC_PT_F, KC_PT_G, KC_N_POINTS };
extern const char *const kc_point_names[KC_N_POINTS]; /* "a", "b", "c", "d", "d*", ... */

/* The four phases of the cycle, in order: name, the points it runs from and to, its kind
 * ("stretch", "compress" or "jump"). A drive's phase is KC_PHASE_I_STRETCH while l_t rises,
 * KC_PHASE_II_STRETCH_JUMP during the stretch jump, and so on (kc_phase_of). */
#define KC_PHASE_TABLE(X)                                                                          \
    X(KC_PHASE_I_STRETCH, "I", KC_PT_G, KC_PT_C, "stretch")                                        \
    X(KC_PHASE_II_STRETCH_JUMP, "II", KC_PT_C, KC_PT_D, "jump")                                    \
    X(KC_PHASE_III_COMPRESS, "III", KC_PT_D, KC_PT_F, "compress")                                  \
    X(KC_PHASE_IV_COMPRESS_JUMP, "IV", KC_PT_F, KC_PT_G, "jump")

typedef enum {
#define KC_PHASE_ENUM(id, name, from, to, kind) id,
    KC_PHASE_TABLE(KC_PHASE_ENUM)
#undef KC_PHASE_ENUM
    KC_N_PHASES
} kc_phase;

typedef struct {
    const char *name; /* "I" .. "IV" */
    int from, to;     /* KC_PT_*: the phase runs from point `from` to point `to` */
    const char *kind; /* "stretch", "jump", "compress" */
} kc_phase_info;
extern const kc_phase_info kc_phases[KC_N_PHASES];

/* The phase of a drive moving in direction (KC_STRETCH or KC_COMPRESS), jumping (1) or on a
 * branch (0). */
kc_phase kc_phase_of(int direction, int jumping);
/* 1 when phase (a kc_phase) is a jump (II or IV), else 0. */
int kc_phase_is_jump(int phase);

typedef struct {
    int present;   /* 0 when the paths do not pass through this point */
    double lt;     /* mm */
    double l[2];   /* chain order (as in the scene), mm */
} kc_cycle_point;

typedef struct {
    int cls;                 /* kc_cycle_class */
    int seg_I, seg_II;       /* chain indices of segment I (larger lambda) and II */
    kc_cycle_point pt[KC_N_POINTS];
    double lt_min, lt_max;   /* l_t at the compress and the stretch jump, mm (valid only) */
    double stroke;           /* lt_max - lt_min, mm */
    double cutoff[2];        /* cut-off lengths of I (at c) and II (at d), mm */
} kc_cycle;

/* Trace both paths of a two-segment chain (exact jumps, sampling step in mm, 0 = events
 * only) and extract the cycle. The paths are returned for output; free them with
 * kc_path_free. Returns KC_EDOM if c->n != 2, else the tracing status (the class is set
 * even when tracing fails, e.g. for degenerate chains). */
int kc_cycle_trace(const kc_chain *c, double step, double min_jump, kc_path *stretch,
                   kc_path *compress, kc_cycle *cy);

/* 1 when some segment length changes by at least min_jump (mm) in the jump. */
int kc_jump_discernible(const kc_jump *j, int n, double min_jump);

#endif
