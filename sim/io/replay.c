/* The 3D replay: frames, geometry, the HTML page (see replay.h). */
#include "sim/io/replay.h"

#include <gsl/gsl_math.h> /* M_PI */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "model/grow.h"
#include "model/status.h"

/* ---- frames */

static int keep(kc_replay *rp, const kc_replay_frame *f)
{
    kc_replay_frame *q = kc_grow(rp->f, &rp->cap, rp->n + 1, sizeof *q, 1024);
    if (!q)
        return KC_ENOMEM;
    rp->f = q;
    rp->f[rp->n++] = *f;
    return KC_OK;
}

static int replay_begin(void *user, int n_segments)
{
    kc_replay *rp = user;
    rp->n_segments = n_segments;
    rp->n = 0;
    rp->t_next = -INFINITY;
    rp->last_phase = -1;
    rp->has_pending = 0;
    return KC_OK;
}

static int replay_step(void *user, const kc_step *s)
{
    kc_replay *rp = user;
    kc_replay_frame f;
    memset(&f, 0, sizeof f);
    f.t = s->t;
    f.phase = s->phase & 3;
    f.cycle = s->cycle;
    f.tail = s->tail;
    f.head = s->head;
    f.theta = s->theta;
    int n = s->n_segments < KC_CHAIN_MAX ? s->n_segments : KC_CHAIN_MAX;
    for (int i = 0; i < n; i++) {
        f.l[i] = s->l[i];
        f.state[i] = !s->contact[i]           ? KC_TIP_FREE
                     : (s->sliding >> i) & 1u ? KC_TIP_SLIDE
                                              : KC_TIP_STICK;
    }
    for (int k = 0; k <= n; k++)
        f.plate_angle[k] = s->theta + (s->shape ? s->shape->plate_angle[k] : 0.0);
    int jump = f.phase == 1 || f.phase == 3;
    int due = f.phase != rp->last_phase || f.t >= rp->t_next - 1e-9 ||
              (jump && rp->n > 0 && f.t - rp->f[rp->n - 1].t >= KC_REPLAY_SNAP_DT - 1e-12);
    rp->last_phase = f.phase;
    rp->pending = f;
    rp->has_pending = 1;
    if (!due)
        return KC_OK;
    rp->has_pending = 0;
    if (f.t >= rp->t_next - 1e-9) /* the first step at or after each multiple of 1 / fps */
        rp->t_next = (floor(f.t * KC_REPLAY_FPS + 1e-6) + 1.0) / KC_REPLAY_FPS;
    return keep(rp, &f);
}

kc_observer kc_replay_collect(kc_replay *rp)
{
    return (kc_observer){.begin = replay_begin, .step = replay_step, .user = rp};
}

int kc_replay_finish(kc_replay *rp)
{
    if (!rp->has_pending)
        return KC_OK;
    rp->has_pending = 0;
    return keep(rp, &rp->pending);
}

void kc_replay_free(kc_replay *rp)
{
    free(rp->f);
    rp->f = NULL;
    rp->n = rp->cap = 0;
}

long kc_replay_find(const kc_replay *rp, double t)
{
    long lo = 0, hi = rp->n - 1;
    if (rp->n == 0 || t <= rp->f[0].t)
        return 0;
    while (lo < hi) { /* the last frame with f.t <= t */
        long mid = (lo + hi + 1) / 2;
        if (rp->f[mid].t <= t)
            lo = mid;
        else
            hi = mid - 1;
    }
    return lo;
}

/* ---- the robot */

int kc_replay_model_init(kc_replay_model *m, const kc_def *d, const kc_run_result *r, kc_error *err)
{
    memset(m, 0, sizeof *m);
    m->n = d->n_segments;
    m->pipe_radius = d->pipe_radius;
    for (int i = 0; i < m->n; i++) {
        const char *bad = NULL;
        int st = kc_segment_init(&m->seg[i], &d->segments[i].p, 0, &bad);
        if (st)
            return kc_error_set(err, st, NULL, NULL, "segment %d: %s", i, bad ? bad : "invalid");
    }
    int has[KC_CHAIN_MAX];
    double bend[KC_CHAIN_MAX], cutoff[KC_CHAIN_MAX], cut[2] = {NAN, NAN};
    for (int i = 0; i < 2 && i < m->n; i++)
        cut[i] = r->cutoff[i];
    int st = kc_def_anchors(d, m->seg, cut, m->anc, has, bend, cutoff, err);
    if (st)
        return st;
    for (int i = 0; i < m->n; i++) {
        if (!has[i] || !r->has_anchors[i])
            m->anc[i].count = 0;
        m->anc[i].bend = r->bend[i]; /* the bend the run used */
        for (int k = 0; k < m->anc[i].count && m->n_tips < KC_MAX_TIPS; k++) {
            m->tip_seg[m->n_tips] = i;
            m->tip_k[m->n_tips++] = k;
        }
    }
    return kc_def_anchor_tables(d, m->seg, m->anc, &m->tabs, err);
}

