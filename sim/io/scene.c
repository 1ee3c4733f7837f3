/* Scene loader: libconfig file + --set overrides, validated by the schema table
 * (sim/schema.c) and by the model (kc_segment_init). Lengths in mm, K in N mm.
 *
 * Every error writes one line "LOCATION: KEY: problem (allowed: RANGE)" where LOCATION is
 * "FILE:LINE", "FILE" (no line applies) or "--set KEY=VALUE" (the value came from the
 * command line: such settings carry their --set text in the libconfig hook). */
#include "sim/io/scene.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <libconfig.h>

#include "sim/engine/schema.h"
#include "sim/io/runs.h"

#define KEY_MAX 256  /* longest dotted key handled; longer keys are unknown anyway */
#define TEXT_MAX 320 /* problem and allowed texts */

typedef struct {
    kc_scene *sc;
    kc_def *d; /* &sc->def */
    const char *file; /* as given (the scene's name in messages when text is set) */
    const char *text; /* the scene itself, or NULL: read file */
    char *err;
    size_t errlen;
    char *key;        /* NULL, or KC_ERROR_KEY bytes for the failing key ("" : none) */
} load_ctx;

/* ---- error reporting ---- */

/* Write "LOC: KEY: problem (allowed: ALLOWED)" (KEY and ALLOWED optional); KC_ESCENE. */
static int fail_v(const load_ctx *c, const char *loc, const char *key, const char *allowed,
                  const char *fmt, va_list ap)
{
    char problem[TEXT_MAX];
    vsnprintf(problem, sizeof problem, fmt, ap);
    if (c->key)
        snprintf(c->key, KC_ERROR_KEY, "%s", key ? key : "");
    if (c->errlen == 0)
        return KC_ESCENE;
    snprintf(c->err, c->errlen, "%s: %s%s%s%s%s%s", loc, key ? key : "", key ? ": " : "", problem,
             allowed ? " (allowed: " : "", allowed ? allowed : "", allowed ? ")" : "");
    return KC_ESCENE;
}

/* Location of setting s: "--set KEY=VALUE", "FILE:LINE" or (s NULL / no line) "FILE". */
static void where(const load_ctx *c, const config_setting_t *s, char *buf, size_t n)
{
    const char *file = s && config_setting_source_file(s) ? config_setting_source_file(s) : c->file;
    if (s && config_setting_get_hook(s))
        snprintf(buf, n, "--set %s", (const char *)config_setting_get_hook(s));
    else if (s && config_setting_source_line(s) > 0)
        snprintf(buf, n, "%s:%u", file, (unsigned)config_setting_source_line(s));
    else
        snprintf(buf, n, "%s", file);
}

/* Error located at setting s (NULL: the file as a whole). */
static int fail_at(const load_ctx *c, const config_setting_t *s, const char *key,
                   const char *allowed, const char *fmt, ...)
{
    char loc[KEY_MAX + 600];
    va_list ap;
    int rc;
    where(c, s, loc, sizeof loc);
    va_start(ap, fmt);
    rc = fail_v(c, loc, key, allowed, fmt, ap);
    va_end(ap);
    return rc;
}

/* Error in the override SET ("KEY=VALUE"). */
static int fail_set(const load_ctx *c, const char *set, const char *key, const char *allowed,
                    const char *fmt, ...)
{
    char loc[KEY_MAX + 600];
    va_list ap;
    int rc;
    snprintf(loc, sizeof loc, "--set %s", set);
    va_start(ap, fmt);
    rc = fail_v(c, loc, key, allowed, fmt, ap);
    va_end(ap);
    return rc;
}

/* Error at the location text LOC, without key or allowed range. */
static int fail_loc(const load_ctx *c, const char *loc, const char *fmt, ...)
{
    va_list ap;
    int rc;
    va_start(ap, fmt);
    rc = fail_v(c, loc, NULL, NULL, fmt, ap);
    va_end(ap);
    return rc;
}

