/* Subscribers of the engine's time steps (kc_observer of sim/engine/engine.h): the trace CSV
 * of `crawl run --trace`, and the head and tail positions kept in memory for the run plot and
 * `crawl compare`. Units: s, mm, rad, N, mm/s. */
#ifndef KC_TRACE_H
#define KC_TRACE_H

#include <stddef.h>
#include <stdio.h>

#include "sim/engine/engine.h"

/* The trace CSV: header t_s, phase (I..IV), lt_mm, l{i}_mm, ra{i}_mm (largest anchor tip
 * radius), tail_mm, head_mm, theta_rad, then per segment contact{i}, normal{i}_N,
 * friction{i}_N, slip{i}_mm_s, slip_circ{i}_mm_s; one row per time step. The observer
 * writes to f (user). */
kc_observer kc_trace_csv(FILE *f);

/* The trace's columns for n segments: as in the CSV, the phase 0..3 (I..IV) and contact 0/1
 * as numbers. kc_trace_column: column col's name into buf, nonzero when col exists;
 * kc_trace_values: one step's row (KC_TRACE_COLUMNS(s->n_segments) values). */
#define KC_TRACE_COLUMNS(n) (6 + 7 * (n))
int kc_trace_column(int n_segments, int col, char *buf, size_t len);
void kc_trace_values(const kc_step *s, double *row);

/* Every step's row in memory, row-major: v[i * n_cols + c] (start from a zeroed table;
 * KC_ENOMEM stops the run when memory runs out). */
typedef struct {
    long n, cap;
    int n_segments, n_cols;
    double *v;
} kc_trace_table;
kc_observer kc_trace_table_collect(kc_trace_table *t);
void kc_trace_table_free(kc_trace_table *t);

/* Time, head and tail per step, in memory. */
typedef struct {
    long n, cap;
    double *t, *tail, *head; /* s, mm, mm */
    int *phase;              /* 0..3: I..IV */
    unsigned *sliding;       /* bit g: contact group g slides (kc_step.sliding) */
} kc_trace;
/* The observer that appends every step to tr (start from a zeroed kc_trace; KC_ENOMEM stops
 * the run when memory runs out). */
kc_observer kc_trace_collect(kc_trace *tr);
void kc_trace_free(kc_trace *tr);

#endif
