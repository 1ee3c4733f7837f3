/* The still of the 3D view (`crawl run --frame T --plot FILE`, see replay.h): the frame's
 * triangles (facets, plates, foam blocks, the pipe's far half) and lines (creases, polygon
 * edges, sheets) projected with the HTML page's default camera and drawn by PLplot back to
 * front (painter's algorithm: sorted by their mean depth; the lines a little in front of the
 * faces they border), each face shaded by its normal's angle to the light; the sheets as
 * strips as wide as the foam. */
#include "sim/io/replay.h"

#include <gsl/gsl_math.h> /* M_PI */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model/cycle.h"
#include "model/grow.h"
#include "model/status.h"
#include "sim/io/plot_draw.h"

#define YAW 0.5    /* rad, the camera's turn about the vertical from +z (the page's default) */
#define PITCH 0.35 /* rad, its elevation */

typedef struct {
    double depth;
    int n; /* 2: a line, 3: a triangle */
    double x[3], y[3];
    unsigned char rgb[3];
} item;

typedef struct {
    double c[3], r[3], u[3], f[3]; /* camera position, right, up, forward */
    item *it;
    int n;
    long cap;
} canvas;

static double dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static int push(canvas *cv, const double (*p)[3], int n, const double rgb[3], int shade,
                double bias)
{
    item *q = kc_grow(cv->it, &cv->cap, cv->n + 1, sizeof *q, 1024);
    if (!q)
        return KC_ENOMEM;
    cv->it = q;
    item *it = &cv->it[cv->n];
    double depth = 0.0, k = 1.0;
    for (int i = 0; i < n; i++) {
        double d[3] = {p[i][0] - cv->c[0], p[i][1] - cv->c[1], p[i][2] - cv->c[2]};
        double z = dot3(d, cv->f);
        if (z <= 1.0)
            return KC_OK; /* behind the camera: not drawn */
        it->x[i] = dot3(d, cv->r) / z;
        it->y[i] = dot3(d, cv->u) / z;
        depth += z / n;
    }
    if (shade && n == 3) { /* Lambert, two-sided, from a light above and in front */
        double a[3], b[3], nn[3], L[3] = {0.3, 0.8, 0.52};
        for (int i = 0; i < 3; i++)
            a[i] = p[1][i] - p[0][i], b[i] = p[2][i] - p[0][i];
        nn[0] = a[1] * b[2] - a[2] * b[1];
        nn[1] = a[2] * b[0] - a[0] * b[2];
        nn[2] = a[0] * b[1] - a[1] * b[0];
        double len = sqrt(dot3(nn, nn));
        k = len > 0 ? 0.55 + 0.45 * fabs(dot3(nn, L)) / len : 1.0;
    }
    for (int i = 0; i < 3; i++)
        it->rgb[i] = (unsigned char)fmin(255.0, 255.0 * rgb[i] * k);
    it->n = n;
    it->depth = depth - bias;
    cv->n++;
    return KC_OK;
}

static int farther_first(const void *a, const void *b)
{
    double da = ((const item *)a)->depth, db = ((const item *)b)->depth;
    return da < db ? 1 : da > db ? -1 : 0;
}

static const double PAPER[3] = {0.95, 0.84, 0.61}, PLATE[3] = {0.5, 0.55, 0.6},
                    PIPE[3] = {0.86, 0.89, 0.91}, SHEET[3] = {0.85, 0.82, 0.75},
                    MOUNTAIN[3] = {0.75, 0.22, 0.17}, VALLEY[3] = {0.18, 0.37, 0.79},
                    EDGE[3] = {0.13, 0.13, 0.13},
                    STATE[3][3] = {{0.6, 0.6, 0.6}, {0.12, 0.62, 0.23}, {0.88, 0.2, 0.12}};

static int tri(canvas *cv, const double *a, const double *b, const double *c, const double *rgb)
{
    const double p[3][3] = {{a[0], a[1], a[2]}, {b[0], b[1], b[2]}, {c[0], c[1], c[2]}};
    return push(cv, p, 3, rgb, 1, 0.0);
}

static int seg(canvas *cv, const double *a, const double *b, const double *rgb)
{
    const double p[2][3] = {{a[0], a[1], a[2]}, {b[0], b[1], b[2]}};
    return push(cv, p, 2, rgb, 0, 0.5);
}

