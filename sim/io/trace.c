/* Step subscribers (see trace.h). */
#include "sim/io/trace.h"

#include <stdlib.h>
#include <string.h>

#include "model/cycle.h"
#include "model/status.h"

/* Column col of the rows of n segments: its name into buf, its kind as the return: 't' the
 * time, 'p' the phase, 'i' an integer (contact), 'g' a number. */
static int column(int n, int col, char *buf, size_t len)
{
    static const char *const head[] = {"t_s", "phase", "lt_mm"};
    static const char *const pose[] = {"tail_mm", "head_mm", "theta_rad"};
    static const char *const per[] = {"contact%d", "normal%d_N", "friction%d_N", "slip%d_mm_s",
                                      "slip_circ%d_mm_s"};
    if (col < 3) {
        snprintf(buf, len, "%s", head[col]);
        return "tpg"[col];
    }
    col -= 3;
    if (col < 2 * n) {
        snprintf(buf, len, col < n ? "l%d_mm" : "ra%d_mm", col % n);
        return 'g';
    }
    col -= 2 * n;
    if (col < 3) {
        snprintf(buf, len, "%s", pose[col]);
        return 'g';
    }
    col -= 3;
    snprintf(buf, len, per[col % 5], col / 5);
    return col % 5 ? 'g' : 'i';
}

int kc_trace_column(int n_segments, int col, char *buf, size_t len)
{
    return col >= 0 && col < KC_TRACE_COLUMNS(n_segments) ? column(n_segments, col, buf, len) : 0;
}

void kc_trace_values(const kc_step *s, double *row)
{
    int n = s->n_segments, k = 0;
    row[k++] = s->t;
    row[k++] = s->phase & 3;
    row[k++] = s->lt;
    for (int i = 0; i < n; i++)
        row[k++] = s->l[i];
    for (int i = 0; i < n; i++)
        row[k++] = s->anchor_radius[i];
    row[k++] = s->tail;
    row[k++] = s->head;
    row[k++] = s->theta;
    for (int i = 0; i < n; i++) {
        row[k++] = s->contact[i];
        row[k++] = s->normal[i];
        row[k++] = s->friction[i];
        row[k++] = s->slip[i];
        row[k++] = s->slip_circ[i];
    }
}

static int csv_begin(void *user, int n)
{
    FILE *f = user;
    char name[64];
    for (int c = 0; c < KC_TRACE_COLUMNS(n); c++) {
        column(n, c, name, sizeof name);
        fprintf(f, "%s%s", c ? "," : "", name);
    }
    fprintf(f, "\n");
    return KC_OK;
}

static int csv_step(void *user, const kc_step *s)
{
    FILE *f = user;
    int n = s->n_segments;
    double row[KC_TRACE_COLUMNS(KC_CHAIN_MAX)];
    char name[64];
    kc_trace_values(s, row);
    for (int c = 0; c < KC_TRACE_COLUMNS(n); c++) {
        int kind = column(n, c, name, sizeof name);
        if (kind == 't')
            fprintf(f, "%.6f", row[c]);
        else if (kind == 'p')
            fprintf(f, ",%s", kc_phases[(int)row[c]].name);
        else if (kind == 'i')
            fprintf(f, ",%d", (int)row[c]);
        else
            fprintf(f, ",%.9g", row[c]);
    }
    fprintf(f, "\n");
    return KC_OK;
}

kc_observer kc_trace_csv(FILE *f)
{
    return (kc_observer){.begin = csv_begin, .step = csv_step, .user = f};
}

/* ptr to cap elements (returns KC_ENOMEM from the caller, ptr kept, when out of memory) */
#define GROW(ptr, cap)                                                                             \
    do {                                                                                           \
        void *q_ = realloc((ptr), (size_t)(cap) * sizeof *(ptr));                                  \
        if (!q_)                                                                                   \
            return KC_ENOMEM;                                                                      \
        (ptr) = q_;                                                                                \
    } while (0)

static int collect_step(void *user, const kc_step *s)
{
    kc_trace *d = user;
    if (d->n == d->cap) {
        long cap = d->cap ? 2 * d->cap : 4096;
        GROW(d->t, cap);
        GROW(d->tail, cap);
        GROW(d->head, cap);
        GROW(d->phase, cap);
        GROW(d->sliding, cap);
        d->cap = cap;
    }
    d->t[d->n] = s->t;
    d->tail[d->n] = s->tail;
    d->head[d->n] = s->head;
    d->phase[d->n] = s->phase;
    d->sliding[d->n] = s->sliding;
    d->n++;
    return KC_OK;
}

kc_observer kc_trace_collect(kc_trace *tr)
{
    return (kc_observer){.step = collect_step, .user = tr};
}

void kc_trace_free(kc_trace *d)
{
    free(d->t);
    free(d->tail);
    free(d->head);
    free(d->phase);
    free(d->sliding);
    memset(d, 0, sizeof *d);
}

static int table_begin(void *user, int n)
{
    kc_trace_table *t = user;
    t->n_segments = n;
    t->n_cols = KC_TRACE_COLUMNS(n);
    return KC_OK;
}

static int table_step(void *user, const kc_step *s)
{
    kc_trace_table *t = user;
    if (t->n == t->cap) {
        long cap = t->cap ? 2 * t->cap : 1024;
        GROW(t->v, cap * t->n_cols);
        t->cap = cap;
    }
    kc_trace_values(s, t->v + t->n * t->n_cols);
    t->n++;
    return KC_OK;
}

kc_observer kc_trace_table_collect(kc_trace_table *t)
{
    return (kc_observer){.begin = table_begin, .step = table_step, .user = t};
}

void kc_trace_table_free(kc_trace_table *t)
{
    free(t->v);
    memset(t, 0, sizeof *t);
}
