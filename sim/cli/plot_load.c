/* Loading the plot module (plot_module.h). */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdio.h>

#include "sim/cli/companion.h"
#include "sim/cli/plot_module.h"

const kc_plot_module *kc_plot_module_load(char *err, size_t n)
{
    static const kc_plot_module *table;
    if (table)
        return table;
    char path[4096], why[8192];
    if (kc_companion_path(KC_PLOT_MODULE_FILE, path, sizeof path, why, sizeof why)) {
        snprintf(err, n, "the plot module: %s (it is built with crawl)", why);
        return NULL;
    }
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        const char *e = dlerror();
        snprintf(err, n, "the plot module %s cannot be loaded: %s", path, e ? e : "dlopen failed");
        return NULL;
    }
    const kc_plot_module *t = dlsym(h, KC_PLOT_MODULE_SYMBOL);
    if (!t || t->abi != KC_PLOT_MODULE_ABI) {
        snprintf(err, n, "the plot module %s is not this build's (%s)", path,
                 t ? "another table version" : "no " KC_PLOT_MODULE_SYMBOL);
        dlclose(h);
        return NULL;
    }
    return table = t;
}
