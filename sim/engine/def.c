/* The definition: defaults, choice names and the checks every run starts with (see def.h).
 * Every check names the key at fault; the io layer locates it in the scene file. */
#include "sim/engine/def.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model/gait.h"
#include "model/status.h"
#include "sim/engine/schema.h"
#include "sim/engine/world.h"

#define KEY_MAX 128
#define TEXT_MAX 320

static const char not_bistable_allowed[] =
    "(0.5, 1] for analysis = \"path\"; use analysis = \"segment\" for monostable quantities";

/* ---- the definition's defaults ---- */

void kc_def_default(kc_def *d)
{
    memset(d, 0, sizeof *d);
    size_t n;
    const kc_schema_entry *schema = kc_schema_table(&n);
    for (size_t i = 0; i < n; i++) {
        const kc_schema_entry *list = kc_schema_list_of(&schema[i]);
        int count = list ? (int)list->max : 1;
        for (int j = 0; j < count; j++) {
            void *base = list ? (char *)d + list->list_offset + (size_t)j * list->size : (void *)d;
            kc_schema_store_default(&schema[i], base); /* the table's texts parse (tests) */
        }
    }
}

const char *kc_def_choice_name(const char *pattern, int v)
{
    const kc_schema_entry *e = kc_schema_find(pattern);
    if (!e || !e->choices || v < 0)
        return "?";
    for (int k = 0; e->choices[k]; k++)
        if (k == v)
            return e->choices[k];
    return "?";
}

/* The struct a row's field lives in: the definition, or entry i of the row's list. */
static const void *base_of(const kc_def *d, const kc_schema_entry *e, int i)
{
    const kc_schema_entry *list = kc_schema_list_of(e);
    return list ? (const char *)d + list->list_offset + (size_t)i * list->size : (const void *)d;
}

static void row_key(const kc_schema_entry *e, int i, char *key, size_t n)
{
    const char *star = strstr(e->key, ".*.");
    if (star)
        snprintf(key, n, "%.*s.%d.%s", (int)(star - e->key), e->key, i, star + 3);
    else
        snprintf(key, n, "%s", e->key);
}

static int count_of(const kc_def *d, const kc_schema_entry *list)
{
    return (int)kc_schema_get_num(list, d);
}

/* Every field against its schema row: types are given by the struct, values must be finite
 * and in range (NAN only where the default is derived), choices among the enum's values. */
static int check_rows(const kc_def *d, kc_error *err)
{
    size_t n;
    const kc_schema_entry *t = kc_schema_table(&n);
    char key[KEY_MAX], range[TEXT_MAX];
    for (size_t r = 0; r < n; r++) {
        const kc_schema_entry *e = &t[r], *list = kc_schema_list_of(e);
        int m = list ? count_of(d, list) : 1;
        if (list && !(m >= (int)list->min && m <= (int)list->max))
            continue; /* the list's own row reports it */
        for (int i = 0; i < m; i++) {
            double v = kc_schema_get_num(e, base_of(d, e, i));
            const char *what = NULL; /* the problem, if any (the texts only then) */
            if (e->type == KC_TYPE_STRING) {
                int k = 0;
                while (e->choices && e->choices[k])
                    k++;
                if (!(v >= 0 && v < k))
                    what = "%.15g is not a choice";
            } else if (e->type == KC_TYPE_LIST) {
                if (!kc_schema_in_range(e, v))
                    what = "%.15g entries";
            } else if (isnan(v) && e->def_kind == KC_DEF_DERIVED) {
                continue;
            } else if (!isfinite(v)) {
                what = "%.15g is not a finite number";
            } else if (e->range_kind == KC_RANGE_INTERVAL && !kc_schema_in_range(e, v)) {
                what = "%.15g is out of range";
            }
            if (what) {
                row_key(e, i, key, sizeof key);
                kc_schema_range_text(e, range, sizeof range);
                return kc_error_set(err, KC_ESCENE, key, range, what, v);
            }
        }
    }
    return KC_OK;
}