/* "integer 8", "float 8.5", "string \"x\"", "a group", ... for type errors. */
static void describe(const config_setting_t *s, char *buf, size_t n)
{
    switch (config_setting_type(s)) {
    case CONFIG_TYPE_INT:
    case CONFIG_TYPE_INT64:
        snprintf(buf, n, "integer %lld", config_setting_get_int64(s));
        break;
    case CONFIG_TYPE_FLOAT:
        snprintf(buf, n, "float %.15g", config_setting_get_float(s));
        break;
    case CONFIG_TYPE_STRING:
        snprintf(buf, n, "string \"%s\"", config_setting_get_string(s));
        break;
    case CONFIG_TYPE_BOOL:
        snprintf(buf, n, "boolean %s", config_setting_get_bool(s) ? "true" : "false");
        break;
    case CONFIG_TYPE_GROUP:
        snprintf(buf, n, "a group { ... }");
        break;
    case CONFIG_TYPE_LIST:
        snprintf(buf, n, "a list ( ... )");
        break;
    default:
        snprintf(buf, n, "an array [ ... ]");
        break;
    }
}

static const char *expected_text(kc_type t)
{
    static const char *const text[] = {"an integer", "a number", "a boolean", "a string",
                                       "a list ( {...}, ... ) of groups"};
    return text[t];
}

static int fail_type(const load_ctx *c, const config_setting_t *s, const char *key,
                     const kc_schema_entry *e)
{
    char got[TEXT_MAX], range[TEXT_MAX];
    describe(s, got, sizeof got);
    kc_schema_range_text(e, range, sizeof range);
    return fail_at(c, s, key, range, "expected %s, got %s", expected_text(e->type), got);
}

/* ---- keys ---- */

/* Append s to out[0..KEY_MAX), truncating. */
static void key_append(char out[KEY_MAX], const char *s)
{
    size_t len = strlen(out), add = strlen(s);
    if (add > KEY_MAX - 1 - len)
        add = KEY_MAX - 1 - len;
    memcpy(out + len, s, add);
    out[len + add] = '\0';
}

/* out = prefix.name (or name when prefix is ""), truncated to KEY_MAX. */
static void join(char out[KEY_MAX], const char *prefix, const char *name)
{
    out[0] = '\0';
    key_append(out, prefix);
    if (*prefix)
        key_append(out, ".");
    key_append(out, name);
}

/* out = prefix.i (the key of a list entry). */
static void join_index(char out[KEY_MAX], const char *prefix, int i)
{
    char idx[16];
    snprintf(idx, sizeof idx, "%d", i);
    join(out, prefix, idx);
}

/* Drop the last component of a dotted key/pattern in place ("a.b" -> "a", "a" -> ""). */
static void parent_of(char *key)
{
    char *dot = strrchr(key, '.');
    if (dot)
        *dot = '\0';
    else
        key[0] = '\0';
}

static int is_number_type(int t)
{
    return t == CONFIG_TYPE_INT || t == CONFIG_TYPE_INT64 || t == CONFIG_TYPE_FLOAT;
}

/* ---- storing and checking scalars from the configuration ---- */

static int store_number(const load_ctx *c, const config_setting_t *s, const char *key,
                        const kc_schema_entry *e, void *base)
{
    int t = config_setting_type(s);
    int ok = e->type == KC_TYPE_FLOAT ? is_number_type(t)
                                      : t == CONFIG_TYPE_INT || t == CONFIG_TYPE_INT64;
    double v;
    char range[TEXT_MAX];
    if (!ok)
        return fail_type(c, s, key, e);
    v = t == CONFIG_TYPE_FLOAT ? config_setting_get_float(s) : (double)config_setting_get_int64(s);
    kc_schema_range_text(e, range, sizeof range);
    if (!isfinite(v))
        return fail_at(c, s, key, range, "%.15g is not a finite number", v);
    if (!kc_schema_in_range(e, v)) {
        if (t == CONFIG_TYPE_FLOAT)
            return fail_at(c, s, key, range, "%.15g is out of range", v);
        return fail_at(c, s, key, range, "%lld is out of range", config_setting_get_int64(s));
    }
    kc_schema_store(e, base, v, NULL);
    return KC_OK;
}