void kc_replay_model_free(kc_replay_model *m)
{
    kc_anchor_tables_free(&m->tabs);
}

/* ---- geometry */

typedef struct {
    double a, c, s; /* mm axial offset, cos and sin of the turn */
} place;

static void to_world(const place *pl, const double p[3], double w[3])
{
    w[0] = pl->a + p[2];
    w[1] = p[0] * pl->c - p[1] * pl->s;
    w[2] = p[0] * pl->s + p[1] * pl->c;
}

/* The anchor of tip t in the segment frame: sheet points, foam corners, contact point. */
static int anchor_geometry(const kc_replay_model *m, int t, double l, double sheet[][3],
                           double foam[8][3], double tip[3], double *radius, double *comp)
{
    int i = m->tip_seg[t], k = m->tip_k[t];
    const kc_segment *s = &m->seg[i];
    const kc_anchor_params *a = &m->anc[i];
    double M[3], e[3], sd[3], nd[3], base[3], dir[3], nrm[3];
    kc_anchor_frame(s, a, k, l, M, e, sd, nd);
    *comp = 0.0;
    const kc_elastic_table *tab = m->tabs.t[i];
    if (!tab) { /* rigid: the sheet straight along sd, the foam beyond it */
        for (int q = 0; q < KC_REPLAY_SHEET; q++)
            for (int c = 0; c < 3; c++)
                sheet[q][c] = M[c] + a->sheet_length * q / (KC_REPLAY_SHEET - 1) * sd[c];
        for (int c = 0; c < 3; c++) {
            base[c] = M[c] + a->sheet_length * sd[c];
            dir[c] = sd[c];
            nrm[c] = nd[c];
        }
        kc_anchor_tip tp;
        kc_anchor_tip_at(s, a, k, l, &tp);
        memcpy(tip, tp.pos, sizeof tp.pos);
        *radius = tp.radius;
    } else { /* elastic: the bent sheet in the meridional plane through M (model/elastic.h) */
        kc_elastic_tip et;
        int st = kc_elastic_table_tip(tab, l, &et);
        if (st)
            return st;
        double XM = hypot(M[0], M[1]), rx = M[0] / XM, ry = M[1] / XM;
        double psi0 = kc_elastic_clamp_angle(s, a, l, NULL, NULL), psi1 = psi0 + et.tip_rotation;
        double P0[2] = {XM, M[2]}, P1[2] = {et.sheet_tip[0], et.sheet_tip[1]};
        double T0[2] = {a->sheet_length * cos(psi0), a->sheet_length * sin(psi0)};
        double T1[2] = {a->sheet_length * cos(psi1), a->sheet_length * sin(psi1)};
        for (int q = 0; q < KC_REPLAY_SHEET; q++) { /* cubic Hermite between the clamp and tip */
            double u = (double)q / (KC_REPLAY_SHEET - 1), u2 = u * u, u3 = u2 * u;
            double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2,
                   h11 = u3 - u2;
            double X = h00 * P0[0] + h10 * T0[0] + h01 * P1[0] + h11 * T1[0];
            double Y = h00 * P0[1] + h10 * T0[1] + h01 * P1[1] + h11 * T1[1];
            sheet[q][0] = X * rx;
            sheet[q][1] = X * ry;
            sheet[q][2] = Y;
        }
        base[0] = P1[0] * rx;
        base[1] = P1[0] * ry;
        base[2] = P1[1];
        dir[0] = cos(psi1) * rx;
        dir[1] = cos(psi1) * ry;
        dir[2] = sin(psi1);
        nrm[0] = e[1] * dir[2] - e[2] * dir[1];
        nrm[1] = e[2] * dir[0] - e[0] * dir[2];
        nrm[2] = e[0] * dir[1] - e[1] * dir[0];
        double ang = et.angle + 2.0 * M_PI * k / a->count;
        tip[0] = et.radius * cos(ang);
        tip[1] = et.radius * sin(ang);
        tip[2] = et.z;
        *radius = et.touching ? et.radius : hypot(tip[0], tip[1]);
        *comp = et.touching ? et.foam_compression : 0.0;
    }
    for (int b = 0; b < 8; b++) {
        double along = (b & 1) ? a->foam_length : 0.0;
        double nn = ((b & 2) ? 0.5 : -0.5) * a->foam_thick,
               ee = ((b & 4) ? 0.5 : -0.5) * a->foam_width;
        for (int c = 0; c < 3; c++)
            foam[b][c] = base[c] + along * dir[c] + nn * nrm[c] + ee * e[c];
    }
    return KC_OK;
}

