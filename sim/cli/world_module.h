/* The world module: the ODE world (sim/engine/world.c, with ODE, libstdc++ and libccd) built
 * as kcrawl_ode.so, which `crawl` loads (dlopen) when it creates its first world, so that a
 * command that runs no ODE engine (crawl path, crawl run with the analytic engine, --help)
 * never loads them: ODE's and libstdc++'s static initialisers and the loading of libccd were
 * about 1 ms of every start (README "Start-up time"). In `crawl`, sim/cli/world_load.c
 * implements the world API (sim/engine/world.h) by forwarding to the module's table; the
 * libraries (kc_sim, libkcrawl.so) and the tests link world.c itself. The module exports one
 * symbol, KC_WORLD_MODULE_SYMBOL, the table below, and needs nothing from the executable. */
#ifndef KC_WORLD_MODULE_H
#define KC_WORLD_MODULE_H

#include "sim/engine/world.h"

#define KC_WORLD_MODULE_SYMBOL "kc_world_module_table"
/* Raised whenever the table or the world API changes: a module of another build is refused. */
#define KC_WORLD_MODULE_ABI 1

typedef struct {
    int abi; /* KC_WORLD_MODULE_ABI */
    kc_world *(*create)(const kc_world_def *d, int *status);
    void (*destroy)(kc_world *w);
    void (*set_tip)(kc_world *w, int k, const double pos_robot[3], const double vel_robot[3]);
    void (*set_tip_surface)(kc_world *w, int k, double mu, double k_normal, double c_normal);
    void (*set_tip_preload)(kc_world *w, int k, double depth_mm);
    void (*set_tip_group)(kc_world *w, int k, int group);
    void (*set_mass)(kc_world *w, double mass_g, const double inertia_g_mm2[3]);
    void (*set_dt)(kc_world *w, double dt);
    void (*set_external)(kc_world *w, double force_x, double torque_x);
    void (*set_load)(kc_world *w, const double force[3], const double torque[3]);
    int (*step)(kc_world *w);
    void (*pose)(const kc_world *w, double *x, double *theta);
    void (*body)(const kc_world *w, kc_body_state *out);
    void (*tip_state)(const kc_world *w, int k, kc_tip_state *out);
    void (*get_stats)(const kc_world *w, kc_world_stats *out);
    long (*init_count)(void);
    long (*message_count)(void);
} kc_world_module;

#endif