static int store_string(const load_ctx *c, const config_setting_t *s, const char *key,
                        const kc_schema_entry *e, void *base)
{
    const char *str;
    char range[TEXT_MAX];
    if (config_setting_type(s) != CONFIG_TYPE_STRING)
        return fail_type(c, s, key, e);
    str = config_setting_get_string(s);
    kc_schema_range_text(e, range, sizeof range);
    if (!kc_schema_is_choice(e, str))
        return fail_at(c, s, key, range, "\"%s\" is not one of the choices", str);
    kc_schema_store(e, base, 0, str);
    return KC_OK;
}

static int store_scalar(const load_ctx *c, const config_setting_t *s, const char *key,
                        const kc_schema_entry *e, void *base)
{
    switch (e->type) {
    case KC_TYPE_INT:
    case KC_TYPE_FLOAT:
        return store_number(c, s, key, e, base);
    case KC_TYPE_BOOL:
        if (config_setting_type(s) != CONFIG_TYPE_BOOL)
            return fail_type(c, s, key, e);
        kc_schema_store(e, base, config_setting_get_bool(s), NULL);
        return KC_OK;
    case KC_TYPE_STRING:
        return store_string(c, s, key, e, base);
    case KC_TYPE_LIST:
        break;
    }
    return fail_type(c, s, key, e);
}

/* Remember the line of setting s, the value of schema row e: in a list entry (base inside the
 * list's elements), or entry `elem` of the list row e itself (-1: the list as a whole). */
static void record_line(const load_ctx *c, const kc_schema_entry *e, const void *base, int elem,
                        const config_setting_t *s)
{
    size_t n;
    const kc_schema_entry *t = kc_schema_table(&n);
    const kc_schema_entry *list = kc_schema_list_of(e);
    size_t row = (size_t)(e - t);
    if (list && base)
        elem = (int)((size_t)((const char *)base - ((const char *)c->d + list->list_offset)) /
                     list->size);
    if (row < KC_SCENE_MAX_ENTRIES && elem <= KC_MAX_SEGMENTS && !config_setting_get_hook(s))
        c->sc->line[row][elem + 1] = config_setting_source_line(s);
}

/* ---- walking the configuration tree ---- */

static int walk_group(const load_ctx *c, config_setting_t *g, const char *key, const char *pat,
                      void *base);

/* Required keys below the group g (key/pattern key/pat; "" for the root). The location of
 * a missing key is g (its line), or the file for the root. */
static int check_required(const load_ctx *c, config_setting_t *g, const char *key, const char *pat)
{
    size_t n, plen = strlen(pat);
    const kc_schema_entry *t = kc_schema_table(&n);
    for (size_t i = 0; i < n; i++) {
        const char *rest = t[i].key + (plen ? plen + 1 : 0);
        char full[KEY_MAX], range[TEXT_MAX];
        if (t[i].def_kind != KC_DEF_REQUIRED)
            continue;
        if (plen && (strncmp(t[i].key, pat, plen) != 0 || t[i].key[plen] != '.'))
            continue;
        if (strchr(rest, '*') || config_setting_lookup(g, rest))
            continue;
        join(full, key, rest);
        kc_schema_range_text(&t[i], range, sizeof range);
        return fail_at(c, plen ? g : NULL, full, range, "missing required key");
    }
    return KC_OK;
}

/* A list of groups (e is its KC_TYPE_LIST entry): length, then every element. */
static int walk_list(const load_ctx *c, config_setting_t *s, const char *key,
                     const kc_schema_entry *e)
{
    char range[TEXT_MAX], ekey[KEY_MAX], epat[KEY_MAX], got[TEXT_MAX];
    int n, rc;
    if (!config_setting_is_list(s))
        return fail_type(c, s, key, e);
    n = config_setting_length(s);
    kc_schema_range_text(e, range, sizeof range);
    if (!kc_schema_in_range(e, n))
        return fail_at(c, s, key, range, "%d entries", n);
    kc_schema_store(e, c->d, n, NULL);
    record_line(c, e, NULL, -1, s);
    join(epat, e->key, "*");
    for (int i = 0; i < n; i++) {
        config_setting_t *el = config_setting_get_elem(s, (unsigned)i);
        void *base = (char *)c->d + e->list_offset + (size_t)i * e->size;
        join_index(ekey, key, i);
        if (!config_setting_is_group(el)) {
            describe(el, got, sizeof got);
            kc_schema_children(epat, range, sizeof range);
            return fail_at(c, el, ekey, range, "expected a group { ... }, got %s", got);
        }
        record_line(c, e, NULL, i, el);
        rc = walk_group(c, el, ekey, epat, base);
        if (rc == KC_OK)
            rc = check_required(c, el, ekey, epat);
        if (rc != KC_OK)
            return rc;
    }
    return KC_OK;
}

