/* Equilibrium paths of n Kresling segments in series driven by their total length
 * (paper appendix). Lengths in mm, forces in N (K dE/dl), stiffness in N/mm.
 *
 * The chain minimises E_t = sum_i [K_i E_i(l_i) + U_i(l_i)] subject to sum_i l_i = l_t and
 * the hard stops lo_i <= l_i <= hi_i, where U_i is an optional extra energy on segment i's
 * length (N mm; e.g. its anchors pressed against the pipe wall, kc_chain_set_load; U_i = 0
 * by default). Segment i's force is F_i = K_i E_i' + U_i' (N) and its stiffness
 * h_i = K_i E_i'' + U_i'' (N/mm). A state is a local minimum: the free segments carry one
 * common force F, a segment on its lower stop has F_i(lo) >= F, on its upper stop
 * F_i(hi) <= F, and the Hessian restricted to {sum dl = 0} over the free segments is
 * positive definite (at most one free segment may then have negative stiffness).
 *
 * Two tracking methods share this interface:
 *  - exact (the default): continuation between events, each located to full precision:
 *    a stop engages or releases, a segment crosses an inflection of its energy (a root of
 *    h_i) or a break of its load (contact onset or release), or the tracked minimum ends
 *    at a fold (det of the constrained Hessian = 0). A jump's l_t
 *    does not depend on the sampling step.
 *  - stepping (the appendix's plain algorithm, kept as the reference): at each l_t step,
 *    a local descent minimisation warm-started from the previous minimum; a jump is
 *    reported at the first step whose minimum lies in another basin. */
#ifndef KC_CHAIN_H
#define KC_CHAIN_H

#include "model/kresling.h"

#define KC_CHAIN_MAX 8
#define KC_MAX_JUMPS 16
#define KC_MAX_INTERVALS 12   /* monotone pieces of one segment's force F_i (with its load) */
#define KC_LOAD_MAX_BREAKS 4  /* breaks of one load */

/* An extra energy on one segment's length l (mm): *U (N mm), *dU = dU/dl (N) and
 * *d2U = d2U/dl2 (N/mm), all three always written. U must be C1 on [lo, hi]; its second
 * derivative may jump only at the breaks. Returns 0 (KC_OK) or a status, which the solver
 * reports (kc_chain_set_load evaluates the load on its scan grid; a failure later, inside a
 * trace, makes the values NaN and the trace fails with KC_ENOCONV or KC_EINVARIANT). The
 * function must be deterministic and may be called from several threads on one chain. */
typedef int (*kc_load_fn)(const void *ctx, double l, double *U, double *dU, double *d2U);

typedef struct {
    kc_load_fn eval;   /* NULL: no load */
    const void *ctx;   /* passed to eval; must outlive every use of the chain (not copied) */
    int n_breaks;      /* 0..KC_LOAD_MAX_BREAKS */
    double breaks[KC_LOAD_MAX_BREAKS]; /* mm, strictly ascending: where U'' may jump (contact
                                        * onset or release); those outside (lo, hi) are
                                        * ignored */
} kc_seg_load;

typedef struct {
    int n;
    kc_segment seg[KC_CHAIN_MAX];
    double lt_contracted; /* sum of state (0) lengths: start of the stretch path, mm */
    double lt_extended;   /* sum of state (1) lengths: start of the compress path, mm */
    double force_scale;   /* N, largest |F_i| at an inflection (of K E, and of K E + U when
                           * loaded): scale for tolerances */
    /* private: the loads and the monotone pieces of each segment's force, set by
     * kc_chain_init and kc_chain_set_load */
    kc_seg_load load[KC_CHAIN_MAX];
    int n_loaded;                                     /* segments with a load */
    int n_iv[KC_CHAIN_MAX];                           /* pieces of F_i */
    double iv[KC_CHAIN_MAX][KC_MAX_INTERVALS + 1];    /* their ends, lo .. hi, mm */
    signed char iv_sign[KC_CHAIN_MAX][KC_MAX_INTERVALS]; /* +1 F_i rises, -1 falls */
} kc_chain;

/* Build a chain of n bistable segments (already initialised), without loads. KC_EDOM if n
 * is outside 1..KC_CHAIN_MAX, KC_ENOTBISTABLE if a segment is monostable. */
int kc_chain_init(kc_chain *c, const kc_segment *segs, int n);

/* Put the extra energy `load` on segment i's length (load NULL or load->eval NULL: none),
 * replacing any earlier one; the structure is copied, its ctx is not. Recomputes the
 * monotone pieces of F_i: the roots of h_i = K E'' + U'' (scanned on a grid between the
 * breaks, with geometric points next to the ends, extrema of |h_i| between grid points
 * examined too; refined by Brent) and the breaks themselves; and the force scale.
 * Returns KC_OK; KC_EDOM (i outside 0..n-1, n_breaks outside 0..KC_LOAD_MAX_BREAKS,
 * breaks not finite or not strictly ascending), KC_ELOAD (more than KC_MAX_INTERVALS
 * pieces, or a load value not finite) or the status of a failing eval; on failure the
 * segment is left without a load. Cost: 336 load evaluations per smooth piece between
 * breaks (the prototype with one contact break per segment: 2 746 in all, and then about
 * 4 600 per stretch + compress pair of exact events-only traces), so eval should be cheap
 * (a closed form or an interpolation table, not a fresh iterative solve). */
