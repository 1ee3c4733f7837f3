/* Provenance of the outputs (provenance.h). */
#define _POSIX_C_SOURCE 200809L
#include "sim/io/provenance.h"

#include <gsl/gsl_version.h>
#include <libconfig.h>
#include <nettle/sha2.h>
#include <nettle/version.h>
#include <stdlib.h>
#include <string.h>

#include "kc_git_revision.h" /* KC_GIT_REVISION, written at build time */
#include "kcrawl/version.h"
#include "sim/engine/schema.h"
#include "sim/io/output.h"

#ifndef KC_ODE_VERSION
#define KC_ODE_VERSION "unknown"
#endif
#define KC_STR2(x) #x
#define KC_STR(x) KC_STR2(x)

/* The digest of ctx in hex[65]. */
static void digest_hex(struct sha256_ctx *ctx, char hex[65])
{
    uint8_t d[SHA256_DIGEST_SIZE];
    sha256_digest(ctx, sizeof d, d);
    for (size_t k = 0; k < sizeof d; k++)
        snprintf(hex + 2 * k, 3, "%02x", d[k]);
}

void kc_sha256_hex(const void *data, size_t n, char hex[65])
{
    struct sha256_ctx ctx;
    sha256_init(&ctx);
    sha256_update(&ctx, n, data);
    digest_hex(&ctx, hex);
}

/* The SHA-256 of FILE's bytes in hex[65]; 0, or -1 when it cannot be read. */
static int sha256_file(const char *file, char hex[65])
{
    FILE *f = fopen(file, "rb");
    if (!f)
        return -1;
    struct sha256_ctx ctx;
    uint8_t buf[65536];
    size_t got;
    sha256_init(&ctx);
    while ((got = fread(buf, 1, sizeof buf, f)) > 0)
        sha256_update(&ctx, got, buf);
    int bad = ferror(f);
    fclose(f);
    if (bad)
        return -1;
    digest_hex(&ctx, hex);
    return 0;
}

static void print_value(const kc_schema_entry *e, const void *base, const char *key, FILE *f)
{
    double v = kc_schema_get_num(e, base);
    char num[64];
    switch (e->type) {
    case KC_TYPE_FLOAT:
        kc_num_shortest(num, sizeof num, v);
        fprintf(f, "%s = %s\n", key, num);
        break;
    case KC_TYPE_BOOL:
        fprintf(f, "%s = %s\n", key, v != 0 ? "true" : "false");
        break;
    case KC_TYPE_STRING: {
        int i = (int)v, k = 0;
        while (e->choices && e->choices[k] && k < i)
            k++;
        fprintf(f, "%s = \"%s\"\n", key, e->choices && e->choices[k] ? e->choices[k] : "?");
        break;
    }
    default: /* int, and the length of a list */
        fprintf(f, "%s = %d\n", key, (int)v);
        break;
    }
}

void kc_resolved_scene(const kc_def *def, FILE *f)
{
    size_t n;
    const kc_schema_entry *t = kc_schema_table(&n);
    for (size_t r = 0; r < n; r++) {
        const kc_schema_entry *list = kc_schema_list_of(&t[r]);
        if (!list) { /* a top-level key, or a list's length */
            print_value(&t[r], def, t[r].key, f);
            continue;
        }
        int len = (int)kc_schema_get_num(list, def);
        size_t plen = strlen(list->key);
        for (int i = 0; i < len; i++) {
            char key[256];
            snprintf(key, sizeof key, "%s.%d%s", list->key, i, t[r].key + plen + 2);
            print_value(&t[r], (const char *)def + list->list_offset + (size_t)i * list->size,
                        key, f);
        }
    }
}

static json_t *scene_json(const char *file, const char *src, const kc_def *def)
{
    char hex[65];
    json_t *s = json_pack("{s:s}", "file", file);
    int st = src ? (kc_sha256_hex(src, strlen(src), hex), 0) : sha256_file(file, hex);
    json_object_set_new(s, "sha256", st ? json_null() : json_string(hex));
    if (def) {
        char *text = NULL;
        size_t len = 0;
        FILE *m = open_memstream(&text, &len);
        if (m) {
            kc_resolved_scene(def, m);
            if (fclose(m) == 0 && text) {
                kc_sha256_hex(text, len, hex);
                json_object_set_new(s, "resolved_sha256", json_string(hex));
            }
        }
        free(text);
    }
    return s;
}

static json_t *libraries_json(void)
{
    char ver[64], nettle[32];
    snprintf(ver, sizeof ver, "%d.%d.%d", LIBCONFIG_VER_MAJOR, LIBCONFIG_VER_MINOR,
             LIBCONFIG_VER_REVISION);
    snprintf(nettle, sizeof nettle, "%d.%d", nettle_version_major(), nettle_version_minor());
    return json_pack("{s:s, s:s, s:s, s:s, s:s}", "gsl", gsl_version, "ode", KC_ODE_VERSION,
                     "libconfig", ver, "jansson", jansson_version_str(), "nettle", nettle);
}

json_t *kc_provenance_json(int argc, char *const *argv, const char *scene_file,
                           const kc_def *def, int threads)
{
    return kc_provenance_json_src(argc, argv, scene_file, NULL, def, threads);
}

json_t *kc_provenance_json_src(int argc, char *const *argv, const char *scene_name,
                               const char *scene_text, const kc_def *def, int threads)
{
    json_t *cl = json_array();
    for (int i = 0; i < argc; i++)
        json_array_append_new(cl, json_string(argv[i]));
    return json_pack("{s:s, s:s, s:s, s:o, s:o, s:o, s:i}", "tool", KC_TOOL_NAME, "version",
                     KCRAWL_VERSION_STRING, "git_revision", KC_GIT_REVISION, "libraries",
                     libraries_json(), "command_line", cl, "scene",
                     scene_name ? scene_json(scene_name, scene_text, def) : json_null(), "threads",
                     threads);
}

void kc_version_print(FILE *f)
{
    json_t *lib = libraries_json();
    fprintf(f, "crawl (%s) %s\ngit revision: %s\n", KC_TOOL_NAME, KCRAWL_VERSION_STRING,
            KC_GIT_REVISION);
    const char *name;
    json_t *v;
    fputs("libraries:", f);
    json_object_foreach(lib, name, v) fprintf(f, " %s %s", name, json_string_value(v));
    fputs("\nlicence: GPL-3.0-or-later (LICENSE); cite: CITATION.cff\n", f);
    json_decref(lib);
}