/* One member s of a group: key/pat are its own key and pattern. */
static int walk_member(const load_ctx *c, config_setting_t *s, const char *key, const char *pat,
                       void *base)
{
    const kc_schema_entry *e = kc_schema_find(pat);
    char allowed[TEXT_MAX], got[TEXT_MAX], parent[KEY_MAX];
    if (e && e->type == KC_TYPE_LIST)
        return walk_list(c, s, key, e);
    if (e) {
        record_line(c, e, base, -1, s);
        return store_scalar(c, s, key, e, base);
    }
    if (kc_schema_is_group(pat)) {
        if (config_setting_is_group(s))
            return walk_group(c, s, key, pat, base);
        describe(s, got, sizeof got);
        kc_schema_children(pat, allowed, sizeof allowed);
        return fail_at(c, s, key, allowed, "expected a group { ... } of keys, got %s", got);
    }
    snprintf(parent, sizeof parent, "%s", pat);
    parent_of(parent);
    kc_schema_children(parent, allowed, sizeof allowed);
    return fail_at(c, s, key, allowed, "unknown key");
}

static int walk_group(const load_ctx *c, config_setting_t *g, const char *key, const char *pat,
                      void *base)
{
    int n = config_setting_length(g);
    for (int i = 0; i < n; i++) {
        config_setting_t *s = config_setting_get_elem(g, (unsigned)i);
        char ckey[KEY_MAX], cpat[KEY_MAX];
        int rc;
        join(ckey, key, config_setting_name(s));
        join(cpat, pat, config_setting_name(s));
        rc = walk_member(c, s, ckey, cpat, base);
        if (rc != KC_OK)
            return rc;
    }
    return KC_OK;
}

/* ---- --set overrides ---- */

static int is_list_pattern(const char *pat)
{
    const kc_schema_entry *e = kc_schema_find(pat);
    return e && e->type == KC_TYPE_LIST;
}

/* The --set KEY's schema entry (a scalar), or an error naming the allowed keys. */
static int set_entry(const load_ctx *c, const char *set, const char *key, const kc_schema_entry **e)
{
    char pat[KEY_MAX], allowed[TEXT_MAX];
    *e = NULL;
    if (kc_schema_pattern(key, pat, sizeof pat) != 0)
        snprintf(pat, sizeof pat, "%s", key); /* too long: unknown */
    else
        *e = kc_schema_find(pat);
    if (*e && (*e)->type != KC_TYPE_LIST)
        return KC_OK;
    if (*e || kc_schema_is_group(pat)) {
        kc_schema_children(pat, allowed, sizeof allowed);
        return fail_set(c, set, key, allowed, "is a %s, not a value; --set a key inside it",
                        *e ? "list" : "group");
    }
    do /* the deepest known group or list above the key names the allowed keys */
        parent_of(pat);
    while (pat[0] && !kc_schema_is_group(pat) && !is_list_pattern(pat));
    kc_schema_children(pat, allowed, sizeof allowed);
    return fail_set(c, set, key, allowed, "unknown key");
}

/* Step from the aggregate *cur into the component NAME of the --set key; prefix is the key
 * up to and including NAME, pat its pattern. A missing group is created. */