int kc_chain_set_load(kc_chain *c, int i, const kc_seg_load *load);

/* Segment i's energy K E + U (N mm), force F_i (N) and stiffness h_i (N/mm) at length l
 * (mm), with its load; any output may be NULL. */
void kc_chain_segment(const kc_chain *c, int i, double l, double *E, double *F, double *h);

enum { KC_STRETCH = 1, KC_COMPRESS = -1 };
enum { KC_JUMP_FOLD = 1, KC_JUMP_RELEASE = 2, KC_JUMP_STEP = 3 };

typedef struct {
    double lt;                  /* total length, mm */
    double l[KC_CHAIN_MAX];     /* segment lengths, mm */
    double E;                   /* total energy sum K_i E_i + U_i, N mm */
    double F;                   /* chain force, N (common force of the free segments) */
    int stop[KC_CHAIN_MAX];     /* -1 on the lower stop, +1 on the upper stop, 0 free */
    int n_negative;             /* free segments with negative stiffness */
    int stable;                 /* passed the KKT and constrained-Hessian check */
    int jump_start;             /* 1: the end of a branch where a jump starts (a fold is
                                 * marginally stable by definition) */
    signed char piece[KC_CHAIN_MAX]; /* private: 1 + the piece of F_i a free segment is on
                                 * (0: unknown); a state on a load break takes the
                                 * stiffness of that side */
} kc_sample;

typedef struct {
    int direction;              /* KC_STRETCH or KC_COMPRESS */
    int kind;                   /* KC_JUMP_FOLD, KC_JUMP_RELEASE (exact), KC_JUMP_STEP */
    double lt;                  /* mm */
    kc_sample before, after;
} kc_jump;

typedef struct {
    int direction;
    double lt_start, lt_end;    /* mm */
    int n_samples;
    long cap;                   /* samples allocated (model/grow.h) */
    kc_sample *samples;         /* in path order; jumps appear as before/after pairs */
    int n_jumps;
    kc_jump jumps[KC_MAX_JUMPS];
    int status;                 /* KC_OK, or why tracing stopped early (samples so far kept) */
    double max_force_residual;  /* N, worst |F_i - F| over free segments of all samples */
    int max_negative;           /* most negative-stiffness free segments in any sample */
} kc_path;

typedef struct {
    int exact;                  /* 1: event-located jumps; 0: plain stepping */
    double step;                /* mm, sampling step; 0 with exact = events only */
    int n_extra;                /* extra total lengths to sample exactly, mm */
    const double *extra;
} kc_path_opts;

/* Trace the stretch (from all contracted) or compress (from all extended) path; with loads
 * the start is the minimum reached from the rest lengths at that total length (as
 * kc_tracker_start). Returns KC_OK, KC_ENOMEM, KC_ENOCONV, KC_EUNSTABLE (a landing or a
 * loaded start failed its check) or KC_EINVARIANT. kc_path_free releases the samples (safe on a zeroed path). */
int kc_path_trace(const kc_chain *c, int direction, const kc_path_opts *o, kc_path *p);
void kc_path_free(kc_path *p);

/* Incremental tracking along the hysteretic equilibrium (a drive that goes back and forth):
 * the state follows its branch in whichever direction l_t moves and jumps where the branch
 * ends, exactly as kc_path_trace does. The state may be read: lt, F, l[], stop[] and br[]
 * (a caller compares states: sim/engine/drive.c); the rest is private, and only the functions
 * below change any field. */
typedef struct {
    const kc_chain *c;
    double lt, F;
    double l[KC_CHAIN_MAX];
    int stop[KC_CHAIN_MAX];
    int br[KC_CHAIN_MAX];
    int leader;
    int ev_valid, ev, ev_who, ev_dirF, ev_dir;
    double ev_s, ev_F, ev_lt;
} kc_tracker;

/* Start with every segment at state (0) (direction KC_STRETCH) or (1) (KC_COMPRESS); with
 * loads, the energy minimum reached from those lengths at the same total length (returns
 * KC_ENOCONV or KC_EUNSTABLE if it cannot be found; KC_OK otherwise). */
int kc_tracker_start(kc_tracker *t, const kc_chain *c, int direction);
/* Move to total length lt (mm) in [lt_contracted, lt_extended] (else KC_ERANGE). Jumps on
 * the way are recorded in events->jumps (events may be NULL); free it with kc_path_free. */
int kc_tracker_move(kc_tracker *t, double lt, kc_path *events);
void kc_tracker_sample(const kc_tracker *t, kc_sample *s);
/* The lengths l[0..n) (mm) of the current state and its total length, without the checks
 * and energies of kc_tracker_sample (the state was verified when its branch was entered). */
double kc_tracker_lengths(const kc_tracker *t, double *l);

/* Check a state: KKT conditions (force residual returned in *resid, N) and the
 * constrained Hessian (Cholesky); fills s->F, s->E, s->n_negative, s->stable. */
int kc_state_check(const kc_chain *c, kc_sample *s, double *resid);

/* Total energy E_t (N mm) of the lengths l; no feasibility check. */
double kc_chain_energy(const kc_chain *c, const double *l);

#endif
