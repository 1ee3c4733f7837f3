/* Outputs of `crawl compare` and `crawl fit` (see study_report.h). */
#include "sim/study/study_report.h"

#include <math.h>
#include <string.h>

#include "sim/io/report.h"

static json_t *num(double x)
{
    return kc_json_num(x);
}

/* ---- crawl compare, crawl fit ---- */

static json_t *sim_meas(double sim, double meas)
{
    return json_pack("{s:o, s:o, s:o}", "simulated", num(sim), "measured", num(meas), "error",
                     num(meas != 0 ? (sim - meas) / meas : NAN));
}

static double sim_gait_of(const kc_comparison *c, int k)
{
    return k < c->run.n_cycles ? c->run.cycle[k].gait : NAN;
}

json_t *kc_compare_json(const kc_scene *sc, const char *measured, const kc_measured *m,
                        const kc_comparison *c)
{
    json_t *doc = json_pack("{s:s, s:s, s:i, s:o}", "scene", sc->file, "measured_file", measured,
                            "samples", m->n, "duration", num(m->t[m->n - 1] - m->t[0]));
    json_object_set_new(doc, "period", num(c->period));
    json_object_set_new(doc, "period_source", json_string(c->period_source));
    json_object_set_new(doc, "offset", num(c->offset));
    json_object_set_new(doc, "cycles", json_integer(c->n_cycles));
    json_object_set_new(doc, "gait", sim_meas(c->sim_gait, c->gait_mean));
    json_object_set_new(doc, "speed", sim_meas(c->sim_speed, c->speed));
    json_object_set_new(doc, "cycle_time", sim_meas(c->sim_cycle_time, c->period));
    json_object_set_new(doc, "trajectory_rms", num(c->trajectory_rms));
    json_t *per = json_array();
    for (int k = 0; k < c->n_cycles; k++)
        json_array_append_new(per, json_pack("{s:i, s:o, s:o, s:o}", "cycle", k, "start",
                                             num(m->t[0] + c->offset + k * c->period), "measured",
                                             num(c->gait[k]), "simulated", num(sim_gait_of(c, k))));
    json_object_set_new(doc, "per_cycle", per);
    json_t *ph = json_array(), *pm = json_array(), *ps = json_array();
    for (int j = 0; j <= KC_COMPARE_PHASES; j++) {
        json_array_append_new(ph, num((double)j / KC_COMPARE_PHASES));
        json_array_append_new(pm, num(c->profile[j]));
        json_array_append_new(ps, num(c->sim_profile[j]));
    }
    json_object_set_new(doc, "profile",
                        json_pack("{s:o, s:o, s:o}", "phase", ph, "measured", pm, "simulated", ps));
    return doc;
}

void kc_compare_text(const kc_scene *sc, const char *measured, const kc_measured *m,
                     const kc_comparison *c, FILE *f)
{
    fprintf(f, "kresling-crawl compare: %s against %s (%d samples over %.4g s)\n", sc->file,
            measured, m->n, m->t[m->n - 1] - m->t[0]);
    fprintf(f, "cycle time %.6g s (%s); %d full cycles from %.4g s after the first sample "
               "(aligned with the simulation)\n\n",
            c->period, c->period_source, c->n_cycles, c->offset);
    fprintf(f, "  %-16s %12s %12s %9s\n", "", "simulated", "measured", "error");
    kc_text_sim_meas(f, "gait (mm)", c->sim_gait, c->gait_mean);
    kc_text_sim_meas(f, "speed (mm/s)", c->sim_speed, c->speed);
    kc_text_sim_meas(f, "cycle time (s)", c->sim_cycle_time, c->period);
    fprintf(f, "  gait per cycle (mm), measured / simulated:");
    for (int k = 0; k < c->n_cycles; k++)
        fprintf(f, " %.3f/%.3f", c->gait[k], sim_gait_of(c, k));
    fprintf(f, "\n  trajectory RMS (head advance within a cycle, over cycles and phases): %.4f mm\n",
            c->trajectory_rms);
}

json_t *kc_fit_json(const char *scene, const char *target, const kc_fit_result *r,
                    const char *out)
{
    json_t *doc = json_pack("{s:s, s:s}", "scene", scene, "target",
                            target ? target : "measured summary of the scene");
    json_t *ps = json_array();
    for (int i = 0; i < r->n_free; i++) {
        const kc_fit_param *q = &r->p[i];
        json_array_append_new(
            ps, json_pack("{s:s, s:o, s:o, s:o, s:o, s:o, s:o, s:b, s:s}", "key", q->key,
                          "initial", num(q->initial), "value", num(q->value), "lo", num(q->lo),
                          "hi", num(q->hi), "std_error", num(q->std_error), "sensitivity",
                          num(q->sensitivity), "identifiable", q->identifiable, "why", q->why));
    }
    json_object_set_new(doc, "parameters", ps);
    json_object_set_new(doc, "residuals", json_integer(r->n_residuals));
    json_object_set_new(doc, "ssr_initial", num(r->ssr0));
    json_object_set_new(doc, "ssr", num(r->ssr));
    json_object_set_new(doc, "rms", num(r->rms));
    json_object_set_new(doc, "iterations", json_integer(r->iterations));
    json_object_set_new(doc, "evaluations", json_integer(r->evaluations));
    json_object_set_new(doc, "stop", json_string(r->stop));
    json_object_set_new(doc, "out", out ? json_string(out) : json_null());
    return doc;
}

void kc_fit_text(const char *scene, const char *target, const kc_fit_result *r, const char *out,
                 FILE *f)
{
    fprintf(f, "kresling-crawl fit: %s to %s; %d residuals (mm), %d iterations, %d simulations "
               "(%s)\n",
            scene, target ? target : "the scene's measured values", r->n_residuals,
            r->iterations, r->evaluations, r->stop);
    fprintf(f, "  residual RMS %.6g mm (initially %.6g mm)\n", r->rms,
            sqrt(r->ssr0 / r->n_residuals));
    for (int i = 0; i < r->n_free; i++) {
        const kc_fit_param *q = &r->p[i];
        char se[40]; /* no standard error (a key the residuals do not see): never nan */
        if (isfinite(q->std_error))
            snprintf(se, sizeof se, "+- %.3g", q->std_error);
        else
            snprintf(se, sizeof se, "(no standard error)");
        fprintf(f, "  %-24s %.10g (from %.10g, in [%.6g, %.6g]) %s: %s%s%s\n", q->key,
                q->value, q->initial, q->lo, q->hi, se,
                q->identifiable ? "identifiable" : "NOT identifiable", q->why[0] ? ": " : "",
                q->why);
    }
    if (out)
        fprintf(f, "  fitted scene written to %s (identifiable keys only; the others keep the "
                   "scene's values)\n",
                out);
}


json_t *kc_sweep_json(const char *scene, const char *engine, const kc_grid *g, int n_grids,
                      const kc_sweep_row *rows, long n_rows, double seconds)
{
    long failed = 0;
    for (long k = 0; k < n_rows; k++)
        failed += rows[k].status != KC_OK;
    json_t *doc = json_pack("{s:s, s:s, s:I, s:I, s:f}", "scene", scene, "engine", engine,
                            "points", (json_int_t)n_rows, "failed", (json_int_t)failed,
                            "seconds", seconds);
    json_t *grid = json_array();
    for (int k = 0; k < n_grids; k++)
        json_array_append_new(grid, json_pack("{s:s, s:f, s:f, s:i}", "key", g[k].key, "start",
                                              g[k].start, "stop", g[k].stop, "count",
                                              g[k].count));
    json_object_set_new(doc, "grid", grid);
    return doc;
}
