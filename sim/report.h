/* Outputs of `crawl path`: the JSON document, the path CSV, the landscape CSV and the
 * readable summary. The output schema is documented once, in README.md ("Output schema");
 * units: lengths mm, angles rad, forces N, energies N mm, stiffness N/mm. Files are written
 * to a temporary name in the same directory and renamed into place, so a failed run never
 * leaves a half-written file. */
#ifndef KC_REPORT_H
#define KC_REPORT_H

#include <jansson.h>
#include <stdio.h>

#include "model/anchor.h"
#include "model/cycle.h"
#include "sim/run.h"
#include "sim/scene.h"

typedef struct {
    const kc_scene *scene;
    const kc_segment *seg;    /* scene->n_segments initialised segments */
    const kc_path *path[2];   /* stretch, compress; NULL for analysis = "segment" */
    const kc_cycle *cycle;    /* two segments only, else NULL */
    const kc_anchor_params *anc; /* per segment (count 0: none), or NULL */
    const double *bend, *cutoff; /* per segment: rad, mm (NAN: bend given) */
    kc_stages stages;         /* what ran (and how long), what was skipped */
} kc_report;

/* A JSON number, or null when x is not finite (JSON never holds NaN). */
json_t *kc_json_num(double x);

/* Add "stages": [{name, seconds}] and "skipped": [{name, why}] to a JSON document. */
void kc_stages_json(json_t *root, const kc_stages *st);

json_t *kc_report_json(const kc_report *r);
void kc_report_text(const kc_report *r, FILE *f);

/* Write the sampled paths (direction, l_t, lengths, energy, force, stability). */
int kc_write_path_csv(const kc_report *r, const char *file, char *err, size_t errlen);
/* Write the segment curves E(l), F(l), k(l) sampled every path.step (analysis = segment). */
int kc_write_segment_csv(const kc_report *r, const char *file, char *err, size_t errlen);
/* The energy landscape grid E_t(l_t, l_I) of two segments (landscape.n_lt x landscape.n_l
 * points of l_t in [lt_contracted, lt_extended] and l_I in segment I's stops), shared by the
 * landscape CSV and the path plot. kc_landscape_init: KC_EDOM with a message unless the
 * report has a cycle (two segments). kc_landscape_point: point (a, b) as l_t and the lengths
 * l[] in chain order (mm); returns 1 with E_t (N mm), or 0 (E = NAN) where segment II would
 * lie outside its stops. */
typedef struct {
    const kc_chain *c;
    int I, II;          /* chain indices of segments I and II */
    int n_lt, n_l;      /* grid points */
    double lt0, lt1;    /* mm, range of l_t */
    double l0, l1;      /* mm, range of l_I (segment I's stops) */
} kc_landscape;
int kc_landscape_init(kc_landscape *g, const kc_report *r, const kc_chain *c, char *err,
                      size_t errlen);
int kc_landscape_point(const kc_landscape *g, int a, int b, double *lt, double l[2], double *E);

/* Write E_t(l_t, l_I) on the scene's landscape grid (two segments only). */
int kc_write_landscape_csv(const kc_report *r, const kc_chain *c, const char *file, char *err,
                           size_t errlen);

/* Outputs of `crawl run`: JSON document, readable summary, per-cycle CSV. */
json_t *kc_run_json(const kc_scene *sc, const kc_run_result *r);
void kc_run_text(const kc_scene *sc, const kc_run_result *r, FILE *f);
int kc_write_cycles_csv(const kc_scene *sc, const kc_run_result *r, const char *file, char *err,
                        size_t errlen);

/* Outputs of `crawl compare` and `crawl fit` (fields in README "Design studies"). measured:
 * the record's file name; target: the record's file name, or NULL for the scene's measured
 * values; out: the fitted scene written, or NULL. */
#include "sim/compare.h"
#include "sim/fit.h"
json_t *kc_compare_json(const kc_scene *sc, const char *measured, const kc_measured *m,
                        const kc_comparison *c);
void kc_compare_text(const kc_scene *sc, const char *measured, const kc_measured *m,
                     const kc_comparison *c, FILE *f);
json_t *kc_fit_json(const char *scene, const char *target, const kc_fit_result *r,
                    const char *out);
void kc_fit_text(const char *scene, const char *target, const kc_fit_result *r, const char *out,
                 FILE *f);

/* Atomic output: open a temporary file beside `file`; commit renames it into place, abort
 * removes it. */
typedef struct {
    FILE *f;
    char tmp[1024];
    const char *file;
} kc_out;
int kc_out_open(kc_out *o, const char *file, char *err, size_t errlen);
int kc_out_commit(kc_out *o, char *err, size_t errlen);
void kc_out_abort(kc_out *o);

#endif
