/* Whole paths (see chain.h and chain_impl.h): the exact trace (the tracker advanced from
 * one sampling target to the next), the appendix's plain stepping (a descent at each step,
 * a jump where the minimum moves to another basin), and the path's samples and jumps. */
#include "model/chain.h"

#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model/chain_impl.h"
#include "model/grow.h"
#include "model/gsl_quiet.h"

/* Tolerances of the paths (lengths in mm). */
/* A jump that repeats the last one (its l_t and both ends within 1e-9 (1 + l_t)) is a
 * degenerate point the tracer cannot pass: KC_ENOCONV rather than the same jump again. */
#define REPEAT_JUMP_REL 1e-9
/* Plain stepping reports a jump where a step moves some segment by more than 5 % of the
 * smallest distance between a segment's stable states (continuous motion within a basin
 * moves by about the step, well below it at the usual steps). */
#define STEP_JUMP_FRACTION 0.05
/* The step count of plain stepping: a span that is a whole number of steps to 1e-9 of one
 * step does not get one more sliver step. */
#define STEP_COUNT_SLACK 1e-9
/* An exact path's lengths add up to its l_t within 1e-9 (1 + l_t) (KC_EINVARIANT otherwise;
 * the tracker keeps them to rounding). */
#define SUM_TOL_REL 1e-9
#define PATH_CAP0 256 /* samples of a path's first allocation (doubled when full) */

int kci_path_push(kc_path *p, const kc_chain *c, const kc_sample *s)
{
    kc_sample *n = kc_grow(p->samples, &p->cap, p->n_samples + 1, sizeof *n, PATH_CAP0);
    if (!n)
        return KC_ENOMEM;
    p->samples = n;
    kc_sample q = *s;
    double r;
    kc_state_check(c, &q, &r);
    p->max_force_residual = fmax(p->max_force_residual, r);
    if (q.n_negative > p->max_negative)
        p->max_negative = q.n_negative;
    p->samples[p->n_samples++] = q;
    return KC_OK;
}


int kci_record_jump(kc_path *p, int kind, const kc_sample *before, const kc_sample *after)
{
    if (p->n_jumps >= KC_MAX_JUMPS)
        return KC_EJUMPS;
    if (p->n_jumps > 0) { /* the same jump again: a degenerate point the tracer cannot pass */
        const kc_jump *q = &p->jumps[p->n_jumps - 1];
        double d = fabs(q->lt - before->lt);
        for (int i = 0; i < KC_CHAIN_MAX; i++)
            d = fmax(d, fabs(q->before.l[i] - before->l[i]) + fabs(q->after.l[i] - after->l[i]));
        if (d <= REPEAT_JUMP_REL * (1.0 + before->lt))
            return KC_ENOCONV;
    }
    kc_jump *j = &p->jumps[p->n_jumps++];
    j->direction = p->direction;
    j->kind = kind;
    j->lt = before->lt;
    j->before = *before;
    j->before.jump_start = 1;
    j->after = *after;
    return KC_OK;
}

static int trace_exact(const kc_chain *c, int d, const kc_path_opts *o, kc_path *p)
{
    trk t;
    int st = kci_trk_start(&t, c, d);
    if (st)
        return st;
    kc_sample s;
    kci_trk_sample(&t, &s);
    st = kci_path_push(p, c, &s);
    double lt_end = p->lt_end;
    /* sampling targets: the step grid and the extra points, in path order */
    int n_grid = o->step > 0.0 ? (int)floor(fabs(lt_end - p->lt_start) / o->step) : 0;
    int gi = 1, ei = 0;
    double *extra = NULL;
    if (o->n_extra > 0) {
        extra = malloc((size_t)o->n_extra * sizeof *extra);
        if (!extra)
            return KC_ENOMEM;
        memcpy(extra, o->extra, (size_t)o->n_extra * sizeof *extra);
        for (int a = 1; a < o->n_extra; a++) /* insertion sort in path order */
            for (int b = a; b > 0 && d * (extra[b] - extra[b - 1]) < 0.0; b--) {
                double tmp = extra[b];
                extra[b] = extra[b - 1];
                extra[b - 1] = tmp;
            }
    }
    while (!st) {
        double next = lt_end;
        int is_grid = 0;
        if (gi <= n_grid) {
            next = p->lt_start + d * gi * o->step;
            is_grid = 1;
        }
        while (ei < o->n_extra && d * (extra[ei] - t.lt) <= 0.0)
            ei++;
        if (ei < o->n_extra && d * (extra[ei] - next) < 0.0 && d * (extra[ei] - lt_end) <= 0.0) {
            next = extra[ei++];
            is_grid = 0;
        }
        if (d * (next - lt_end) > 0.0)
            next = lt_end;
        st = kci_advance_to(&t, p, d, next);
        if (st)
            break;
        kci_trk_sample(&t, &s);
        st = kci_path_push(p, c, &s);
        if (is_grid)
            gi++;
        if (d * (next - lt_end) >= 0.0)
            break;
    }
    free(extra);
    return st;
}

