/* test_provenance: the pieces of the outputs' provenance (sim/io/provenance.h) against
 * independent references: SHA-256 against the FIPS 180-2 test vectors, the resolved scene
 * text against the values written in scenes/prototype.cfg and the --set overrides, the JSON
 * object's fields. (The file hashes and the command line are checked end to end in
 * tests/test_cli.sh against sha256sum and the arguments given.) */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kcrawl/version.h"
#include "sim/io/provenance.h"
#include "sim/io/scene.h"
#include "tests/check.h"

static void sha256_vectors(void)
{
    char hex[65];
    kc_sha256_hex("abc", 3, hex);
    CHECK(!strcmp(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"));
    kc_sha256_hex("", 0, hex);
    CHECK(!strcmp(hex, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"));
    const char *two = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    kc_sha256_hex(two, strlen(two), hex);
    CHECK(!strcmp(hex, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"));
}

/* The resolved text of the prototype with OVERRIDES, in a malloc'd string. */
static char *resolved(const char *const *sets, int n)
{
    static kc_scene sc;
    char err[2048], *text = NULL;
    size_t len = 0;
    if (kc_scene_load(&sc, KC_SRC("scenes/prototype.cfg"), sets, n, err, sizeof err)) {
        printf("  %s\n", err);
        return NULL;
    }
    FILE *m = open_memstream(&text, &len);
    if (!m)
        return NULL;
    kc_resolved_scene(&sc.def, m);
    fclose(m);
    return text;
}

static void resolved_text(void)
{
    char *t = resolved(NULL, 0);
    CHECK(t != NULL);
    if (!t)
        return;
    /* scenes/prototype.cfg: segments ( {N = 8; P = 30.0; lambda = 0.8; L0 = 15.0}, {..., lambda
     * = 0.6; L0 = 5.0} ) */
    CHECK(!strncmp(t, "segments = 2\n", 13)); /* the first row of the schema table */
    CHECK(strstr(t, "\nsegments.0.lambda = 0.8\n") != NULL);
    CHECK(strstr(t, "\nsegments.1.lambda = 0.6\n") != NULL);
    CHECK(strstr(t, "\nsegments.0.L0 = 15\n") != NULL);
    CHECK(strstr(t, "\nsegments.1.P = 30\n") != NULL);
    CHECK(strstr(t, "\nsegments.0.N = 8\n") != NULL);
    CHECK(strstr(t, "analysis = \"path\"\n") != NULL);
    CHECK(strstr(t, "segments.2.") == NULL); /* only the entries the list has */
    const char *set[] = {"segments.1.lambda=0.63", "analysis=segment"};
    char *u = resolved(set, 2);
    CHECK(u && strstr(u, "\nsegments.1.lambda = 0.63\n") && strstr(u, "analysis = \"segment\"\n"));
    CHECK(u && strlen(u) == strlen(t) + 1 + 3); /* "0.63" for "0.6", "segment" for "path" */
    free(u);
    free(t);
}

static void object(void)
{
    static kc_scene sc;
    char err[2048];
    CHECK(kc_scene_load(&sc, KC_SRC("scenes/prototype.cfg"), NULL, 0, err, sizeof err) == 0);
    char a0[] = "crawl", a1[] = "path";
    char *argv[] = {a0, a1};
    json_t *p = kc_provenance_json(2, argv, KC_SRC("scenes/prototype.cfg"), &sc.def, 3);
    CHECK(p != NULL);
    CHECK(!strcmp(json_string_value(json_object_get(p, "tool")), "kresling-crawl"));
    CHECK(!strcmp(json_string_value(json_object_get(p, "version")), KCRAWL_VERSION_STRING));
    CHECK(json_array_size(json_object_get(p, "command_line")) == 2);
    CHECK(json_integer_value(json_object_get(p, "threads")) == 3);
    json_t *s = json_object_get(p, "scene");
    CHECK(strlen(json_string_value(json_object_get(s, "sha256"))) == 64);
    CHECK(strlen(json_string_value(json_object_get(s, "resolved_sha256"))) == 64);
    json_decref(p);
    p = kc_provenance_json(0, NULL, NULL, NULL, 1);
    CHECK(json_is_null(json_object_get(p, "scene")));
    json_decref(p);
    p = kc_provenance_json(0, NULL, "/nonexistent/scene.cfg", NULL, 1);
    s = json_object_get(p, "scene");
    CHECK(json_is_null(json_object_get(s, "sha256")) && !json_object_get(s, "resolved_sha256"));
    json_decref(p);
}

static const check_case cases[] = {CHECK_CASE(sha256_vectors), CHECK_CASE(resolved_text),
                                   CHECK_CASE(object)};

int main(int argc, char **argv)
{
    return check_main(argc, argv, cases, CHECK_COUNT(cases));
}
