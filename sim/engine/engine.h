/* The engine: the robot crawling in the pipe, cycle by cycle (`crawl run`), behind one
 * handle (kc_engine) in the style of Box2D v3 and REBOUND: a definition as plain data
 * (sim/engine/def.h, filled by kc_def_default or from a scene file by sim/io/scene.h), an
 * opaque handle that owns the chain, the drives, the ODE world and what one run leaves for
 * the next, results as plain data, and observers called at every time step.
 *
 * The drive moves l_t as a triangle wave lt_min -> lt_max -> lt_min, one cycle per
 * drive.cycle_time; the segment lengths follow the hysteretic equilibrium path (the branch
 * depends on the history); a jump takes drive.snap_time, during which l_t is held and the
 * lengths move linearly from the branch's end to the landing state (the drive clock waits,
 * so a cycle lasts cycle_time plus its snaps). Two engines move the robot's rigid pose:
 * "analytic" (the ideal gait of model/gait.h, no ODE) and "ode" (contacts and friction in
 * the pipe world of sim/world.h). Phases: I stretch, II stretch jump, III compress,
 * IV compress jump. Units: mm, s, N. */
#ifndef KC_ENGINE_H
#define KC_ENGINE_H

#include "model/anchor.h"
#include "model/chain.h"
#include "model/cycle.h"
#include "model/elastic.h"
#include "model/gait.h"
#include "sim/engine/profile.h"
#include "sim/engine/limits.h" /* KC_RUN_MAX_CYCLES, the bounds checked before a run */
#include "sim/engine/anchors.h"
#include "sim/engine/def.h"
#include "sim/engine/error.h"

#define KC_RUN_MAX_WARNINGS 6
/* A quasi-static ODE run is trusted while the restart force of the scaled inertia at the
 * drive's speed (KC_WORLD_QS_INERTIA m v / KC_WORLD_QS_DT_REF, the force where the holder
 * changes and the robot starts from rest) is at most this share of the holding anchors'
 * friction capacity mu N (measured on the prototype against the analytic ideal gait, which has
 * no inertia: 0.005 % at a share of 5e-4 (cycle 6.7 s), 0.15 % at 1.7e-3 (2 s), 0.3 % at 5e-3
 * (0.67 s), 1.1 % at 1.7e-2 (0.2 s), 2.4 % at 5e-2 (0.067 s)). */
#define KC_RUN_QS_DRAG_SHARE 1e-2
/* ... and while drive.dt resolves the cycle: at most cycle_time / this (prototype: -0.13 % at
 * dt = 1/400 of the cycle, -1 % at 1/100, -2.5 % at 1/33, -16 % at 1/7). */
#define KC_RUN_DT_PER_CYCLE 400.0

typedef struct {
    double time;                      /* s, duration of the cycle (snaps included) */
    double gait;                      /* mm, head advance over the cycle */
    double tail;                      /* mm, tail advance over the cycle */
    double backward;                  /* mm, backward head motion during phase IV (>= 0) */
    double slip_axial[KC_CHAIN_MAX];  /* mm, sliding distance along the pipe, per segment */
    double slip_circ[KC_CHAIN_MAX];   /* mm, sliding distance around the pipe, per segment */
    int holder[4];                    /* segment whose anchors held most of phase I..IV, -1 */
} kc_cycle_stats;

/* Contact groups of the budget: the anchors of segment i are group i (0 .. KC_CHAIN_MAX - 1),
 * the rim of plate k is group KC_GROUP_RIM + k. */
#define KC_GROUP_RIM KC_CHAIN_MAX
#define KC_MAX_GROUPS (KC_CHAIN_MAX + KC_CHAIN_MAX + 1)

/* Where a phase's motion goes, per cycle (mean over the cycles run): phases I .. IV, II and
 * IV the jumps alone (from the branch's end to the landing: the snap frames), the drive's
 * over-stretch after the stretch jump in I and its over-compression after the compress jump
 * in III. */
typedef struct {
    double time;                       /* s per cycle in this phase */
    double head, tail;                 /* mm advanced per cycle */
    double slip_axial[KC_MAX_GROUPS];  /* mm slid along the pipe per cycle, per group */
    double slip_circ[KC_MAX_GROUPS];   /* mm slid around the pipe per cycle, per group */
    double normal[KC_MAX_GROUPS];      /* N, the group's mean normal force over the phase */
    double stick_fraction;             /* share of the phase's time some group held (its
                                          touching tips sliding below the hold tolerance) */
} kc_phase_budget;

