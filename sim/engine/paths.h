/* `crawl path`: the equilibrium paths of a definition's chain and what stands on them, as one
 * engine call: segments, both paths (sampled every step mm, or event to event), the cycle of
 * two segments, the anchors' bends and radii, the elastic anchors' tables and, with coupling,
 * the paths again under the wall's push. Units: mm, N mm, N, rad. */
#ifndef KC_PATHS_H
#define KC_PATHS_H

#include "model/anchor.h"
#include "model/chain.h"
#include "model/cycle.h"
#include "sim/engine/anchors.h"
#include "sim/engine/def.h"
#include "sim/engine/error.h"
#include "sim/engine/profile.h"

typedef struct {
    int n;                        /* segments */
    kc_segment seg[KC_CHAIN_MAX]; /* initialised (bistable with analysis = "path") */
    int traced;                   /* 1: the paths were traced (analysis = "path") */
    kc_chain chain;               /* with the anchors' loads when coupled */
    kc_path path[2];              /* stretch, compress */
    int has_cycle;                /* two segments: cycle holds their actuation cycle */
    kc_cycle cycle;
    int status;                   /* the tracer's status: KC_OK, or the paths up to where it
                                     stopped (cycle class "degenerate": identical segments) */
    int anchors;                  /* 1: bends designed, anchor radii along the paths */
    kc_anchor_params anc[KC_CHAIN_MAX];
    int has[KC_CHAIN_MAX];
    double bend[KC_CHAIN_MAX], cutoff[KC_CHAIN_MAX]; /* rad, mm (NAN: bend given) */
    kc_error no_anchors;          /* why there are no anchor radii (status KC_OK: none asked) */
    kc_anchor_tables tabs;        /* the elastic anchors' tables (NULL entries: none) */
    int coupled;                  /* 1: the paths and cycle carry the wall's push */
    kc_stages stages;             /* paths, samples, anchors, coupled_paths */
} kc_paths;

/* Segments only (analysis = "segment" needs no more). KC_OK, or KC_ESCENE naming the key. */
int kc_paths_segments(const kc_def *d, kc_paths *p, kc_error *err);
/* Everything above; paths sampled every step mm (0: event to event; step > 0 must keep the
 * samples within KC_PATH_MAX_SAMPLES per path, else KC_ESCENE naming path.step). Returns
 * KC_OK (also when tracing stopped at a degenerate cycle: p->status says so, the paths are
 * reported as far as they go), KC_ESCENE for the definition or the anchors' tables, or the
 * solver's status when a path or the coupled path fails; err names the key or the stage.
 * Release with kc_paths_free (also after a failure). Thread-safe (one p per thread). */
int kc_paths_run(const kc_def *d, double step, kc_paths *p, kc_error *err);
/* kc_paths_run after kc_paths_segments(d, p) succeeded (the segments set up once: 0.3 M
 * instructions each): the same results. */
int kc_paths_trace(const kc_def *d, double step, kc_paths *p, kc_error *err);
void kc_paths_free(kc_paths *p);

#endif
