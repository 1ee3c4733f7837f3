/* libFuzzer target: scene -> segments -> equilibrium paths and cycle -> anchor design ->
 * the path report (JSON and text), as `crawl path SCENE --csv F` computes it (kc_paths_run
 * of sim/engine/paths.h) without writing files. Input as for fuzz_scene (tests/fuzz/fuzz_util.h).
 *
 * Bounded work per execution: inputs whose path.step would give more than MAX_SAMPLES
 * samples per path are traced event to event (step 0) instead; the CLI allows up to 2e6
 * samples, which is correct but too slow for a fuzzer (a finding would be a timeout). */
#include "tests/fuzz/fuzz_util.h"

#include <ctype.h>
#include <jansson.h>
#include <strings.h>
#include <math.h>

#include "model/anchor.h"
#include "model/chain.h"
#include "model/cycle.h"
#include "model/kresling.h"
#include "model/status.h"
#include "sim/io/report.h"
#include "sim/engine/engine.h"
#include "sim/io/runs.h"
#include "sim/engine/paths.h"
#include "sim/io/scene.h"

#define MAX_SAMPLES 2000.0

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void analyse(const kc_scene *sc);

/* 1 when s holds "nan" or "inf" as a word (printf's spellings of non-finite numbers) */
static int has_non_number(const char *s)
{
    for (const char *p = s; *p; p++) {
        if (p > s && (isalnum((unsigned char)p[-1]) || p[-1] == '_'))
            continue;
        if (!strncasecmp(p, "nan", 3) || !strncasecmp(p, "inf", 3)) {
            const char *e = p + 3;
            if (!strncasecmp(p, "infinity", 8))
                e = p + 8;
            if (!isalnum((unsigned char)*e) && *e != '_')
                return 1;
        }
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static kc_scene sc;
    char *buf, err[1024];
    /* sc.sets points into buf (not copied): freed at the end */
    int st = kc_fuzz_load_scene(data, size, &sc, &buf, err, sizeof err);
    if (st == KC_OK)
        analyse(&sc);
    free(buf);
    return 0;
}

/* cmd_path's analysis of a loaded scene (kc_paths_run: the kc_paths_segments and
 * kc_paths_trace that crawl path calls one after the other) */
static void analyse(const kc_scene *sc)
{
    static kc_paths p;
    kc_error e;
    int want_path = sc->def.analysis == KC_ANALYSIS_PATH;
    /* the samples of a path bounded by MAX_SAMPLES: else event to event */
    double step = sc->def.path_step;
    if (want_path && kc_paths_segments(&sc->def, &p, &e) == KC_OK) {
        static kc_chain chain;
        if (kc_chain_init(&chain, p.seg, p.n) == KC_OK &&
            !((chain.lt_extended - chain.lt_contracted) / step <= MAX_SAMPLES))
            step = 0.0;
    }
    int rc = kc_paths_run(&sc->def, step, &p, &e) != KC_OK;
    static kc_report r;
    r = kc_report_of(sc, &p);
    if (!rc) {
        json_t *doc = kc_report_json(&r);
        if (!doc)
            abort(); /* the report of a successful analysis must exist */
        char *s = json_dumps(doc, JSON_COMPACT);
        if (!s)
            abort();
        free(s);
        json_decref(doc);
        /* the text report never shows a non-number (README: never NaN in output) */
        char *text = NULL;
        size_t len = 0;
        FILE *mem = open_memstream(&text, &len);
        if (!mem)
            abort();
        kc_report_text(&r, mem);
        fclose(mem);
        if (has_non_number(text))
            abort();
        free(text);
    }
    kc_paths_free(&p);
}
