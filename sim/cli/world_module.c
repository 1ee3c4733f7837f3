/* The world module's one exported symbol (world_module.h); built into kcrawl_ode.so only. */
#include "sim/cli/world_module.h"

__attribute__((visibility("default"))) extern const kc_world_module kc_world_module_table;
const kc_world_module kc_world_module_table = {
    KC_WORLD_MODULE_ABI,     kc_world_create,         kc_world_destroy,
    kc_world_set_tip,        kc_world_set_tip_surface, kc_world_set_tip_preload,
    kc_world_set_tip_group,  kc_world_set_mass,       kc_world_set_dt,
    kc_world_set_external,   kc_world_set_load,       kc_world_step,
    kc_world_pose,           kc_world_body,           kc_world_tip_state,
    kc_world_get_stats,      kc_world_init_count,     kc_world_message_count};
