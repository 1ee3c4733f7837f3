/* The world API (sim/engine/world.h) in `crawl`: each call forwarded to the world module
 * (world_module.h), which the first kc_world_create loads. Before that, and when it cannot be
 * loaded, nothing exists to forward to: kc_world_create fails with KC_EMODULE (the reason is
 * printed once, on standard error), the calls on a NULL world do what world.h says of one,
 * and the counters are 0 (no world, no ODE initialisation, no message). */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "model/status.h"
#include "sim/cli/companion.h"
#include "sim/cli/world_module.h"

static const kc_world_module *table;
static pthread_once_t once = PTHREAD_ONCE_INIT;

static void load(void)
{
    char path[4096], why[8192], err[16384];
    void *h = NULL;
    if (kc_companion_path(KC_WORLD_MODULE_FILE, path, sizeof path, why, sizeof why))
        snprintf(err, sizeof err, "%s (it is built with crawl)", why);
    else if (!(h = dlopen(path, RTLD_NOW | RTLD_LOCAL))) {
        const char *e = dlerror();
        snprintf(err, sizeof err, "%s cannot be loaded: %s", path, e ? e : "dlopen failed");
    } else {
        const kc_world_module *t = dlsym(h, KC_WORLD_MODULE_SYMBOL);
        if (t && t->abi == KC_WORLD_MODULE_ABI) {
            table = t;
            return;
        }
        snprintf(err, sizeof err, "%s is not this build's (%s)", path,
                 t ? "another table version" : "no " KC_WORLD_MODULE_SYMBOL);
        dlclose(h);
    }
    fprintf(stderr, "crawl: the ODE module, needed by the ode engine: %s\n", err);
}

kc_world *kc_world_create(const kc_world_def *d, int *status)
{
    pthread_once(&once, load);
    if (table)
        return table->create(d, status);
    if (status)
        *status = KC_EMODULE;
    return NULL;
}

/* w != NULL only if it was created, so only then is there a table */
void kc_world_destroy(kc_world *w)
{
    if (w)
        table->destroy(w);
}

void kc_world_set_tip(kc_world *w, int k, const double pos_robot[3], const double vel_robot[3])
{
    if (w)
        table->set_tip(w, k, pos_robot, vel_robot);
}

void kc_world_set_tip_surface(kc_world *w, int k, double mu, double k_normal_N_per_mm,
                              double c_normal_N_s_per_mm)
{
    if (w)
        table->set_tip_surface(w, k, mu, k_normal_N_per_mm, c_normal_N_s_per_mm);
}

void kc_world_set_tip_preload(kc_world *w, int k, double depth_mm)
{
    if (w)
        table->set_tip_preload(w, k, depth_mm);
}

void kc_world_set_tip_group(kc_world *w, int k, int group)
{
    if (w)
        table->set_tip_group(w, k, group);
}

void kc_world_set_mass(kc_world *w, double mass_g, const double inertia_g_mm2[3])
{
    if (w)
        table->set_mass(w, mass_g, inertia_g_mm2);
}

void kc_world_set_dt(kc_world *w, double dt)
{
    if (w)
        table->set_dt(w, dt);
}

void kc_world_set_external(kc_world *w, double force_x, double torque_x)
{
    if (w)
        table->set_external(w, force_x, torque_x);
}

void kc_world_set_load(kc_world *w, const double force[3], const double torque[3])
{
    if (w)
        table->set_load(w, force, torque);
}

int kc_world_step(kc_world *w)
{
    return w ? table->step(w) : KC_EDOM;
}

void kc_world_pose(const kc_world *w, double *x, double *theta)
{
    if (w) {
        table->pose(w, x, theta);
        return;
    }
    if (x)
        *x = 0.0;
    if (theta)
        *theta = 0.0;
}

void kc_world_body(const kc_world *w, kc_body_state *out)
{
    if (w)
        table->body(w, out);
    else
        memset(out, 0, sizeof *out);
}

void kc_world_tip_state(const kc_world *w, int k, kc_tip_state *out)
{
    if (w)
        table->tip_state(w, k, out);
    else
        memset(out, 0, sizeof *out);
}

void kc_world_get_stats(const kc_world *w, kc_world_stats *out)
{
    if (w)
        table->get_stats(w, out);
    else
        memset(out, 0, sizeof *out);
}

long kc_world_init_count(void)
{
    return table ? table->init_count() : 0;
}

long kc_world_message_count(void)
{
    return table ? table->message_count() : 0;
}