static int set_step(const load_ctx *c, const char *set, const char *key, config_setting_t **cur,
                    const char *name, const char *prefix, const char *pat)
{
    const kc_schema_entry *e = kc_schema_find(pat);
    int want_list = is_list_pattern(pat);
    char got[TEXT_MAX], allowed[TEXT_MAX];
    if (pat[strlen(pat) - 1] == '*') { /* list index, 0-based */
        unsigned long idx = strtoul(name, NULL, 10);
        int n = config_setting_length(*cur);
        if (n > 0)
            snprintf(allowed, sizeof allowed, "0..%d", n - 1);
        else
            snprintf(allowed, sizeof allowed, "none, the list is empty");
        if (idx >= (unsigned long)n)
            return fail_set(c, set, key, allowed, "index %s is out of range", name);
        *cur = config_setting_get_elem(*cur, (unsigned)idx);
    } else {
        config_setting_t *next = config_setting_get_member(*cur, name);
        if (!next && want_list)
            return fail_set(c, set, key, "none, the list is empty",
                            "%s is not in the file, so it has no entry to set", prefix);
        if (!next)
            next = config_setting_add(*cur, name, CONFIG_TYPE_GROUP);
        if (!next)
            return fail_set(c, set, key, NULL, "cannot create %s", prefix);
        *cur = next;
    }
    if (want_list ? config_setting_is_list(*cur) : config_setting_is_group(*cur))
        return KC_OK;
    describe(*cur, got, sizeof got);
    if (want_list)
        kc_schema_range_text(e, allowed, sizeof allowed);
    else
        kc_schema_children(pat, allowed, sizeof allowed);
    return fail_set(c, set, key, allowed, "%s in the file is %s, not %s", prefix, got,
                    want_list ? "a list" : "a group");
}

/* The scalar setting for the --set key (type e), created if absent, replaced if it has
 * another type. */
static int set_target(const load_ctx *c, config_setting_t *root, const char *set, const char *key,
                      const kc_schema_entry *e, config_setting_t **out)
{
    static const int cfg_type[] = {CONFIG_TYPE_INT, CONFIG_TYPE_FLOAT, CONFIG_TYPE_BOOL,
                                   CONFIG_TYPE_STRING, CONFIG_TYPE_LIST};
    config_setting_t *cur = root, *s;
    char pat[KEY_MAX] = "";
    const char *p = key;
    for (;;) {
        size_t len = strcspn(p, ".");
        char name[KEY_MAX], npat[KEY_MAX], prev[KEY_MAX], prefix[KEY_MAX];
        int rc;
        if (!p[len])
            break;
        snprintf(name, sizeof name, "%.*s", (int)len, p);
        snprintf(prefix, sizeof prefix, "%.*s", (int)(p + len - key), key);
        kc_schema_pattern(name, npat, sizeof npat);
        snprintf(prev, sizeof prev, "%s", pat);
        join(pat, prev, npat);
        rc = set_step(c, set, key, &cur, name, prefix, pat);
        if (rc != KC_OK)
            return rc;
        p += len + 1;
    }
    s = config_setting_get_member(cur, p);
    if (s && config_setting_type(s) != cfg_type[e->type]) {
        config_setting_remove(cur, p);
        s = NULL;
    }
    if (!s)
        s = config_setting_add(cur, p, cfg_type[e->type]);
    if (!s)
        return fail_set(c, set, key, NULL, "cannot create the setting");
    *out = s;
    return KC_OK;
}

/* Apply one override "KEY=VALUE". */
static int apply_set(const load_ctx *c, config_t *cfg, const char *set)
{
    const char *eq = strchr(set, '=');
    const kc_schema_entry *e;
    config_setting_t *s = NULL;
    char key[KEY_MAX], str[KEY_MAX], problem[TEXT_MAX], range[TEXT_MAX];
    double num = 0;
    int rc;
    if (!eq || eq == set)
        return fail_set(c, set, NULL, "KEY=VALUE, e.g. segments.0.lambda=0.7",
                        "expected KEY=VALUE");
    if (eq - set >= KEY_MAX)
        return fail_set(c, set, NULL, NULL, "key longer than %d characters", KEY_MAX - 1);
    snprintf(key, sizeof key, "%.*s", (int)(eq - set), set);
    rc = set_entry(c, set, key, &e);
    if (rc != KC_OK)
        return rc;
    kc_schema_range_text(e, range, sizeof range);
    /* choices and string lengths are checked with the file's values, in walk_group */
    if (kc_schema_parse(e, eq + 1, &num, str, sizeof str, problem, sizeof problem) != 0)
        return fail_set(c, set, key, range, "%s", problem);
    rc = set_target(c, config_root_setting(cfg), set, key, e, &s);
    if (rc != KC_OK)
        return rc;
    if (e->type == KC_TYPE_INT)
        config_setting_set_int(s, (int)num);
    else if (e->type == KC_TYPE_FLOAT)
        config_setting_set_float(s, num);
    else if (e->type == KC_TYPE_BOOL)
        config_setting_set_bool(s, num != 0);
    else
        config_setting_set_string(s, str);
    config_setting_set_hook(s, (void *)set); /* read back only as const char * */
    return KC_OK;
}

