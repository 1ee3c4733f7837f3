/* A loaded scene through the engine (see runs.h). */
#include "sim/io/runs.h"

#include <string.h>

#include "model/status.h"

int kc_scene_error(const kc_scene *sc, const kc_error *e, char *err, size_t n)
{
    char loc[1024];
    if (e->key[0])
        kc_scene_key_line(sc, e->key, loc, sizeof loc);
    else
        snprintf(loc, sizeof loc, "%s", sc->file);
    snprintf(err, n, "%s: %s", loc, e->text);
    return e->status;
}

/* The run with the engine's own error in e (its key, its text without location). */
static int run(const kc_scene *sc, kc_engine *eng, FILE *trace, kc_trace *collect,
               const kc_observer *extra, int n_extra, kc_run_result *r, kc_error *e)
{
    kc_observer obs[2 + KC_SCENE_RUN_EXTRA];
    int n_obs = 0;
    if (trace)
        obs[n_obs++] = kc_trace_csv(trace);
    if (collect)
        obs[n_obs++] = kc_trace_collect(collect);
    for (int k = 0; k < n_extra && k < KC_SCENE_RUN_EXTRA; k++)
        obs[n_obs++] = extra[k];
    kc_engine *own = eng ? NULL : kc_engine_create();
    int st = own || eng ? kc_engine_run(eng ? eng : own, &sc->def, obs, n_obs, r, e)
                        : kc_error_set(e, KC_ENOMEM, NULL, NULL, "out of memory");
    kc_engine_destroy(own);
    if (st && !eng && !own)
        memset(r, 0, sizeof *r);
    return st;
}

int kc_scene_run(const kc_scene *sc, kc_engine *eng, FILE *trace, kc_trace *collect,
                 kc_run_result *r, char *err, size_t n)
{
    return kc_scene_run_with(sc, eng, trace, collect, NULL, 0, r, err, n);
}

int kc_scene_run_with(const kc_scene *sc, kc_engine *eng, FILE *trace, kc_trace *collect,
                      const kc_observer *extra, int n_extra, kc_run_result *r, char *err,
                      size_t n)
{
    kc_error e;
    int st = run(sc, eng, trace, collect, extra, n_extra, r, &e);
    return st ? kc_scene_error(sc, &e, err, n) : KC_OK;
}

int kc_scene_run_e(const kc_scene *sc, kc_engine *eng, FILE *trace, kc_trace *collect,
                   const kc_observer *extra, int n_extra, kc_run_result *r, kc_error *err)
{
    kc_error e;
    int st = run(sc, eng, trace, collect, extra, n_extra, r, &e);
    kc_error_clear(err);
    if (st) { /* the located message, truncated to the kc_error's text */
        char msg[2 * KC_ERROR_TEXT + 8];
        err->status = kc_scene_error(sc, &e, msg, sizeof msg);
        size_t len = strlen(msg) < sizeof err->text ? strlen(msg) : sizeof err->text - 1;
        memcpy(err->text, msg, len);
        err->text[len] = '\0';
        memcpy(err->key, e.key, sizeof err->key);
    }
    return st;
}