/* A segment the model refuses (kc_segment_init's status st and the field at fault, bad). */
static int segment_error(const kc_def *d, int i, int st, const char *bad, kc_error *err)
{
    const kc_segment_params *p = &d->segments[i].p;
    char key[KEY_MAX], pat[KEY_MAX], range[TEXT_MAX];
    double r[2];
    if (!bad && st == KC_ENOTBISTABLE)
        bad = "lambda";
    if (!bad) {
        snprintf(key, sizeof key, "segments.%d", i);
        return kc_error_set(err, KC_ESCENE, key, NULL, "%s", kc_strerror(st));
    }
    snprintf(key, sizeof key, "segments.%d.%s", i, bad);
    snprintf(pat, sizeof pat, "segments.*.%s", bad);
    const kc_schema_entry *e = kc_schema_find(pat);
    double v = e ? kc_schema_get_num(e, p) : NAN;
    if (st == KC_ENOTBISTABLE)
        return kc_error_set(err, KC_ESCENE, key, not_bistable_allowed,
                            "%.15g gives a monostable segment (lambda <= 0.5)", v);
    if (e && e->range_kind == KC_RANGE_DERIVED) {
        e->derive(p, r);
        snprintf(range, sizeof range, "[%.6g, %.6g]", r[0], r[1]);
    } else if (e && !strcmp(bad, "P") && kc_schema_in_range(e, v)) {
        /* inside the schema's interval, too small against L0 (model/kresling.h) */
        snprintf(range, sizeof range,
                 "[%.6g, %g] for N = %d and L0 = %.6g mm: the end-polygon radius must be at "
                 "least %g L0, or the two states are not resolved in double precision",
                 kc_segment_P_min(p->N, p->L0), e->max, p->N, p->L0, KC_R_MIN_PER_L0);
    } else if (e) {
        kc_schema_range_text(e, range, sizeof range);
    } else {
        snprintf(range, sizeof range, "see the model");
    }
    return kc_error_set(err, KC_ESCENE, key, range, "%.15g is out of range", v);
}

/* The segments of d checked into seg: their geometry (kc_segment_check; the checks need
 * no inflections, whose search is nearly all of kc_segment_init's 0.3 M instructions). */
static int init_segments(const kc_def *d, kc_segment seg[KC_MAX_SEGMENTS], kc_error *err)
{
    for (int i = 0; i < d->n_segments; i++) {
        const char *bad = NULL;
        int st = kc_segment_check(&seg[i], &d->segments[i].p, d->analysis == KC_ANALYSIS_PATH, &bad);
        if (st != KC_OK)
            return segment_error(d, i, st, bad, err);
    }
    return KC_OK;
}

int kc_def_check_segments(const kc_def *d, kc_error *err)
{
    kc_segment seg[KC_MAX_SEGMENTS];
    return init_segments(d, seg, err);
}