/* ---------------------------------------------------------------- plain stepping */

/* Add dl (mm) to the lengths x, shared equally by the segments that can move that way. */
static void spread(const kc_chain *c, double *x, double dl)
{
    for (int pass = 0; pass < c->n && dl != 0.0; pass++) {
        int movable = 0;
        for (int i = 0; i < c->n; i++)
            movable += dl > 0.0 ? x[i] < c->seg[i].hi : x[i] > c->seg[i].lo;
        if (!movable)
            return;
        double share = dl / movable;
        dl = 0.0;
        for (int i = 0; i < c->n; i++) {
            if (share > 0.0 ? x[i] >= c->seg[i].hi : x[i] <= c->seg[i].lo)
                continue;
            double y = fmin(fmax(x[i] + share, c->seg[i].lo), c->seg[i].hi);
            dl += x[i] + share - y;
            x[i] = y;
        }
    }
}

static int trace_stepping(const kc_chain *c, int d, const kc_path_opts *o, kc_path *p)
{
    trk t;
    int st = kci_trk_start(&t, c, d);
    if (st)
        return st;
    int n = c->n;
    double x[KC_CHAIN_MAX] = {0};
    for (int i = 0; i < n; i++)
        x[i] = t.l[i];
    kc_sample prev;
    memset(&prev, 0, sizeof prev);
    prev.lt = t.lt;
    for (int i = 0; i < n; i++)
        prev.l[i] = x[i];
    kci_trk_from_lengths(&t, x, prev.lt);
    kci_trk_sample(&t, &prev);
    st = kci_path_push(p, c, &prev);
    double jump_tol = INFINITY;
    for (int i = 0; i < n; i++)
        jump_tol = fmin(jump_tol, STEP_JUMP_FRACTION * (c->seg[i].l1 - c->seg[i].p.L0));
    int m = (int)ceil(fabs(p->lt_end - p->lt_start) / o->step - STEP_COUNT_SLACK);
    for (int j = 1; j <= m && !st; j++) {
        double lt = j == m ? p->lt_end : p->lt_start + d * j * o->step;
        /* warm start: spread the increment over the segments that can still move */
        spread(c, x, lt - prev.lt);
        st = kci_descend(c, x);
        if (st)
            break;
        kc_sample cur;
        kci_trk_from_lengths(&t, x, lt);
        kci_trk_sample(&t, &cur);
        double move = 0.0;
        for (int i = 0; i < n; i++)
            move = fmax(move, fabs(cur.l[i] - prev.l[i]));
        if (move > jump_tol) {
            st = kci_record_jump(p, KC_JUMP_STEP, &prev, &cur);
            p->jumps[p->n_jumps - 1].lt = cur.lt;
        }
        if (!st)
            st = kci_path_push(p, c, &cur);
        prev = cur;
    }
    return st;
}

int kc_path_trace(const kc_chain *c, int direction, const kc_path_opts *o, kc_path *p)
{
    memset(p, 0, sizeof *p);
    p->direction = direction;
    p->lt_start = direction > 0 ? c->lt_contracted : c->lt_extended;
    p->lt_end = direction > 0 ? c->lt_extended : c->lt_contracted;
    /* stepping needs a step; the step grid must be countable (an int) */
    if ((!o->exact && !(o->step > 0.0)) ||
        (o->step > 0.0 && !(fabs(p->lt_end - p->lt_start) / o->step < (double)(INT_MAX - 1))))
        return p->status = KC_EDOM;
    kc_gsl_quiet_begin(); /* one lock for all the GSL calls inside */
    int st = o->exact ? trace_exact(c, direction, o, p) : trace_stepping(c, direction, o, p);
    kc_gsl_quiet_end();
    /* the invariants hold to solver precision on the exact paths; stepping reports its
     * residual (its minimiser stops at the tolerance of a plain descent) */
    if (!st && o->exact && (p->max_negative > 1 || p->max_force_residual > tol_force(c)))
        st = KC_EINVARIANT;
    for (int k = 0; !st && o->exact && k < p->n_samples; k++) { /* the lengths add up to l_t */
        double sum = 0.0;
        for (int i = 0; i < c->n; i++)
            sum += p->samples[k].l[i];
        if (!(fabs(sum - p->samples[k].lt) <= SUM_TOL_REL * (1.0 + fabs(p->samples[k].lt))))
            st = KC_EINVARIANT;
    }
    p->status = st;
    return st;
}

void kc_path_free(kc_path *p)
{
    free(p->samples);
    p->samples = NULL;
    p->n_samples = 0;
    p->cap = 0;
}