/* the frame's items */
static int scene_items(canvas *cv, const kc_replay_model *m, const kc_replay_frame *f,
                       const kc_replay_geom *g)
{
    int st = KC_OK;
    double Rp = isnan(m->pipe_radius) ? 0.0 : m->pipe_radius;
    if (Rp > 0) { /* the far half, 40 mm beyond the ends, in 10 mm by 1/24 turn panels */
        double x0 = f->tail - 40.0, x1 = f->head + 40.0;
        for (double x = x0; x < x1 && !st; x += 10.0)
            for (int k = 0; k < 24 && !st; k++) {
                double a0 = M_PI + M_PI * k / 24, a1 = M_PI + M_PI * (k + 1) / 24;
                double P[4][3] = {{x, Rp * cos(a0), Rp * sin(a0)},
                                  {x + 10, Rp * cos(a0), Rp * sin(a0)},
                                  {x + 10, Rp * cos(a1), Rp * sin(a1)},
                                  {x, Rp * cos(a1), Rp * sin(a1)}};
                st = tri(cv, P[0], P[1], P[2], PIPE);
                if (!st)
                    st = tri(cv, P[0], P[2], P[3], PIPE);
                cv->it[cv->n - 1].depth += 1e4; /* always behind the robot */
                cv->it[cv->n - 2].depth += 1e4;
            }
    }
    for (int i = 0; i < m->n && !st; i++) {
        int N = m->seg[i].p.N;
        const double(*B)[3] = g->v[i][0], (*T)[3] = g->v[i][1];
        for (int j = 0; j < N && !st; j++) {
            int j1 = (j + 1) % N;
            st = tri(cv, B[j], T[j], T[j1], PAPER);
            st = st ? st : tri(cv, B[j], B[j1], T[j1], PAPER);
            st = st ? st : seg(cv, B[j], T[j], MOUNTAIN);
            st = st ? st : seg(cv, B[j], T[j1], VALLEY);
            st = st ? st : seg(cv, B[j], B[j1], EDGE);
            st = st ? st : seg(cv, T[j], T[j1], EDGE);
        }
        for (int j = 1; j + 1 < N && !st; j++) {
            st = tri(cv, B[0], B[j], B[j + 1], PLATE);
            if (!st && i == m->n - 1)
                st = tri(cv, T[0], T[j], T[j + 1], PLATE);
        }
    }
    static const int box[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1},
                                  {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
    for (int t = 0; t < m->n_tips && !st; t++) {
        const double *rgb = STATE[f->state[m->tip_seg[t]]];
        const double(*c)[3] = g->foam[t];
        double h[3]; /* the sheet as a strip as wide as the foam (corner 4 - corner 0: along e) */
        for (int k = 0; k < 3; k++)
            h[k] = 0.5 * (c[4][k] - c[0][k]);
        for (int q = 0; q + 1 < KC_REPLAY_SHEET && !st; q++) {
            double P[4][3];
            for (int k = 0; k < 3; k++) {
                P[0][k] = g->sheet[t][q][k] - h[k];
                P[1][k] = g->sheet[t][q][k] + h[k];
                P[2][k] = g->sheet[t][q + 1][k] + h[k];
                P[3][k] = g->sheet[t][q + 1][k] - h[k];
            }
            st = tri(cv, P[0], P[1], P[2], SHEET);
            st = st ? st : tri(cv, P[0], P[2], P[3], SHEET);
        }
        for (int b = 0; b < 6 && !st; b++) {
            st = tri(cv, c[box[b][0]], c[box[b][1]], c[box[b][2]], rgb);
            st = st ? st : tri(cv, c[box[b][0]], c[box[b][2]], c[box[b][3]], rgb);
        }
    }
    return st;
}

int kc_replay_plot(kc_out *out, const kc_replay_model *m, const kc_replay *rp, long frame,
                   char *err, size_t n)
{
    const char *file = out->file;
    if (frame < 0 || frame >= rp->n) {
        snprintf(err, n, "%s: no frame %ld", file, frame);
        return KC_EDOM;
    }
    const kc_replay_frame *f = &rp->f[frame];
    kc_replay_geom *g = malloc(sizeof *g);
    canvas cv = {0};
    if (!g) {
        snprintf(err, n, "%s: out of memory", file);
        return KC_ENOMEM;
    }
    int st = kc_replay_geometry(m, f, g);
    if (st) {
        free(g);
        snprintf(err, n, "%s: the anchors' geometry failed: %s", file, kc_strerror(st));
        return st;
    }
    /* the page's camera: on the robot's middle, 7 pipe radii away (at least 340 mm) */
    double Rp = isnan(m->pipe_radius) ? 50.0 : m->pipe_radius, dist = fmax(340.0, 7.0 * Rp);
    double tg[3] = {0.5 * (f->head + f->tail), 0.0, 0.0}, up[3] = {0, 1, 0};
    cv.c[0] = tg[0] + dist * cos(PITCH) * sin(YAW);
    cv.c[1] = dist * sin(PITCH);
    cv.c[2] = dist * cos(PITCH) * cos(YAW);
    for (int i = 0; i < 3; i++)
        cv.f[i] = (tg[i] - cv.c[i]) / dist;
    cv.r[0] = cv.f[1] * up[2] - cv.f[2] * up[1];
    cv.r[1] = cv.f[2] * up[0] - cv.f[0] * up[2];
    cv.r[2] = cv.f[0] * up[1] - cv.f[1] * up[0];
    double rl = sqrt(dot3(cv.r, cv.r));
    for (int i = 0; i < 3; i++)
        cv.r[i] /= rl;
    cv.u[0] = cv.r[1] * cv.f[2] - cv.r[2] * cv.f[1];
    cv.u[1] = cv.r[2] * cv.f[0] - cv.r[0] * cv.f[2];
    cv.u[2] = cv.r[0] * cv.f[1] - cv.r[1] * cv.f[0];
    st = scene_items(&cv, m, f, g);
    free(g);
    if (st) {
        free(cv.it);
        snprintf(err, n, "%s: out of memory", file);
        return st;
    }
    qsort(cv.it, (size_t)cv.n, sizeof *cv.it, farther_first);
    /* the window: the page's field of view (35 deg vertical), 3:2 */
    double h = tan(0.5 * 35.0 * M_PI / 180.0), w = 1.5 * h;
    if ((st = kc_pl_plot_begin(out, 1200, 800, err, n))) {
        free(cv.it);
        return st;
    }
    char title[200];
    snprintf(title, sizeof title,
             "crawl run: t = %.3f s, cycle %d, phase %s; head %.1f mm, "
             "tail %.1f mm",
             f->t, f->cycle + 1, kc_phases[f->phase & 3].name, f->head, f->tail);
    kc_pl_page_title(title);
    plvpor(0.0, 1.0, 0.0, 0.94);
    plwind(-w, w, -h, h);
    plscmap0n(C_NCOL + 1);
    for (int k = 0; k < cv.n; k++) {
        const item *it = &cv.it[k];
        plscol0(C_NCOL, it->rgb[0], it->rgb[1], it->rgb[2]);
        plcol0(C_NCOL);
        if (it->n == 3) {
            PLFLT x[3] = {it->x[0], it->x[1], it->x[2]}, y[3] = {it->y[0], it->y[1], it->y[2]};
            plfill(3, x, y);
            plwidth(0.3); /* the seams between a face's two triangles */
            PLFLT xc[4] = {x[0], x[1], x[2], x[0]}, yc[4] = {y[0], y[1], y[2], y[0]};
            plline(4, xc, yc);
        } else {
            PLFLT x[2] = {it->x[0], it->x[1]}, y[2] = {it->y[0], it->y[1]};
            plwidth(1.5);
            plline(2, x, y);
        }
    }
    plwidth(1.0);
    kc_pl_legend legend = {0};
    kc_pl_legend_add(&legend, LG_BOX, "tip free", C_GREY, 1, 1.0);
    kc_pl_legend_add(&legend, LG_BOX, "sticking", C_GREEN, 1, 1.0);
    kc_pl_legend_add(&legend, LG_BOX, "sliding", C_RED, 1, 1.0);
    kc_pl_legend_add(&legend, LG_LINE, "mountain crease", C_RED, 1, 2.0);
    kc_pl_legend_add(&legend, LG_LINE, "valley crease", C_BLUE, 1, 2.0);
    kc_pl_legend_box(&legend, 0.02, 0.42, 0.92, 2);
    free(cv.it);
    return kc_pl_plot_end(err, n);
}

/* (here, not in replay.c: the still is drawn by PLplot, in the plot module) */
int kc_replay_still(const kc_def *d, const kc_run_result *r, kc_replay *rp, double t, kc_out *out,
                    char *err, size_t n)
{
    static kc_replay_model m;
    kc_error e;
    int st = kc_replay_finish(rp);
    if (!st && (st = kc_replay_model_init(&m, d, r, &e)))
        snprintf(err, n, "--frame: %s", e.text);
    else if (!st && rp->n == 0)
        snprintf(err, n, "--frame: the run took no steps"), st = KC_EDOM;
    else if (!st)
        st = kc_replay_plot(out, &m, rp, kc_replay_find(rp, t), err, n);
    kc_replay_model_free(&m);
    return st;
}