int kc_replay_geometry(const kc_replay_model *m, const kc_replay_frame *f, kc_replay_geom *g)
{
    place pl[KC_CHAIN_MAX];
    double X = 0.0;
    for (int i = 0; i < m->n; i++) {
        const kc_segment *s = &m->seg[i];
        pl[i] = (place){f->tail + X, cos(f->plate_angle[i]), sin(f->plate_angle[i])};
        X += f->l[i];
        for (int top = 0; top < 2; top++)
            for (int j = 0; j < s->p.N && j < KC_REPLAY_MAX_N; j++) {
                double p[3];
                kc_segment_vertex(s, top, j, f->l[i], p);
                to_world(&pl[i], p, g->v[i][top][j]);
            }
    }
    for (int t = 0; t < m->n_tips; t++) {
        int i = m->tip_seg[t];
        double sheet[KC_REPLAY_SHEET][3], foam[8][3], tip[3];
        int st =
            anchor_geometry(m, t, f->l[i], sheet, foam, tip, &g->tip_radius[t], &g->compression[t]);
        if (st)
            return st;
        for (int q = 0; q < KC_REPLAY_SHEET; q++)
            to_world(&pl[i], sheet[q], g->sheet[t][q]);
        for (int b = 0; b < 8; b++)
            to_world(&pl[i], foam[b], g->foam[t][b]);
        to_world(&pl[i], tip, g->tip[t]);
    }
    return KC_OK;
}

int kc_replay_n_points(const kc_replay_model *m)
{
    int n = 0;
    for (int i = 0; i < m->n; i++)
        n += 2 * m->seg[i].p.N;
    return n + m->n_tips * (KC_REPLAY_SHEET + 9);
}

void kc_replay_points(const kc_replay_model *m, const kc_replay_geom *g, double (*p)[3])
{
    int q = 0;
    for (int i = 0; i < m->n; i++)
        for (int top = 0; top < 2; top++)
            for (int j = 0; j < m->seg[i].p.N; j++)
                memcpy(p[q++], g->v[i][top][j], sizeof p[0]);
    for (int t = 0; t < m->n_tips; t++) {
        for (int s = 0; s < KC_REPLAY_SHEET; s++)
            memcpy(p[q++], g->sheet[t][s], sizeof p[0]);
        for (int b = 0; b < 8; b++)
            memcpy(p[q++], g->foam[t][b], sizeof p[0]);
        memcpy(p[q++], g->tip[t], sizeof p[0]);
    }
}

/* ---- the HTML page: the build's page (sim/viewer/page.html with three.js and viewer.js
 * inlined, generated by sim/viewer/embed.mjs) in two halves around the frames' JSON */
extern const char *const kc_viewer_page_head[];
extern const char *const kc_viewer_page_tail[];

static void put_chunks(FILE *out, const char *const *c)
{
    for (; *c; c++)
        fputs(*c, out);
}

/* a JSON string of s (control characters dropped, '<' escaped so it cannot end the script) */
static void put_json_string(FILE *out, const char *s)
{
    fputc('"', out);
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        if (*p == '"' || *p == '\\')
            fprintf(out, "\\%c", *p);
        else if (*p == '<')
            fputs("\\u003c", out);
        else if (*p >= 0x20)
            fputc(*p, out);
    }
    fputc('"', out);
}