int kc_def_masses(const kc_def *d, const kc_segment *seg, double plate[KC_MAX_SEGMENTS + 1],
                  double segm[KC_MAX_SEGMENTS], double *total, kc_error *err)
{
    int n = d->n_segments, np = n + 1;
    double sum_seg = 0.0, sum = 0.0;
    for (int i = 0; i < n; i++) {
        segm[i] = isnan(d->segments[i].mass) ? kc_segment_paper_mass(&seg[i], KC_PAPER_GSM)
                                             : d->segments[i].mass;
        sum_seg += segm[i];
    }
    char allowed[TEXT_MAX];
    if (d->n_plates != 0 && d->n_plates != np) {
        snprintf(allowed, sizeof allowed, "none, or %d: one per plate, tail to head", np);
        return kc_error_set(err, KC_ESCENE, "robot.plates", allowed,
                            "%d entries for %d segments", d->n_plates, n);
    }
    if (d->n_plates == 0) { /* what the segments leave, shared equally */
        double m = isnan(d->robot_mass) ? KC_ROBOT_MASS_DEFAULT : d->robot_mass;
        if (!(m - sum_seg >= 0.0)) {
            snprintf(allowed, sizeof allowed, ">= %.6g g, the segments' own mass", sum_seg);
            return kc_error_set(err, KC_ESCENE, "robot.mass", allowed,
                                "%.6g g is less than the segments weigh", m);
        }
        for (int k = 0; k < np; k++)
            plate[k] = (m - sum_seg) / np;
        sum = m;
    } else {
        for (int k = 0; k < np; k++)
            sum += plate[k] = d->plates[k].mass;
        sum += sum_seg;
        if (!isnan(d->robot_mass) && !(fabs(d->robot_mass - sum) <= 1e-9 * sum)) {
            snprintf(allowed, sizeof allowed, "%.10g g, the plates' %.10g g and the segments' "
                     "%.10g g, or left out", sum, sum - sum_seg, sum_seg);
            return kc_error_set(err, KC_ESCENE, "robot.mass", allowed,
                                "%.10g g is not the sum of the parts", d->robot_mass);
        }
    }
    if (!(sum >= KC_WORLD_MASS_MIN)) {
        snprintf(allowed, sizeof allowed, ">= %g g", KC_WORLD_MASS_MIN);
        return kc_error_set(err, KC_ESCENE, d->n_plates ? "robot.plates" : "robot.mass", allowed,
                            "the robot weighs %.6g g", sum);
    }
    *total = sum;
    return KC_OK;
}

/* The crawl's checks with d's segments already initialised (init_segments). */
static int check_crawl(const kc_def *d, const kc_segment *seg, kc_error *err)
{
    double plate[KC_MAX_SEGMENTS + 1], segm[KC_MAX_SEGMENTS], total;
    int st = kc_def_masses(d, seg, plate, segm, &total, err);
    if (st)
        return st;
    char key[KEY_MAX], allowed[TEXT_MAX];
    for (int i = 0; i < d->n_anchors; i++) {
        const kc_def_anchor *a = &d->anchors[i];
        snprintf(key, sizeof key, "anchors.%d.segment", i);
        if (a->segment >= d->n_segments) {
            snprintf(allowed, sizeof allowed, "0..%d, a segment of the scene", d->n_segments - 1);
            return kc_error_set(err, KC_ESCENE, key, allowed, "%d is not a segment", a->segment);
        }
        for (int j = 0; j < i; j++)
            if (d->anchors[j].segment == a->segment)
                return kc_error_set(err, KC_ESCENE, key, "one group per segment",
                                    "segment %d already has anchors.%d", a->segment, j);
    }
    if (d->drive_dt > d->drive_snap_time / KC_SNAP_MIN_STEPS * (1.0 + 1e-12)) {
        snprintf(allowed, sizeof allowed, "<= drive.snap_time / %d = %.6g s: a jump takes at least "
                 "%d steps", KC_SNAP_MIN_STEPS, d->drive_snap_time / KC_SNAP_MIN_STEPS,
                 KC_SNAP_MIN_STEPS);
        return kc_error_set(err, KC_ESCENE, "drive.dt", allowed, "%.15g is too long for the jumps",
                            d->drive_dt);
    }
    if (!isnan(d->drive_lt_min) && !isnan(d->drive_lt_max) && !(d->drive_lt_min < d->drive_lt_max)) {
        snprintf(allowed, sizeof allowed, "< drive.lt_max = %.6g mm", d->drive_lt_max);
        return kc_error_set(err, KC_ESCENE, "drive.lt_min", allowed, "%.15g is not below drive.lt_max",
                            d->drive_lt_min);
    }
    return KC_OK;
}

int kc_def_check_crawl(const kc_def *d, kc_error *err)
{
    kc_segment seg[KC_MAX_SEGMENTS];
    int st = init_segments(d, seg, err);
    return st ? st : check_crawl(d, seg, err);
}

int kc_def_check(const kc_def *d, kc_error *err)
{
    kc_segment seg[KC_MAX_SEGMENTS];
    int st = check_rows(d, err);
    if (!st)
        st = init_segments(d, seg, err);
    if (!st)
        st = check_crawl(d, seg, err);
    return st;
}
