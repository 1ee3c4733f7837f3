/* A program using the installed library (tests/install/test_install.sh): `crawl run SCENE
 * [--set KEY=VALUE]... --json` through <kcrawl/kcrawl.h>, the scene read from the file
 * (consumer file SCENE SET...) or from its text (consumer string SCENE SET...); prints the
 * JSON document, or the error as `crawl` does ("crawl: MESSAGE", exit 2 or 1). */
#include <kcrawl/kcrawl.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "slurp.h"

int main(int argc, char **argv)
{
    if (argc < 3 || (strcmp(argv[1], "file") && strcmp(argv[1], "string"))) {
        fprintf(stderr, "usage: consumer file|string SCENE [KEY=VALUE]...\n");
        return 2;
    }
    if (KCRAWL_VERSION_MAJOR != 0 || strcmp(kcrawl_version(), KCRAWL_VERSION_STRING)) {
        fprintf(stderr, "consumer: header %s, library %s\n", KCRAWL_VERSION_STRING,
                kcrawl_version());
        return 1;
    }
    const char *const *sets = (const char *const *)argv + 3;
    kcrawl_error err;
    kcrawl_scene *sc;
    if (!strcmp(argv[1], "file")) {
        sc = kcrawl_scene_file(argv[2], sets, argc - 3, &err);
    } else {
        char *text = slurp(argv[2]);
        if (!text) {
            perror(argv[2]);
            return 1;
        }
        sc = kcrawl_scene_string(text, argv[2], sets, argc - 3, &err);
        free(text);
    }
    kcrawl_result *r = NULL;
    if (sc)
        kcrawl_run(sc, 0, &r, &err);
    kcrawl_scene_free(sc);
    if (!r) {
        fprintf(stderr, "crawl: %s\n", err.message);
        return err.status == KCRAWL_ESCENE ? 2 : 1;
    }
    printf("%s\n", kcrawl_result_json(r));
    kcrawl_result_free(r);
    return 0;
}
