/* Scene files: libconfig syntax, one schema table (sim/schema.c) for every key.
 * Units as in the paper: mm, s, g, N. */
#ifndef KC_SCENE_H
#define KC_SCENE_H

#include <stddef.h>
#include <stdio.h>

#include "sim/engine/def.h"
#include "sim/engine/error.h"

/* A scene: the definition read from FILE with the overrides applied, and where each key was
 * given (for messages about the definition found later, by the engine). */
#define KC_SCENE_MAX_ENTRIES 128 /* schema rows (kc_scene_load checks the table against it) */
typedef struct {
    kc_def def;
    char file[512];                /* scene file path as given */
    const char *const *sets;       /* the overrides given to kc_scene_load (not copied) */
    int n_sets;
    /* the line of each schema row (per list entry) in the file, 0: not in the file */
    unsigned line[KC_SCENE_MAX_ENTRIES][KC_MAX_SEGMENTS + 2]; /* [row][0]: the key; [row][1 + i]:
                                      list entry i (robot.plates has KC_MAX_SEGMENTS + 1) */
} kc_scene;

/* Overrides ("--set KEY=VALUE" on the command line, sets[] here):
 *   KEY    a dotted scalar key of the schema; a numeric component indexes a list, 0-based,
 *          and must be below the list's current length: segments.0.lambda, path.step,
 *          analysis, landscape.n_lt. A key (or group) absent from the file is created; list
 *          entries are never created.
 *   VALUE  parsed by the key's schema type: int via strtol of the whole string (8, not 8.5);
 *          float via strtod of the whole string, finite (0.7, 30, 1e-3; not nan or inf);
 *          bool true/false; string raw or "quoted" (analysis=segment, analysis="segment").
 * Examples: segments.1.lambda=0.7  path.step=0.01  segments.0.l_min=14.5  analysis=segment.
 * Later overrides win; validation errors in overridden values are located at the --set.
 *
 * Load FILE, apply the overrides sets[0..n_sets) ("KEY=VALUE"), validate every key against
 * the schema and every segment against the model (kc_segment_init). On failure returns
 * KC_ESCENE and writes one line "FILE:LINE: KEY: problem (allowed: RANGE)" (or
 * "--set KEY=VALUE: KEY: ..." when the value came from the command line) into err. */
int kc_scene_load(kc_scene *sc, const char *file, const char *const *sets, int n_sets,
                  char *err, size_t errlen);
/* kc_scene_load of the scene text (NUL-terminated libconfig text; name stands for the file in
 * messages and in sc->file; an @include is relative to the working directory), or of the file
 * name when text is NULL; the error into e: status, the key at fault ("" when the problem is
 * not one key's: syntax, an unreadable file) and the message kc_scene_load writes. */
int kc_scene_load_src(kc_scene *sc, const char *name, const char *text, const char *const *sets,
                      int n_sets, kc_error *e);

/* Where KEY (a dotted path as in libconfig, e.g. "drive.lt_min") was given: "--set KEY=VALUE"
 * when an override set it, else "FILE:LINE", or "FILE" when the key is not in the file (a
 * default): for errors found after loading. Returns the line, 0 if none. */
int kc_scene_key_line(const kc_scene *sc, const char *key, char *loc, size_t n);

/* Write FILE with the overrides applied (validated as kc_scene_load does) to the stream out
 * (a kc_out of sim/report.h: the caller commits it); libconfig drops the comments.
 * KC_ESCENE, or KC_EIO when the write fails, with the message in err. */
int kc_scene_write(const char *file, const char *const *sets, int n_sets, FILE *out,
                   char *err, size_t errlen);

/* The override list of one scene load: the --set options, then those a command adds
 * (--cycles N, the engine and the grid values of a sweep point, the fitted values). One
 * capacity for every command: KC_MAX_SETS entries; formatted entries are kept in the list's
 * own pool. kc_sets_add and kc_sets_addf return KC_OK, or KC_ESCENE with a message naming
 * the entry and the limit when the list is full (never a silent drop). */
#define KC_MAX_SETS 256
#define KC_SETS_POOL 4096 /* bytes for the entries kc_sets_addf formats */
typedef struct {
    const char *v[KC_MAX_SETS];
    int n;
    size_t used;
    char pool[KC_SETS_POOL];
} kc_sets;
void kc_sets_init(kc_sets *s);
int kc_sets_add(kc_sets *s, const char *kv, char *err, size_t errlen);
int kc_sets_add_all(kc_sets *s, const char *const *kv, int n, char *err, size_t errlen);
#if defined(__GNUC__)
__attribute__((format(printf, 4, 5)))
#endif
int kc_sets_addf(kc_sets *s, char *err, size_t errlen, const char *fmt, ...);

#endif