typedef struct {
    int path_status;                  /* two segments: kc_cycle_trace's status, else -1 */
    kc_cycle cy;                      /* two segments: the cycle (filled even when the run
                                         fails later, e.g. for want of a valid cycle) */
    int n_jumps[2];                   /* discernible jumps (path.min_jump): stretch, compress */
    int ode;                          /* 1: engine "ode" ran */
    int n_cycles;
    kc_cycle_stats *cycle;            /* n_cycles entries (malloc'd; kc_run_free) */
    double gait_mean, gait_sd;        /* mm */
    double gait_ideal;                /* mm, mean gait of the analytic engine */
    double speed;                     /* mm/s, head advance / time over all cycles */
    double cycle_time;                /* s, mean simulated cycle duration */
    double slip_axial[KC_CHAIN_MAX];  /* mm per cycle, mean, per segment */
    double slip_circ[KC_CHAIN_MAX];   /* mm per cycle */
    int coupled;                      /* 1: the paths, cycle and drive carry the wall's push
                                         on the elastic anchors (scene key coupling) */
    int has_anchors[KC_CHAIN_MAX];
    double normal_max[KC_CHAIN_MAX];  /* N, largest normal force of one tip (engine shown) */
    double foam_max[KC_CHAIN_MAX];    /* mm, largest foam compression (rigid: interference) */
    double contact_radius_max[KC_CHAIN_MAX]; /* mm, largest radius of a contact point (rigid
                                         anchors pass the wall; elastic ones stop on it) */
    double bend[KC_CHAIN_MAX];        /* rad, anchor bend angle in use */
    double cutoff[KC_CHAIN_MAX];      /* mm, cut-off the bend was designed for (NAN: given) */
    double lt_min, lt_max;            /* mm, drive range */
    kc_phase_budget budget[KC_N_PHASES]; /* phases I .. IV (kc_phase; engine shown) */
    int has_group[KC_MAX_GROUPS];     /* the group exists (anchors on the segment, a plate) */
    double spin;                      /* rad per cycle, mean turn of the robot about the axis */
    double snap_duration[2];          /* s, mean duration of the dynamic snaps (dynamics =
                                         "dynamic", ode): stretch, compress; NAN: prescribed */
    double snap_handoff;              /* mm, the largest oscillation a dynamic snap still had
                                         when it handed back to the quasi-static branch (at
                                         the drive's turning point); NAN: prescribed */
    double recoil;                    /* mm per cycle: the ideal engine's head motion while no
                                         group holds (the plates recoil about the centre of
                                         mass in the jumps) */
    kc_stages stages;                 /* path, anchor_design, kinematics, analytic, ode, trace */
    long steps;                       /* time steps of the engine that counts */
    long ode_messages;                /* steps taken with ODE's best guess at a degenerate
                                         constraint problem, after every retry (world.h
                                         lcp_unresolved) */
    long lcp_retries;                 /* solves repeated with more regularisation after an
                                         ODE message (world.h), most of them cured */
    long steps_ideal;                 /* time steps of the analytic engine */
    long kin_cycles;                  /* cycles whose kinematics were computed (the engine
                                         that counts); the others replayed a computed one */
    /* Why the result is not to be trusted (empty: nothing found): the gait beyond what the
     * drive range allows, no jump reached, a quasi-static drive too fast for the scaled
     * inertia, time steps too coarse for the cycle. Each one line, with the keys to change. */
    int n_warnings;
    char warnings[KC_RUN_MAX_WARNINGS][320];
} kc_run_result;

/* ---- observers: called at the end of every time step of the engine that counts (ode, else
 * the analytic one), in time order. Pointers in a kc_step are valid during the call only. */
typedef struct {
    double t;                  /* s, simulated time at the end of the step */
    int phase;                 /* 0..3: I stretch, II stretch jump, III compress, IV compress jump */
    int cycle;                 /* 0-based cycle the step belongs to */
    int cycle_end;             /* 1: the last step of that cycle */
    double lt;                 /* mm, total length */
    int n_segments;
    const double *l;           /* mm, segment lengths */
    const double *anchor_radius; /* mm, largest tip radius per segment (0: no anchors) */
    double tail, head;         /* mm, tail and head plate positions along the pipe */
    double theta;              /* rad, the robot's turn about the pipe axis */
    const int *contact;        /* per segment: 1 when a tip touches */
    const double *normal;      /* N, summed over the segment's touching tips */
    const double *friction;    /* N, axial friction, summed */
    const double *slip;        /* mm/s, axial sliding speed, mean over touching tips */
    const double *slip_circ;   /* mm/s, circumferential sliding speed */
    unsigned sliding;          /* bit g: contact group g (as in kc_phase_budget) slides:
                                  touching, faster than the hold tolerance */
    const kc_shape *shape;     /* the robot's shape at the step (model/gait.h, robot frame:
                                  plates and tips; world: axial tail + (x - x_tail), angle
                                  theta + the shape's) */
} kc_step;

typedef struct {
    /* before the first step (may be NULL): n_segments of the run; nonzero stops the run
     * with that status */
    int (*begin)(void *user, int n_segments);
    /* after every step (may be NULL); nonzero stops the run with that status (KC_EIO,
     * KC_ENOMEM, ...) */
    int (*step)(void *user, const kc_step *s);
    void *user;
} kc_observer;

/* ---- the engine handle
 * One handle per thread: a handle is used by one thread at a time; different handles may run
 * in parallel threads (the model, GSL and ODE calls they make are thread-safe; ODE's
 * initialisation is reference-counted under a lock and every world steps with its own
 * threading object, sim/engine/world.c; tests/test_kcrawl.c runs two in two threads). A
 * handle keeps what a run leaves for the next run of the same design (a sweep over friction,
 * foam or mass, a fit of such keys): the paths and cycle of the last segments and the
 * kinematic sequence of the last drive of each engine; a run reuses them when their inputs
 * are equal (byte for byte) and gives the same result as a fresh handle. */
typedef struct kc_engine kc_engine;
/* A new handle, or NULL when out of memory. */
kc_engine *kc_engine_create(void);
/* Release a handle (NULL: nothing). */
void kc_engine_destroy(kc_engine *e);
/* Run the definition: r (cleared first; release with kc_run_free, also after a failure),
 * observers obs[0..n_obs) (NULL, 0: none). Returns KC_OK, or KC_ESCENE / a solver status
 * with err naming the key where the definition is at fault. */
int kc_engine_run(kc_engine *e, const kc_def *d, const kc_observer *obs, int n_obs,
                  kc_run_result *r, kc_error *err);
void kc_run_free(kc_run_result *r);

#endif
