/* A loaded scene through the engine: the engine's errors name keys, these put the scene's
 * file and line (or the --set that gave the key) in front. */
#ifndef KC_RUNS_H
#define KC_RUNS_H

#include <stddef.h>
#include <stdio.h>

#include "sim/engine/engine.h"
#include "sim/io/scene.h"
#include "sim/io/trace.h"

/* "LOC: TEXT" into err[0..n): LOC the file and line (or "--set KEY=VALUE") of e's key, or the
 * file when e has no key. Returns e->status. */
int kc_scene_error(const kc_scene *sc, const kc_error *e, char *err, size_t n);

/* Run the scene on engine eng (NULL: a fresh one, released after the run), with the trace
 * CSV written to trace and the steps collected into collect (each NULL: not asked for).
 * kc_engine_run's status, with its error located by kc_scene_error. */
int kc_scene_run(const kc_scene *sc, kc_engine *eng, FILE *trace, kc_trace *collect,
                 kc_run_result *r, char *err, size_t n);
/* The most observers a run takes besides the trace's (kc_scene_run_with, kc_scene_run_e). */
#define KC_SCENE_RUN_EXTRA 2
/* The same with more observers (extra[0..n_extra), n_extra <= KC_SCENE_RUN_EXTRA, called after
 * the trace's). */
int kc_scene_run_with(const kc_scene *sc, kc_engine *eng, FILE *trace, kc_trace *collect,
                      const kc_observer *extra, int n_extra, kc_run_result *r, char *err,
                      size_t n);
/* kc_scene_run_with with the error as a kc_error: the status, the engine's key and
 * kc_scene_run's located message. */
int kc_scene_run_e(const kc_scene *sc, kc_engine *eng, FILE *trace, kc_trace *collect,
                   const kc_observer *extra, int n_extra, kc_run_result *r, kc_error *err);

#endif
