/* The replay as glTF 2.0 (see replay.h). */
#include "sim/io/replay.h"

#include "model/status.h"

int kc_replay_write_gltf(FILE *out, int binary, const kc_replay_model *m, const kc_replay *rp,
                         char *err, size_t n)
{
    (void)out, (void)binary, (void)m, (void)rp;
    snprintf(err, n, "--animate: glTF not written yet");
    return KC_EDOM;
}
