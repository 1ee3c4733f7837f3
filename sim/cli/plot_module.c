/* The plot module's one exported symbol (plot_module.h); built into kcrawl_plot.so only. */
#include "sim/cli/plot_module.h"

__attribute__((visibility("default"))) extern const kc_plot_module kc_plot_module_table;
const kc_plot_module kc_plot_module_table = {KC_PLOT_MODULE_ABI, kc_plot_check, kc_plot_path,
                                             kc_plot_run, kc_plot_compare, kc_plot_sweep,
                                             kc_replay_still};
