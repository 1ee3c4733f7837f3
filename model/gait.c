#include "model/gait.h"

#include <math.h>
#include <gsl/gsl_math.h>

void kc_robot_shape(const kc_robot *r, const double *l, kc_shape *s)
{
    double lt = 0.0;
    for (int i = 0; i < r->n; i++)
        lt += l[i];
    s->x_tail = -(1.0 - r->tail_fraction) * lt;
    s->x_head = s->x_tail + lt;
    s->n_tips = 0;
    double base = s->x_tail, twist = 0.0;
    for (int i = 0; i < r->n; i++) {
        const kc_anchor_params *a = &r->anc[i];
        for (int k = 0; k < a->count && s->n_tips < KC_MAX_TIPS; k++) {
            kc_anchor_tip tip;
            kc_anchor_tip_at(&r->seg[i], a, k, l[i], &tip);
            int t = s->n_tips++;
            s->group[t] = i;
            s->x[t] = base + tip.z;
            s->angle[t] = twist + tip.angle;
            s->radius[t] = tip.radius;
        }
        base += l[i];
        twist += kc_alpha_at_length(&r->seg[i], l[i]);
    }
}

void kc_ideal_step(const kc_shape *prev, const kc_shape *next, double pipe_radius,
                   double *x_com, double *theta, int *holder)
{
    double grip[KC_CHAIN_MAX] = {0};
    int best = -1;
    for (int t = 0; t < next->n_tips; t++) {
        double d = next->radius[t] - pipe_radius;
        if (d > 0.0)
            grip[next->group[t]] += d;
    }
    for (int i = 0; i < KC_CHAIN_MAX; i++)
        if (grip[i] > 0.0 && (best < 0 || grip[i] > grip[best]))
            best = i;
    *holder = best;
    if (best < 0)
        return; /* no contact: the centre of mass and the rotation stay */
    for (int t = 0; t < next->n_tips; t++)
        if (next->group[t] == best) { /* the group moves rigidly: any of its tips */
            *x_com += prev->x[t] - next->x[t];
            *theta += remainder(prev->angle[t] - next->angle[t], 2.0 * M_PI);
            return;
        }
}
