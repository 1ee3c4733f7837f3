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

int kc_scene_run(const kc_scene *sc, kc_engine *eng, FILE *trace, kc_trace *collect,
                 kc_run_result *r, char *err, size_t n)
{
    return kc_scene_run_with(sc, eng, trace, collect, NULL, 0, r, err, n);
}

int kc_scene_run_with(const kc_scene *sc, kc_engine *eng, FILE *trace, kc_trace *collect,
                      const kc_observer *extra, int n_extra, kc_run_result *r, char *err,
                      size_t n)
{
    kc_observer obs[4];
    int n_obs = 0;
    if (trace)
        obs[n_obs++] = kc_trace_csv(trace);
    if (collect)
        obs[n_obs++] = kc_trace_collect(collect);
    for (int k = 0; k < n_extra && n_obs < 4; k++)
        obs[n_obs++] = extra[k];
    kc_engine *own = eng ? NULL : kc_engine_create();
    kc_error e;
    int st = own || eng ? kc_engine_run(eng ? eng : own, &sc->def, obs, n_obs, r, &e)
                        : kc_error_set(&e, KC_ENOMEM, NULL, NULL, "out of memory");
    kc_engine_destroy(own);
    if (st && !eng && !own)
        memset(r, 0, sizeof *r);
    return st ? kc_scene_error(sc, &e, err, n) : KC_OK;
}