int kc_replay_write_html(FILE *out, const kc_replay_model *m, const kc_replay *rp,
                         const char *title, char *err, size_t n)
{
    int np = kc_replay_n_points(m);
    double(*p)[3] = malloc((size_t)np * sizeof *p);
    kc_replay_geom *g = malloc(sizeof *g);
    if (!p || !g) {
        free(p);
        free(g);
        snprintf(err, n, "--animate: out of memory");
        return KC_ENOMEM;
    }
    put_chunks(out, kc_viewer_page_head);
    fputs("{\"format\":\"kresling-crawl replay 1\",\"units\":{\"length\":\"mm\",\"time\":\"s\","
          "\"angle\":\"rad\"},\"title\":",
          out);
    put_json_string(out, title);
    fprintf(out,
            ",\"pipe_radius\":%.6g,\"fps\":%g,\"sheet_points\":%d,\"point_unit\":%g,"
            "\"segments\":[",
            isnan(m->pipe_radius) ? 0.0 : m->pipe_radius, KC_REPLAY_FPS, KC_REPLAY_SHEET,
            KC_REPLAY_HTML_UNIT);
    for (int i = 0; i < m->n; i++)
        fprintf(out, "%s{\"N\":%d,\"anchors\":%d,\"elastic\":%s}", i ? "," : "", m->seg[i].p.N,
                m->anc[i].count, m->tabs.t[i] ? "true" : "false");
    fputs("],\"tips\":[", out);
    for (int t = 0; t < m->n_tips; t++)
        fprintf(out, "%s%d", t ? "," : "", m->tip_seg[t]);
    fputs("],\"frames\":[", out);
    int st = KC_OK;
    for (long k = 0; k < rp->n && !st; k++) {
        const kc_replay_frame *f = &rp->f[k];
        if ((st = kc_replay_geometry(m, f, g)))
            break;
        kc_replay_points(m, g, p);
        fprintf(out,
                "%s\n{\"t\":%.4f,\"phase\":%d,\"cycle\":%d,\"head\":%.3f,\"tail\":%.3f,"
                "\"state\":[",
                k ? "," : "", f->t, f->phase, f->cycle, f->head, f->tail);
        for (int i = 0; i < m->n; i++)
            fprintf(out, "%s%d", i ? "," : "", f->state[i]);
        fputs("],\"p\":[", out);
        for (int q = 0; q < np; q++) /* integers of KC_REPLAY_HTML_UNIT mm */
            for (int c = 0; c < 3; c++)
                fprintf(out, "%s%ld", q || c ? "," : "", lround(p[q][c] / KC_REPLAY_HTML_UNIT));
        fputs("]}", out);
    }
    fputs("]}", out);
    put_chunks(out, kc_viewer_page_tail);
    free(p);
    free(g);
    if (st)
        snprintf(err, n, "--animate: the anchors' geometry failed: %s", kc_strerror(st));
    return st;
}

int kc_replay_format(const char *file, char *err, size_t n)
{
    const char *dot = strrchr(file, '.'), *slash = strrchr(file, '/');
    const char *base = slash ? slash + 1 : file;
    if (dot && dot > base) {
        if (!strcasecmp(dot, ".html") || !strcasecmp(dot, ".htm"))
            return KC_REPLAY_HTML;
        if (!strcasecmp(dot, ".glb"))
            return KC_REPLAY_GLB;
        if (!strcasecmp(dot, ".gltf"))
            return KC_REPLAY_GLTF;
    }
    snprintf(err, n, "%s: unknown replay format (allowed: NAME with one of the extensions %s)",
             file, KC_REPLAY_ALLOWED);
    return -1;
}

int kc_replay_save(const kc_def *d, const kc_run_result *r, kc_replay *rp, int fmt, FILE *out,
                   const char *title, char *err, size_t n)
{
    static kc_replay_model m; /* the elastic tables are on the heap; the rest is 10 kB */
    kc_error e;
    int st = kc_replay_finish(rp);
    if (!st && (st = kc_replay_model_init(&m, d, r, &e)))
        snprintf(err, n, "--animate: %s", e.text);
    else if (!st && rp->n == 0)
        snprintf(err, n, "--animate: the run took no steps"), st = KC_EDOM;
    else if (!st)
        st = fmt == KC_REPLAY_HTML
                 ? kc_replay_write_html(out, &m, rp, title, err, n)
                 : kc_replay_write_gltf(out, fmt == KC_REPLAY_GLB, &m, rp, err, n);
    kc_replay_model_free(&m);
    return st;
}