/* ---- the definition's own checks (the engine's), located by the lines recorded ---- */

static int def_checks(const load_ctx *c, int (*check)(const kc_def *, kc_error *))
{
    kc_error e;
    if (check(c->d, &e) == KC_OK)
        return KC_OK;
    kc_scene_error(c->sc, &e, c->err, c->errlen);
    if (c->key)
        snprintf(c->key, KC_ERROR_KEY, "%s", e.key);
    return KC_ESCENE;
}

/* ---- cross-key checks of the crawl keys: keys given that would do nothing ---- */

static int check_given(const load_ctx *c, config_t *cfg)
{
    const kc_def *sc = c->d;
    config_setting_t *list = config_lookup(cfg, "anchors");
    char key[KEY_MAX];
    /* no key may silently do nothing: the keys of one anchor model are refused on the other */
    static const char *const elastic_only[] = {"sheet_modulus", "sheet_thickness", "foam_modulus"};
    int n_rigid = 0, n_elastic = 0;
    for (int i = 0; i < sc->n_anchors; i++) {
        int rigid = sc->anchors[i].model == KC_ANCHOR_RIGID;
        n_rigid += rigid;
        n_elastic += !rigid;
        config_setting_t *el = config_setting_get_elem(list, (unsigned)i);
        for (size_t k = 0; rigid && k < sizeof elastic_only / sizeof *elastic_only; k++) {
            config_setting_t *given = config_setting_get_member(el, elastic_only[k]);
            if (given) {
                snprintf(key, sizeof key, "anchors.%d.%s", i, elastic_only[k]);
                return fail_at(c, given, key, "only with anchors.*.model = \"elastic\"",
                               "has no effect on rigid anchors");
            }
        }
    }
    config_setting_t *given = config_lookup(cfg, "foam.stiffness");
    if (given && n_rigid == 0)
        return fail_at(c, given, "foam.stiffness", "only with anchors.*.model = \"rigid\"",
                       "has no effect: no anchor group is rigid (the elastic foam is "
                       "anchors.*.foam_modulus)");
    given = config_lookup(cfg, "coupling");
    if (given && sc->coupling && n_elastic == 0)
        return fail_at(c, given, "coupling", "true only with elastic anchors",
                       "has no effect: no anchor group is elastic (rigid anchors never couple)");
    return KC_OK;
}

int kc_scene_key_line(const kc_scene *sc, const char *key, char *loc, size_t n)
{
    size_t k = strlen(key);
    for (int i = sc->n_sets - 1; i >= 0; i--) /* the last override of KEY wins */
        if (!strncmp(sc->sets[i], key, k) && sc->sets[i][k] == '=') {
            snprintf(loc, n, "--set %s", sc->sets[i]);
            return 0;
        }
    /* the line recorded when the file was read: of KEY's row, or of its list entry */
    char pat[KEY_MAX];
    unsigned line = 0;
    size_t nt;
    const kc_schema_entry *t = kc_schema_table(&nt);
    if (kc_schema_pattern(key, pat, sizeof pat) == 0) {
        const char *digit = strpbrk(key, "0123456789");
        int elem = digit && (digit == key || digit[-1] == '.') ? atoi(digit) : -1;
        if (elem > KC_MAX_SEGMENTS)
            elem = -1;
        const kc_schema_entry *e = kc_schema_find(pat);
        size_t len = strlen(pat);
        if (!e && len > 2 && !strcmp(pat + len - 2, ".*")) { /* "segments.0": the entry */
            pat[len - 2] = '\0';
            e = kc_schema_find(pat);
        }
        if (e && (size_t)(e - t) < KC_SCENE_MAX_ENTRIES)
            line = sc->line[e - t][elem + 1];
        const kc_schema_entry *list = e ? kc_schema_list_of(e) : NULL;
        if (!line && list && elem >= 0) /* a key not in the file: its list entry's line */
            line = sc->line[list - t][elem + 1];
    }
    if (line > 0)
        snprintf(loc, n, "%s:%u", sc->file, line);
    else
        snprintf(loc, n, "%s", sc->file);
    return (int)line;
}

