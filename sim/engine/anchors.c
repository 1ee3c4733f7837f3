/* The definition's anchors: designed bends, the elastic tables, the coupling (see
 * anchors.h). */
#include "sim/engine/anchors.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_math.h>

#include "model/status.h"

#define DEG (M_PI / 180.0)

int kc_def_anchors(const kc_def *sc, const kc_segment *seg, const double cut[2],
                   kc_anchor_params anc[KC_CHAIN_MAX], int has[KC_CHAIN_MAX],
                   double bend[KC_CHAIN_MAX], double cutoff[KC_CHAIN_MAX], kc_error *err)
{
    double R = isnan(sc->pipe_radius) ? INFINITY : sc->pipe_radius;
    for (int i = 0; i < KC_CHAIN_MAX; i++) {
        memset(&anc[i], 0, sizeof anc[i]);
        has[i] = 0;
        bend[i] = cutoff[i] = NAN;
    }
    for (int g = 0; g < sc->n_anchors; g++) {
        const kc_def_anchor *a = &sc->anchors[g];
        int i = a->segment;
        kc_anchor_params *p = &anc[i];
        char key[64], allowed[64];
        if (a->count > seg[i].p.N) {
            snprintf(key, sizeof key, "anchors.%d.count", g);
            snprintf(allowed, sizeof allowed, "1..%d, one anchor per facet at most", seg[i].p.N);
            return kc_error_set(err, KC_ESCENE, key, allowed, "%d is more than the segment's %d facets",
                            a->count, seg[i].p.N);
        }
        *p = (kc_anchor_params){.count = a->count,
                                .top = a->edge == KC_EDGE_TOP,
                                .sheet_length = a->sheet_length,
                                .foam_length = a->foam_length,
                                .foam_width = a->foam_width,
                                .foam_thick = a->foam_thickness,
                                .bend = 0.0};
        has[i] = 1;
        if (!isnan(a->bend)) {
            p->bend = bend[i] = a->bend * DEG;
            continue;
        }
        double c = isnan(a->cutoff) ? (i < 2 && cut ? cut[i] : NAN) : a->cutoff;
        if (isnan(c)) {
            snprintf(key, sizeof key, "anchors.%d.cutoff", g);
            return kc_error_set(err, KC_ESCENE, key, "a segment length in mm",
                            "needed to design the bend angle: the scene has no valid "
                            "two-segment cycle to take it from");
        }
        if (!isfinite(R)) {
            snprintf(key, sizeof key, "anchors.%d.bend", g);
            return kc_error_set(err, KC_ESCENE, key, "[-90, 90] deg",
                            "needed: without pipe.radius the bend cannot be designed");
        }
        if (kc_anchor_design_preload(&seg[i], p, c, R, a->preload, &p->bend) != KC_OK) {
            snprintf(key, sizeof key, "anchors.%d", g);
            return kc_error_set(err, KC_ESCENE, key, NULL,
                            "no bend angle in [-90, 90] deg makes the foam reach %.6g mm past "
                            "a %.6g mm pipe at the cut-off %.6g mm (sheet or foam too short or "
                            "too long)",
                            a->preload, R, c);
        }
        bend[i] = p->bend;
        cutoff[i] = c;
    }
    for (int g = 0; g < sc->n_anchors && isfinite(R); g++) {
        const char *bad;
        kc_elastic_params e = kc_def_elastic(sc, g);
        int i = sc->anchors[g].segment;
        if (sc->anchors[g].model == KC_ANCHOR_ELASTIC &&
            kc_elastic_check(&seg[i], &anc[i], &e, R, &bad) != KC_OK) {
            char key[64];
            snprintf(key, sizeof key, "anchors.%d", g);
            return kc_error_set(err, KC_ESCENE, key, NULL,
                            "the elastic anchor cannot meet a %.6g mm pipe (%s out of range)", R,
                            bad);
        }
    }
    return KC_OK;
}

kc_elastic_params kc_def_elastic(const kc_def *sc, int g)
{
    const kc_def_anchor *a = &sc->anchors[g];
    kc_elastic_params e = kc_elastic_defaults();
    e.sheet_modulus = a->sheet_modulus;
    e.sheet_thickness = a->sheet_thickness;
    e.foam_modulus = a->foam_modulus;
    return e;
}

/* fields: 1 the whole tables, 0 energy only (kc_elastic_table_build_energy) */
static int build_tables(const kc_def *sc, const kc_segment *seg,
                        const kc_anchor_params anc[KC_CHAIN_MAX], kc_anchor_tables *tabs,
                        int fields, kc_error *err)
{
    memset(tabs, 0, sizeof *tabs);
    if (isnan(sc->pipe_radius))
        return KC_OK;
    for (int g = 0; g < sc->n_anchors; g++) {
        int i = sc->anchors[g].segment;
        if (sc->anchors[g].model != KC_ANCHOR_ELASTIC || anc[i].count == 0)
            continue;
        kc_elastic_params e = kc_def_elastic(sc, g);
        int st = (tabs->t[i] = malloc(sizeof *tabs->t[i])) ? KC_OK : KC_ENOMEM;
        if (!st)
            st = (fields ? kc_elastic_table_build : kc_elastic_table_build_energy)(
                tabs->t[i], &seg[i], &anc[i], &e, sc->pipe_radius, seg[i].lo, seg[i].hi);
        if (st) {
            char key[64];
            snprintf(key, sizeof key, "anchors.%d", g);
            return kc_error_set(err, KC_ESCENE, key, NULL, "the elastic anchors of segment %d: %s", i,
                            kc_strerror(st));
        }
    }
    return KC_OK;
}

int kc_def_anchor_tables(const kc_def *sc, const kc_segment *seg,
                         const kc_anchor_params anc[KC_CHAIN_MAX], kc_anchor_tables *tabs,
                         kc_error *err)
{
    return build_tables(sc, seg, anc, tabs, 1, err);
}

int kc_def_anchor_energy_tables(const kc_def *sc, const kc_segment *seg,
                                const kc_anchor_params anc[KC_CHAIN_MAX], kc_anchor_tables *tabs,
                                kc_error *err)
{
    return build_tables(sc, seg, anc, tabs, 0, err);
}

void kc_anchor_tables_free(kc_anchor_tables *tabs)
{
    for (int i = 0; i < KC_CHAIN_MAX; i++) {
        free(tabs->t[i]);
        tabs->t[i] = NULL;
    }
}

int kc_def_couple(const kc_def *sc, kc_chain *c, const kc_anchor_tables *tabs, kc_error *err)
{
    int loaded = 0;
    if (!sc->coupling)
        return 0;
    for (int g = 0; g < sc->n_anchors; g++) {
        int i = sc->anchors[g].segment;
        const kc_elastic_table *t = tabs->t[i];
        if (!t)
            continue;
        kc_seg_load ld = {.eval = kc_elastic_table_load, .ctx = t};
        int st = kc_elastic_table_onsets(t, ld.breaks, KC_LOAD_MAX_BREAKS, &ld.n_breaks);
        if (!st)
            st = kc_chain_set_load(c, i, &ld);
        if (st) {
            char key[64];
            snprintf(key, sizeof key, "anchors.%d", g);
            kc_error_set(err, st, key, NULL, "coupling the anchors to segment %d failed: %s", i,
                     kc_strerror(st));
            return -st;
        }
        loaded++;
    }
    return loaded;
}

