/* Outputs of `crawl path`: the JSON document, the path CSV, the landscape CSV and the
 * readable summary. The output schema is documented once, in README.md ("Output schema");
 * units: lengths mm, angles rad, forces N, energies N mm, stiffness N/mm. Files are written
 * through kc_out (below): a failed run never leaves a half-written file. */
#ifndef KC_REPORT_H
#define KC_REPORT_H

#include <jansson.h>
#include <stdio.h>

#include "model/anchor.h"
#include "model/cycle.h"
#include "sim/engine/engine.h"
#include "sim/engine/landscape.h"
#include "sim/engine/paths.h"
#include "sim/io/scene.h"

typedef struct {
    const kc_scene *scene;
    const kc_segment *seg;    /* scene->def.n_segments initialised segments */
    const kc_path *path[2];   /* stretch, compress; NULL for analysis = "segment" */
    const kc_cycle *cycle;    /* two segments only, else NULL */
    const kc_anchor_params *anc; /* per segment (count 0: none), or NULL */
    const double *bend, *cutoff; /* per segment: rad, mm (NAN: bend given) */
    kc_stages stages;         /* what ran (and how long), what was skipped */
    const kc_anchor_tables *tabs; /* elastic anchors (NULL: none or rigid) */
    int coupled;              /* 1: the paths carry the wall's push on the elastic anchors */
} kc_report;

/* The report of the paths computed by kc_paths_run (sim/engine/paths.h): pointers into p,
 * which must outlive it. */
kc_report kc_report_of(const kc_scene *sc, const kc_paths *p);

/* How the JSON documents are printed (crawl --json, the library's kcrawl_result_json). */
#define KC_JSON_FLAGS (JSON_INDENT(2) | JSON_REAL_PRECISION(15))

/* A JSON number, or null when x is not finite (JSON never holds NaN). */
json_t *kc_json_num(double x);

/* Add "stages": [{name, seconds}] and "skipped": [{name, why}] to a JSON document. */
void kc_stages_json(json_t *root, const kc_stages *st);

json_t *kc_report_json(const kc_report *r);
void kc_report_text(const kc_report *r, FILE *f);

/* Write the sampled paths (direction, l_t, lengths, energy, force, stability). */
void kc_write_path_csv(const kc_report *r, FILE *f);
/* Write the segment curves E(l), F(l), k(l) sampled every path.step (analysis = segment). */
void kc_write_segment_csv(const kc_report *r, FILE *f);
/* Write E_t(l_t, l_I) on the scene's landscape grid (two segments only). */
int kc_write_landscape_csv(const kc_report *r, const kc_chain *c, FILE *f, char *err,
                           size_t errlen);

/* Outputs of `crawl run`: JSON document, readable summary, per-cycle CSV. */
json_t *kc_run_json(const kc_scene *sc, const kc_run_result *r);
void kc_run_text(const kc_scene *sc, const kc_run_result *r, FILE *f);
/* One row "NAME  SIM  MEAS  ERROR%" of the text outputs (MEAS NAN: "-"). */
void kc_text_sim_meas(FILE *f, const char *name, double sim, double meas);
void kc_write_cycles_csv(const kc_scene *sc, const kc_run_result *r, FILE *f);

#include "sim/io/output.h"


#endif
