/* `crawl path` as one engine call (see paths.h). */
#include "sim/engine/paths.h"

#include <math.h>
#include <string.h>

#include "model/status.h"
#include "sim/engine/limits.h"

int kc_paths_segments(const kc_def *d, kc_paths *p, kc_error *err)
{
    memset(p, 0, sizeof *p);
    p->n = d->n_segments;
    int st = kc_def_check(d, err);
    for (int i = 0; !st && i < p->n; i++) {
        const char *bad;
        if (kc_segment_init(&p->seg[i], &d->segments[i].p, d->analysis == KC_ANALYSIS_PATH, &bad))
            st = kc_def_check_segments(d, err); /* names the key */
    }
    return st;
}

/* Both paths sampled every step mm (0: event to event), and for two segments the cycle. */
static int trace(kc_paths *p, const kc_def *d, double step)
{
    if (p->n == 2) {
        p->has_cycle = 1;
        return kc_cycle_trace(&p->chain, step, d->path_min_jump, &p->path[0], &p->path[1],
                              &p->cycle);
    }
    kc_path_opts o = {.exact = 1, .step = step};
    int st = kc_path_trace(&p->chain, KC_STRETCH, &o, &p->path[0]);
    return st ? st : kc_path_trace(&p->chain, KC_COMPRESS, &o, &p->path[1]);
}

int kc_paths_run(const kc_def *d, double step, kc_paths *p, kc_error *err)
{
    kc_error_clear(err);
    int st = kc_paths_segments(d, p, err);
    return st ? st : kc_paths_trace(d, step, p, err);
}

int kc_paths_trace(const kc_def *d, double step, kc_paths *p, kc_error *err)
{
    kc_error_clear(err);
    int st;
    if (d->analysis != KC_ANALYSIS_PATH)
        return KC_OK;
    double t0 = kc_wall_time();
    if ((st = kc_chain_init(&p->chain, p->seg, p->n)))
        return kc_error_set(err, KC_ESCENE, "segments", NULL, "%s", kc_strerror(st));
    double span = p->chain.lt_extended - p->chain.lt_contracted;
    if (step > 0 && (st = kc_limit_path(d, span, "per path", err)))
        return st;
    p->traced = 1;
    p->status = trace(p, d, step);
    kc_stage_ran(&p->stages, "paths", kc_wall_time() - t0);
    if (!(step > 0))
        kc_stage_skipped(&p->stages, "samples", "no --csv or --plot: paths traced event to event");
    if (p->status && !(p->has_cycle && p->cycle.cls == KC_CYCLE_DEGENERATE))
        return kc_error_set(err, p->status, NULL, NULL, "equilibrium path failed: %s",
                            kc_strerror(p->status));
    /* (identical segments: the paths are reported up to where tracing stopped) */
    /* anchors: radii along the paths, bends designed for the cycle's cut-offs */
    if (d->n_anchors == 0) {
        kc_stage_skipped(&p->stages, "anchors", "the scene has no anchors");
        return KC_OK;
    }
    t0 = kc_wall_time();
    double cut[2] = {NAN, NAN};
    if (p->has_cycle && p->cycle.cls == KC_CYCLE_VALID) {
        cut[p->cycle.seg_I] = p->cycle.cutoff[0];
        cut[p->cycle.seg_II] = p->cycle.cutoff[1];
    }
    /* the paths stand on their own: without a design they are reported without radii */
    if (kc_def_anchors(d, p->seg, cut, p->anc, p->has, p->bend, p->cutoff, &p->no_anchors)) {
        kc_stage_ran(&p->stages, "anchors", kc_wall_time() - t0);
        return KC_OK;
    }
    p->anchors = 1;
    st = kc_def_anchor_energy_tables(d, p->seg, p->anc, &p->tabs, err);
    kc_stage_ran(&p->stages, "anchors", kc_wall_time() - t0);
    if (st)
        return st;
    /* coupling: the paths again, with the touching elastic anchors' energy on the segments
     * (the bends stay designed for the free cycle's cut-offs, the paper's rule) */
    int nl = kc_def_couple(d, &p->chain, &p->tabs, err);
    if (nl <= 0)
        return -nl;
    t0 = kc_wall_time();
    kc_path_free(&p->path[0]);
    kc_path_free(&p->path[1]);
    p->coupled = 1;
    p->status = trace(p, d, step);
    kc_stage_ran(&p->stages, "coupled_paths", kc_wall_time() - t0);
    if (p->status)
        return kc_error_set(err, p->status, NULL, NULL, "coupled equilibrium path failed: %s",
                            kc_strerror(p->status));
    return KC_OK;
}

void kc_paths_free(kc_paths *p)
{
    kc_path_free(&p->path[0]);
    kc_path_free(&p->path[1]);
    kc_anchor_tables_free(&p->tabs);
}
