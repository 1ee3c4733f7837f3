/* The still of the 3D view (see replay.h). */
#include "sim/io/replay.h"

#include "model/status.h"

int kc_replay_plot(kc_out *out, const kc_replay_model *m, const kc_replay *rp, long frame,
                   char *err, size_t n)
{
    (void)out, (void)m, (void)rp, (void)frame;
    snprintf(err, n, "--frame: not drawn yet");
    return KC_EDOM;
}