/* ---- loading ---- */

static int read_file(const load_ctx *c, config_t *cfg)
{
    char loc[KEY_MAX + 600];
    const char *file;
    int saved;
    errno = 0;
    if (c->text ? config_read_string(cfg, c->text) : config_read_file(cfg, c->file))
        return KC_OK;
    saved = errno;
    if (!c->text && config_error_type(cfg) == CONFIG_ERR_FILE_IO) {
        struct stat sb;
        if (stat(c->file, &sb) == 0 && S_ISDIR(sb.st_mode))
            saved = EISDIR;
        return fail_at(c, NULL, NULL, NULL, "cannot read: %s",
                       saved ? strerror(saved) : config_error_text(cfg));
    }
    file = config_error_file(cfg) ? config_error_file(cfg) : c->file;
    if (!c->text && config_error_line(cfg) == 1) { /* libconfig reads no byte-order mark: say so */
        unsigned char head[3] = {0};
        FILE *f = fopen(file, "rb");
        size_t got = f ? fread(head, 1, sizeof head, f) : 0;
        if (f)
            fclose(f);
        if (got == 3 && head[0] == 0xEF && head[1] == 0xBB && head[2] == 0xBF) {
            snprintf(loc, sizeof loc, "%s:1", file);
            return fail_loc(c, loc, "the file starts with a UTF-8 byte-order mark (BOM), which "
                            "libconfig cannot read: save it as UTF-8 without BOM");
        }
        if (got >= 2 && ((head[0] == 0xFF && head[1] == 0xFE) || (head[0] == 0xFE && head[1] == 0xFF))) {
            snprintf(loc, sizeof loc, "%s:1", file);
            return fail_loc(c, loc, "UTF-16 text: save the scene as UTF-8 (without BOM) or ASCII");
        }
    }
    snprintf(loc, sizeof loc, "%s:%d", file, config_error_line(cfg));
    return fail_loc(c, loc, "%s", config_error_text(cfg));
}

static int store_defaults(kc_scene *sc)
{
    size_t n;
    const kc_schema_entry *t = kc_schema_table(&n);
    if (n > KC_SCENE_MAX_ENTRIES)
        return KC_ESCENE;
    for (size_t i = 0; i < n; i++) {
        char str[64], problem[128];
        double num;
        if (t[i].def_kind == KC_DEF_VALUE && t[i].type != KC_TYPE_LIST &&
            kc_schema_parse(&t[i], t[i].def, &num, str, sizeof str, problem, sizeof problem))
            return KC_ESCENE;
    }
    kc_def_default(&sc->def);
    return KC_OK;
}

static int load(const load_ctx *c, config_t *cfg, const char *const *sets, int n_sets)
{
    int rc;
    if (strlen(c->file) >= sizeof c->sc->file)
        return fail_at(c, NULL, NULL, NULL, "path longer than %zu bytes", sizeof c->sc->file - 1);
    snprintf(c->sc->file, sizeof c->sc->file, "%s", c->file);
    if (store_defaults(c->sc) != KC_OK)
        return fail_at(c, NULL, NULL, NULL, "internal error: bad default in the schema");
    rc = read_file(c, cfg);
    for (int i = 0; rc == KC_OK && i < n_sets; i++)
        rc = apply_set(c, cfg, sets[i]);
    /* the root exists only after config_read_file (which replaces it) */
    if (rc == KC_OK)
        rc = walk_group(c, config_root_setting(cfg), "", "", c->d);
    if (rc == KC_OK)
        rc = check_required(c, config_root_setting(cfg), "", "");
    if (rc == KC_OK)
        rc = def_checks(c, kc_def_check_segments);
    if (rc == KC_OK)
        rc = def_checks(c, kc_def_check_crawl);
    if (rc == KC_OK)
        rc = check_given(c, cfg);
    return rc;
}

