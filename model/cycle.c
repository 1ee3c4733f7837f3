#include "model/cycle.h"

#include <math.h>
#include <string.h>

/* A path's sample is the state at a given l_t and lengths when they agree within
 * 1e-7 (1 + l_t) mm: well above the tracer's rounding (its lengths add up to l_t within
 * 1e-9 (1 + l_t)). */
#define STATE_TOL_REL 1e-7

const char *const kc_point_names[KC_N_POINTS] = {"a", "b", "c", "d", "d*", "e", "f", "g"};

const kc_phase_info kc_phases[KC_N_PHASES] = {
#define KC_PHASE_INFO(id, name, from, to, kind) {name, from, to, kind},
    KC_PHASE_TABLE(KC_PHASE_INFO)
#undef KC_PHASE_INFO
};

kc_phase kc_phase_of(int direction, int jumping)
{
    if (direction > 0)
        return jumping ? KC_PHASE_II_STRETCH_JUMP : KC_PHASE_I_STRETCH;
    return jumping ? KC_PHASE_IV_COMPRESS_JUMP : KC_PHASE_III_COMPRESS;
}

int kc_phase_is_jump(int phase)
{
    return phase == KC_PHASE_II_STRETCH_JUMP || phase == KC_PHASE_IV_COMPRESS_JUMP;
}

const char *kc_cycle_class_name(int cls)
{
    static const char *const names[] = {
#define KC_CYCLE_NAME(name, text, doc) text,
        KC_CYCLE_CLASS_TABLE(KC_CYCLE_NAME)
#undef KC_CYCLE_NAME
    };
    return cls >= 0 && cls < KC_CYCLE_N_CLASSES ? names[cls] : "unknown";
}

const char *kc_cycle_class_doc(int cls)
{
    static const char *const docs[] = {
#define KC_CYCLE_DOC(name, text, doc) doc,
        KC_CYCLE_CLASS_TABLE(KC_CYCLE_DOC)
#undef KC_CYCLE_DOC
    };
    return cls >= 0 && cls < KC_CYCLE_N_CLASSES ? docs[cls] : "unknown";
}

static int same_segment(const kc_segment *a, const kc_segment *b)
{
    return a->p.N == b->p.N && a->p.P == b->p.P && a->p.lambda == b->p.lambda &&
           a->p.L0 == b->p.L0 && a->lo == b->lo && a->hi == b->hi && a->p.K == b->p.K;
}

/* The same load (none, or the same function, context and breaks). */
static int same_load(const kc_seg_load *a, const kc_seg_load *b)
{
    if (a->eval != b->eval || a->ctx != b->ctx || a->n_breaks != b->n_breaks)
        return 0;
    for (int k = 0; a->eval && k < a->n_breaks; k++)
        if (a->breaks[k] != b->breaks[k])
            return 0;
    return 1;
}

static void set_point(kc_cycle_point *p, const kc_sample *s)
{
    p->present = 1;
    p->lt = s->lt;
    p->l[0] = s->l[0];
    p->l[1] = s->l[1];
}

/* The sample of path at total length lt whose lengths are (l0, l1), if there is one; with
 * any_lengths, the first sample at lt. */
static const kc_sample *find_state(const kc_path *p, double lt, double l0, double l1,
                                   int any_lengths)
{
    for (int k = 0; k < p->n_samples; k++) {
        const kc_sample *s = &p->samples[k];
        double tol = STATE_TOL_REL * (1.0 + fabs(lt));
        if (fabs(s->lt - lt) <= tol &&
            (any_lengths || (fabs(s->l[0] - l0) <= tol && fabs(s->l[1] - l1) <= tol)))
            return s;
    }
    return NULL;
}

static int between(double x, double a, double b)
{
    return x >= fmin(a, b) && x <= fmax(a, b);
}

int kc_jump_discernible(const kc_jump *j, int n, double min_jump)
{
    double d = 0.0;
    for (int i = 0; i < n; i++)
        d = fmax(d, fabs(j->after.l[i] - j->before.l[i]));
    return d >= min_jump;
}

