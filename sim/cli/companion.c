/* The companions of `crawl` (see companion.h). */
#define _POSIX_C_SOURCE 200809L
#include "sim/cli/companion.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* The search places, relative to the executable's directory: the directory itself, and the
 * install's LIBDIR/kcrawl/ as seen from its BINDIR (CMakeLists.txt, GNUInstallDirs). */
#ifndef KC_COMPANION_LIBDIR
#define KC_COMPANION_LIBDIR "../lib/kcrawl/"
#endif
static const char *const places[] = {"", KC_COMPANION_LIBDIR};

int kc_companion_path(const char *name, char *path, size_t n, char *err, size_t n_err)
{
    char dir[4096];
    ssize_t len = readlink("/proc/self/exe", dir, sizeof dir - 1);
    if (len <= 0) {
        snprintf(err, n_err, "%s: cannot find the running executable (/proc/self/exe)", name);
        return -1;
    }
    dir[len] = '\0';
    char *slash = strrchr(dir, '/');
    if (slash)
        slash[1] = '\0';
    size_t used = (size_t)snprintf(err, n_err, "%s not found (looked for", name);
    for (size_t k = 0; k < sizeof places / sizeof *places; k++) {
        int w = snprintf(path, n, "%s%s%s", dir, places[k], name);
        if (w > 0 && (size_t)w < n && access(path, F_OK) == 0)
            return 0;
        if (used < n_err)
            used += (size_t)snprintf(err + used, n_err - used, "%s %s%s%s", k ? " and" : "", dir,
                                     places[k], name);
    }
    if (used < n_err)
        snprintf(err + used, n_err - used, ")");
    return -1;
}

const char *kc_mpi_launcher(void)
{
    static const char *const vars[] = {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"};
    for (size_t k = 0; k < sizeof vars / sizeof *vars; k++) {
        const char *s = getenv(vars[k]);
        if (s && *s)
            return vars[k];
    }
    return NULL;
}