static int load_scene(const load_ctx *cc, const char *const *sets, int n_sets)
{
    load_ctx c = *cc;
    kc_scene *sc = c.sc;
    config_t cfg;
    int rc;
    if (c.errlen > 0)
        c.err[0] = '\0';
    if (c.key)
        c.key[0] = '\0';
    memset(sc, 0, sizeof *sc);
    sc->sets = sets;
    sc->n_sets = n_sets;
    config_init(&cfg);
    rc = load(&c, &cfg, sets, n_sets);
    config_destroy(&cfg);
    return rc;
}

int kc_scene_load(kc_scene *sc, const char *file, const char *const *sets, int n_sets, char *err,
                  size_t errlen)
{
    load_ctx c = {.sc = sc, .d = &sc->def, .file = file, .err = err, .errlen = errlen};
    return load_scene(&c, sets, n_sets);
}

int kc_scene_load_src(kc_scene *sc, const char *name, const char *text, const char *const *sets,
                      int n_sets, kc_error *e)
{
    load_ctx c = {.sc = sc, .d = &sc->def, .file = name, .text = text, .err = e->text,
                  .errlen = sizeof e->text, .key = e->key};
    e->status = load_scene(&c, sets, n_sets);
    return e->status;
}

int kc_scene_write(const char *file, const char *const *sets, int n_sets, FILE *out,
                   char *err, size_t errlen)
{
    kc_scene *sc = malloc(sizeof *sc);
    if (!sc) {
        snprintf(err, errlen, "out of memory");
        return KC_ENOMEM;
    }
    load_ctx c = {.sc = sc, .d = &sc->def, .file = file, .err = err, .errlen = errlen};
    config_t cfg;
    if (errlen > 0)
        err[0] = '\0';
    memset(sc, 0, sizeof *sc);
    config_init(&cfg);
    int rc = load(&c, &cfg, sets, n_sets);
    if (rc == KC_OK) {
        config_write(&cfg, out);
        if (ferror(out)) {
            snprintf(err, errlen, "the fitted scene: write failed: %s", strerror(errno));
            rc = KC_EIO;
        }
    }
    config_destroy(&cfg);
    free(sc);
    return rc;
}

/* ---------------------------------------------------------------- override lists */

static int sets_full(const char *what, char *err, size_t errlen)
{
    snprintf(err, errlen, "%.200s: too many overrides (allowed: at most %d per scene load, "
             "counting the --set options and those the command adds: --cycles, the sweep's "
             "engine and --grid values, the fitted --free values)", what, KC_MAX_SETS);
    return KC_ESCENE;
}

void kc_sets_init(kc_sets *s)
{
    s->n = 0;
    s->used = 0;
}

int kc_sets_add(kc_sets *s, const char *kv, char *err, size_t errlen)
{
    if (s->n >= KC_MAX_SETS)
        return sets_full(kv, err, errlen);
    s->v[s->n++] = kv;
    return KC_OK;
}

int kc_sets_add_all(kc_sets *s, const char *const *kv, int n, char *err, size_t errlen)
{
    for (int k = 0; k < n; k++)
        if (kc_sets_add(s, kv[k], err, errlen))
            return KC_ESCENE;
    return KC_OK;
}

int kc_sets_addf(kc_sets *s, char *err, size_t errlen, const char *fmt, ...)
{
    char *at = s->pool + s->used;
    size_t room = sizeof s->pool - s->used;
    va_list ap;
    va_start(ap, fmt);
    int len = vsnprintf(at, room, fmt, ap);
    va_end(ap);
    if (len < 0 || (size_t)len >= room) {
        snprintf(err, errlen, "%.200s: too many overrides (allowed: at most %zu bytes of "
                 "generated --set text per scene load)", len < 0 ? fmt : at, sizeof s->pool);
        return KC_ESCENE;
    }
    if (s->n >= KC_MAX_SETS)
        return sets_full(at, err, errlen);
    s->used += (size_t)len + 1;
    s->v[s->n++] = at;
    return KC_OK;
}