/* The only discernible jump of p, NULL if there is none; *count gets their number. */
static const kc_jump *main_jump(const kc_path *p, int n, double min_jump, int *count)
{
    const kc_jump *found = NULL;
    *count = 0;
    for (int j = 0; j < p->n_jumps; j++)
        if (kc_jump_discernible(&p->jumps[j], n, min_jump)) {
            found = &p->jumps[j];
            (*count)++;
        }
    return found;
}

int kc_cycle_trace(const kc_chain *c, double step, double min_jump, kc_path *stretch,
                   kc_path *compress, kc_cycle *cy)
{
    memset(cy, 0, sizeof *cy);
    memset(stretch, 0, sizeof *stretch);
    memset(compress, 0, sizeof *compress);
    if (c->n != 2)
        return KC_EDOM;
    int I = c->seg[0].p.lambda >= c->seg[1].p.lambda ? 0 : 1, II = 1 - I;
    cy->seg_I = I;
    cy->seg_II = II;
    const kc_segment *sI = &c->seg[I], *sII = &c->seg[II];
    /* the zero-force states b (I contracted, II extended) and d* (the reverse) */
    double rest0[2], rest1[2];
    for (int i = 0; i < 2; i++) {
        rest0[i] = fmax(c->seg[i].p.L0, c->seg[i].lo);
        rest1[i] = fmin(c->seg[i].l1, c->seg[i].hi);
    }
    double lb[2], ld[2];
    lb[I] = rest0[I];
    lb[II] = rest1[II];
    ld[I] = rest1[I];
    ld[II] = rest0[II];
    double lt_b = lb[0] + lb[1], lt_d = ld[0] + ld[1];
    kc_path_opts os = {1, step, 1, &lt_b}, oc = {1, step, 1, &lt_d};
    int st = kc_path_trace(c, KC_STRETCH, &os, stretch);
    int st2 = kc_path_trace(c, KC_COMPRESS, &oc, compress);
    if (!st)
        st = st2;

    int ns = 0, nc = 0;
    const kc_jump *js = st ? NULL : main_jump(stretch, 2, min_jump, &ns);
    const kc_jump *jc = st ? NULL : main_jump(compress, 2, min_jump, &nc);
    if (same_segment(sI, sII) && same_load(&c->load[I], &c->load[II]))
        cy->cls = KC_CYCLE_DEGENERATE;
    else if (st == KC_OK && (ns == 0 || nc == 0))
        cy->cls = KC_CYCLE_NO_JUMP;
    else if (st == KC_OK && (ns > 1 || nc > 1))
        cy->cls = KC_CYCLE_MULTIPLE_JUMPS;
    else
        cy->cls = KC_CYCLE_IRREGULAR;
    if (st)
        return st;

    set_point(&cy->pt[KC_PT_A], &stretch->samples[0]);
    set_point(&cy->pt[KC_PT_E], &compress->samples[0]);
    if (ns != 1 || nc != 1 || cy->cls == KC_CYCLE_DEGENERATE)
        return KC_OK;
    set_point(&cy->pt[KC_PT_C], &js->before);
    set_point(&cy->pt[KC_PT_D], &js->after);
    set_point(&cy->pt[KC_PT_F], &jc->before);
    set_point(&cy->pt[KC_PT_G], &jc->after);
    /* loaded: the loads' forces shift the states at lt_b and lt_d off the rest lengths */
    const kc_sample *b = find_state(stretch, lt_b, lb[0], lb[1], c->n_loaded > 0);
    const kc_sample *ds = find_state(compress, lt_d, ld[0], ld[1], c->n_loaded > 0);
    if (b && between(lt_b, jc->lt, js->lt))
        set_point(&cy->pt[KC_PT_B], b);
    if (ds && between(lt_d, jc->lt, js->lt))
        set_point(&cy->pt[KC_PT_DSTAR], ds);
    int order = js->after.l[I] > js->before.l[I] && js->after.l[II] < js->before.l[II] &&
                jc->after.l[I] < jc->before.l[I] && jc->after.l[II] > jc->before.l[II] &&
                jc->lt < js->lt;
    cy->cls = order ? KC_CYCLE_VALID : KC_CYCLE_IRREGULAR;
    cy->lt_max = js->lt;
    cy->lt_min = jc->lt;
    cy->stroke = js->lt - jc->lt;
    cy->cutoff[0] = js->before.l[I];
    cy->cutoff[1] = js->after.l[II];
    return KC_OK;
}
