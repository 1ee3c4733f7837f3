/* Provenance: how an output was made. The one builder of the "provenance" object of every
 * JSON output of `crawl` and of `crawl --version` (README "Output schema", provenance):
 *
 *   tool          "kresling-crawl"
 *   version       KCRAWL_VERSION_STRING (CMakeLists.txt project(... VERSION))
 *   git_revision  `git rev-parse --short=12 HEAD` of the source tree when it was built, with
 *                 "-dirty" when tracked files had changes; "unknown" when the sources were
 *                 not a git checkout (or git was missing). Captured at every build
 *                 (cmake/git_revision.cmake), so it is current after a commit.
 *   libraries     {gsl, ode, libconfig, jansson, nettle}: the versions linked (GSL and
 *                 jansson as reported at run time; ODE, libconfig and nettle as built against:
 *                 ODE has no run-time version, and the `crawl` tools link them statically)
 *   command_line  argv, as given
 *   scene         {file, sha256, resolved_sha256} or null (a command without a scene):
 *                 sha256 is the SHA-256 of the file's bytes (null when it cannot be read);
 *                 resolved_sha256 the SHA-256 of the resolved scene text (kc_resolved_scene:
 *                 every schema key's effective value after the --set overrides and the
 *                 defaults), the same for two scenes that differ only in comments, layout or
 *                 keys given at their default value
 *   threads       the OpenMP threads the command could run on (1: serial)
 * SHA-256 by nettle (Debian nettle-dev). */
#ifndef KC_PROVENANCE_H
#define KC_PROVENANCE_H

#include <jansson.h>
#include <stdio.h>

#include "sim/engine/def.h"

#define KC_TOOL_NAME "kresling-crawl"

/* The provenance object (see above). scene_file NULL: "scene" is null; def NULL: no
 * resolved_sha256. NULL only when out of memory. */
json_t *kc_provenance_json(int argc, char *const *argv, const char *scene_file,
                           const kc_def *def, int threads);
/* The same for a scene given as text (scene_text, NUL-terminated; NULL: the file scene_name's
 * bytes): sha256 is the text's, scene_name its name (the library's kcrawl_scene_string). */
json_t *kc_provenance_json_src(int argc, char *const *argv, const char *scene_name,
                               const char *scene_text, const kc_def *def, int threads);

/* `crawl --version`: the tool, its version and git revision, the libraries' versions. */
void kc_version_print(FILE *f);

/* The resolved scene text: one line "KEY = VALUE" per schema key in the table's order, list
 * entries numbered ("segments.0.lambda = 0.7"), floats as the shortest text that reads back
 * exactly (kc_num_shortest), strings quoted, defaults derived later as nan. */
void kc_resolved_scene(const kc_def *def, FILE *f);

/* The SHA-256 of the n bytes at data as 64 lower-case hex digits and a NUL in hex[65]. */
void kc_sha256_hex(const void *data, size_t n, char hex[65]);

#endif
