#ifndef KC_STUDY_REPORT_H
#define KC_STUDY_REPORT_H

#include <jansson.h>
#include <stdio.h>

#include "sim/study/compare.h"
#include "sim/study/fit.h"
#include "sim/study/sweep.h"

/* Outputs of `crawl compare` and `crawl fit` (fields in README "Design studies"). measured:
 * the record's file name; target: the record's file name, or NULL for the scene's measured
 * values; out: the fitted scene written, or NULL. */
json_t *kc_compare_json(const kc_scene *sc, const char *measured, const kc_measured *m,
                        const kc_comparison *c);
void kc_compare_text(const kc_scene *sc, const char *measured, const kc_measured *m,
                     const kc_comparison *c, FILE *f);
json_t *kc_fit_json(const char *scene, const char *target, const kc_fit_result *r,
                    const char *out);
void kc_fit_text(const char *scene, const char *target, const kc_fit_result *r, const char *out,
                 FILE *f);

/* The JSON document of `crawl sweep --json`: scene, engine, points, failed, seconds (wall
 * time of the sweep), grid [{key, start, stop, count}]. The rows are the CSV's. */
json_t *kc_sweep_json(const char *scene, const char *engine, const kc_grid *g, int n_grids,
                      const kc_sweep_row *rows, long n_rows, double seconds);

#endif
