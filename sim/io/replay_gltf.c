/* The replay as glTF 2.0 (see replay.h).
 *
 * Scheme: one mesh "robot" whose vertices are a frame's points (sim/io/replay.h layout) and
 * whose morph target k holds frame k's displacement from frame 0 (the facets deform, the
 * plates and anchors move: every point of a frame is a target's); the animation sets the
 * weights at the frames' times, weight 1 on target k at frame k and 0 on every other, with
 * LINEAR interpolation (between frames k and k+1 only their two targets weigh, so the
 * vertices move on straight lines from frame to frame). That output accessor of K x K weights
 * is sparse (K nonzeros). Primitives: the facets, the plates and the foam blocks (triangles),
 * the mountain and valley creases, the polygon edges and the sheets (lines). A static mesh
 * "pipe": its far half. The root node scales mm to glTF's metres. The tips' contact state
 * (a colour in the HTML page) is not in the glTF file: materials are not animated. */
#include "sim/io/replay.h"

#include <gsl/gsl_math.h> /* M_PI */
#include <jansson.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "model/grow.h"
#include "model/status.h"

typedef struct {
    unsigned char *b;
    size_t n, cap;
    int failed;
} bytes;

static void put(bytes *B, const void *p, size_t n)
{
    if (B->failed)
        return;
    if (B->n + n > B->cap) {
        size_t cap = B->cap ? B->cap : 1 << 16;
        while (cap < B->n + n)
            cap *= 2;
        unsigned char *q = realloc(B->b, cap);
        if (!q) {
            B->failed = 1;
            return;
        }
        B->b = q;
        B->cap = cap;
    }
    memcpy(B->b + B->n, p, n);
    B->n += n;
}

static void put_f(bytes *B, double v)
{
    float f = (float)v;
    put(B, &f, 4);
}

static void put_u(bytes *B, uint32_t v)
{
    put(B, &v, 4);
}

/* a buffer view over [start, B->n) */
static size_t view(json_t *views, size_t start, size_t end, int target)
{
    json_t *v = json_pack("{s:i,s:I,s:I}", "buffer", 0, "byteOffset", (json_int_t)start,
                          "byteLength", (json_int_t)(end - start));
    if (target)
        json_object_set_new(v, "target", json_integer(target));
    if (target == 34962) /* vertex data, VEC3 floats: several accessors share the view */
        json_object_set_new(v, "byteStride", json_integer(12));
    json_array_append_new(views, v);
    return json_array_size(views) - 1;
}

static size_t accessor(json_t *acc, json_t *a)
{
    json_array_append_new(acc, a);
    return json_array_size(acc) - 1;
}

enum { FLOAT = 5126, UINT = 5125, ARRAY_BUFFER = 34962, ELEMENT_BUFFER = 34963 };

static size_t vec3_accessor(json_t *acc, size_t bv, size_t off, int count, const float *mn,
                            const float *mx)
{
    return accessor(acc,
                    json_pack("{s:I,s:I,s:i,s:i,s:s,s:[f,f,f],s:[f,f,f]}", "bufferView",
                              (json_int_t)bv, "byteOffset", (json_int_t)off, "componentType", FLOAT,
                              "count", count, "type", "VEC3", "min", (double)mn[0], (double)mn[1],
                              (double)mn[2], "max", (double)mx[0], (double)mx[1], (double)mx[2]));
}

/* index list of the primitives */
typedef struct {
    uint32_t *i;
    int n;
    long cap;
} ilist;

static int add(ilist *L, int v)
{
    uint32_t *q = kc_grow(L->i, &L->cap, L->n + 1, sizeof *q, 256);
    if (!q)
        return -1;
    L->i = q;
    L->i[L->n++] = (uint32_t)v;
    return 0;
}

enum { P_FACETS, P_PLATES, P_FOAM, P_MOUNTAIN, P_VALLEY, P_EDGES, P_SHEETS, P_N };
static const struct {
    const char *name;
    int mode; /* 4 triangles, 1 lines */
    int material;
} prim_kind[P_N] = {{"facets", 4, 0}, {"plates", 4, 1}, {"foam", 4, 2},  {"mountain", 1, 3},
                    {"valley", 1, 4}, {"edges", 1, 5},  {"sheets", 1, 5}};
static const double material_rgba[7][4] = {{0.95, 0.84, 0.61, 1.0}, {0.50, 0.55, 0.60, 1.0},
                                           {0.35, 0.62, 0.35, 1.0}, {0.75, 0.22, 0.17, 1.0},
                                           {0.18, 0.37, 0.79, 1.0}, {0.13, 0.13, 0.13, 1.0},
                                           {0.72, 0.77, 0.80, 0.35}};
static const char *const material_name[7] = {"paper",         "plate", "foam", "mountain crease",
                                             "valley crease", "edge",  "pipe"};

/* the primitives' indices into a frame's points */
static int indices(const kc_replay_model *m, ilist L[P_N])
{
    int base = 0, e = 0;
    for (int i = 0; i < m->n; i++) {
        int N = m->seg[i].p.N;
#define V(top, j) (base + ((top) ? N : 0) + ((j) % N))
        for (int j = 0; j < N; j++) {
            int f[6] = {V(0, j), V(1, j), V(1, j + 1), V(0, j), V(0, j + 1), V(1, j + 1)};
            for (int q = 0; q < 6; q++)
                e |= add(&L[P_FACETS], f[q]);
            e |= add(&L[P_MOUNTAIN], V(0, j)) | add(&L[P_MOUNTAIN], V(1, j));
            e |= add(&L[P_VALLEY], V(0, j)) | add(&L[P_VALLEY], V(1, j + 1));
            e |= add(&L[P_EDGES], V(0, j)) | add(&L[P_EDGES], V(0, j + 1));
            e |= add(&L[P_EDGES], V(1, j)) | add(&L[P_EDGES], V(1, j + 1));
        }
        for (int top = 0; top < 2; top++)
            if (!top || i == m->n - 1)
                for (int j = 1; j + 1 < N; j++)
                    e |= add(&L[P_PLATES], V(top, 0)) | add(&L[P_PLATES], V(top, j)) |
                         add(&L[P_PLATES], V(top, j + 1));
#undef V
        base += 2 * N;
    }
    static const int box[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1},
                                  {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
    for (int t = 0; t < m->n_tips; t++) {
        int b = base + t * (KC_REPLAY_SHEET + 9), c = b + KC_REPLAY_SHEET;
        for (int q = 0; q + 1 < KC_REPLAY_SHEET; q++)
            e |= add(&L[P_SHEETS], b + q) | add(&L[P_SHEETS], b + q + 1);
        for (int f = 0; f < 6; f++) {
            int tri[6] = {box[f][0], box[f][1], box[f][2], box[f][0], box[f][2], box[f][3]};
            for (int q = 0; q < 6; q++)
                e |= add(&L[P_FOAM], c + tri[q]);
        }
    }
    return e ? KC_ENOMEM : KC_OK;
}

static void base64(FILE *out, const unsigned char *b, size_t n)
{
    static const char A[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (size_t i = 0; i < n; i += 3) {
        unsigned v = (unsigned)b[i] << 16 | (i + 1 < n ? (unsigned)b[i + 1] << 8 : 0u) |
                     (i + 2 < n ? b[i + 2] : 0u);
        fputc(A[v >> 18 & 63], out);
        fputc(A[v >> 12 & 63], out);
        fputc(i + 1 < n ? A[v >> 6 & 63] : '=', out);
        fputc(i + 2 < n ? A[v & 63] : '=', out);
    }
}

static void put_u32le(FILE *out, uint32_t v)
{
    unsigned char c[4] = {(unsigned char)v, (unsigned char)(v >> 8), (unsigned char)(v >> 16),
                          (unsigned char)(v >> 24)};
    fwrite(c, 1, 4, out);
}

int kc_replay_write_gltf(FILE *out, int binary, const kc_replay_model *m, const kc_replay *rp,
                         char *err, size_t n)
{
    int np = kc_replay_n_points(m);
    long K = rp->n;
    int st = KC_OK;
    bytes B = {0};
    ilist L[P_N];
    memset(L, 0, sizeof L);
    double(*p)[3] = malloc((size_t)np * sizeof *p), (*p0)[3] = malloc((size_t)np * sizeof *p0);
    kc_replay_geom *g = malloc(sizeof *g);
    json_t *doc = json_object(), *views = json_array(), *acc = json_array();
    char *text = NULL;
    if (!p || !p0 || !g || !doc || !views || !acc || indices(m, L) || K > 46340) {
        st = K > 46340 ? KC_EDOM : KC_ENOMEM;
        snprintf(err, n, "--animate: %s",
                 st == KC_EDOM ? "more than 46340 frames for glTF" : "out of memory");
        goto done;
    }
    /* frame 0, then each frame's displacement from it */
    size_t s0 = B.n;
    if ((st = kc_replay_geometry(m, &rp->f[0], g)))
        goto geom;
    kc_replay_points(m, g, p0);
    float mn[3] = {INFINITY, INFINITY, INFINITY}, mx[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int q = 0; q < np; q++)
        for (int c = 0; c < 3; c++) {
            put_f(&B, p0[q][c]);
            mn[c] = fminf(mn[c], (float)p0[q][c]);
            mx[c] = fmaxf(mx[c], (float)p0[q][c]);
        }
    size_t bv_base = view(views, s0, B.n, ARRAY_BUFFER);
    size_t a_base = vec3_accessor(acc, bv_base, 0, np, mn, mx);
    size_t s1 = B.n;
    json_t *targets = json_array();
    float(*tmn)[3] = malloc((size_t)K * sizeof *tmn), (*tmx)[3] = malloc((size_t)K * sizeof *tmx);
    if (!targets || !tmn || !tmx) {
        free(tmn);
        free(tmx);
        json_decref(targets);
        st = KC_ENOMEM;
        snprintf(err, n, "--animate: out of memory");
        goto done;
    }
    for (long k = 0; k < K && !st; k++) {
        if ((st = kc_replay_geometry(m, &rp->f[k], g)))
            break;
        kc_replay_points(m, g, p);
        for (int c = 0; c < 3; c++)
            tmn[k][c] = INFINITY, tmx[k][c] = -INFINITY;
        for (int q = 0; q < np; q++)
            for (int c = 0; c < 3; c++) {
                /* the difference of the two float positions: frame 0 + target = frame k */
                float d = (float)p[q][c] - (float)p0[q][c];
                put(&B, &d, 4);
                tmn[k][c] = fminf(tmn[k][c], d);
                tmx[k][c] = fmaxf(tmx[k][c], d);
            }
    }
    size_t bv_t = view(views, s1, B.n, ARRAY_BUFFER);
    for (long k = 0; k < K && !st; k++)
        json_array_append_new(
            targets, json_pack("{s:I}", "POSITION",
                               (json_int_t)vec3_accessor(acc, bv_t, (size_t)k * (size_t)np * 12, np,
                                                         tmn[k], tmx[k])));
    free(tmn);
    free(tmx);
    if (st) {
        json_decref(targets);
        goto geom;
    }
    /* the primitives' indices */
    size_t s2 = B.n, off[P_N];
    for (int k = 0; k < P_N; k++) {
        off[k] = B.n - s2;
        for (int q = 0; q < L[k].n; q++)
            put_u(&B, L[k].i[q]);
    }
    /* the pipe: its far half, 48 strips along the run */
    double x0 = INFINITY, x1 = -INFINITY, Rp = isnan(m->pipe_radius) ? 0.0 : m->pipe_radius;
    for (long k = 0; k < K; k++)
        x0 = fmin(x0, rp->f[k].tail - 30.0), x1 = fmax(x1, rp->f[k].head + 30.0);
    size_t off_pipe = B.n - s2;
    enum { PIPE_K = 48 };
    if (Rp > 0)
        for (int k = 0; k < PIPE_K; k++) {
            uint32_t v = (uint32_t)(2 * k);
            uint32_t tri[6] = {v, v + 1, v + 3, v, v + 3, v + 2};
            for (int q = 0; q < 6; q++)
                put_u(&B, tri[q]);
        }
    size_t bv_i = view(views, s2, B.n, ELEMENT_BUFFER);
    size_t s3 = B.n;
    float pmn[3] = {INFINITY, INFINITY, INFINITY}, pmx[3] = {-INFINITY, -INFINITY, -INFINITY};
    if (Rp > 0)
        for (int k = 0; k <= 2 * PIPE_K + 1; k++) {
            double a = M_PI + M_PI * (k / 2) / PIPE_K;
            float v[3] = {(float)(k & 1 ? x1 : x0), (float)(Rp * cos(a)),
                          (float)fmin(0.0, Rp * sin(a))};
            put(&B, v, sizeof v);
            for (int c = 0; c < 3; c++)
                pmn[c] = fminf(pmn[c], v[c]), pmx[c] = fmaxf(pmx[c], v[c]);
        }
    size_t bv_pipe = Rp > 0 ? view(views, s3, B.n, ARRAY_BUFFER) : 0;
    /* the animation: times, and the sparse weights (1 at k K + k) */
    size_t s4 = B.n;
    for (long k = 0; k < K; k++)
        put_f(&B, rp->f[k].t);
    size_t bv_time = view(views, s4, B.n, 0), s5 = B.n;
    for (long k = 0; k < K; k++)
        put_u(&B, (uint32_t)(k * K + k));
    size_t bv_si = view(views, s5, B.n, 0), s6 = B.n;
    for (long k = 0; k < K; k++)
        put_f(&B, 1.0);
    size_t bv_sv = view(views, s6, B.n, 0);
    if (B.failed) {
        json_decref(targets);
        st = KC_ENOMEM;
        snprintf(err, n, "--animate: out of memory");
        goto done;
    }
    json_t *prims = json_array();
    for (int k = 0; k < P_N; k++) {
        if (!L[k].n)
            continue;
        size_t ai = accessor(acc, json_pack("{s:I,s:I,s:i,s:i,s:s}", "bufferView", (json_int_t)bv_i,
                                            "byteOffset", (json_int_t)off[k], "componentType", UINT,
                                            "count", L[k].n, "type", "SCALAR"));
        json_array_append_new(prims,
                              json_pack("{s:{s:I},s:I,s:i,s:i,s:O}", "attributes", "POSITION",
                                        (json_int_t)a_base, "indices", (json_int_t)ai, "mode",
                                        prim_kind[k].mode, "material", prim_kind[k].material,
                                        "targets", targets));
    }
    json_t *names = json_array();
    for (long k = 0; k < K; k++) {
        char nm[48];
        snprintf(nm, sizeof nm, "t=%.4f s", rp->f[k].t);
        json_array_append_new(names, json_string(nm));
    }
    json_t *meshes = json_pack("[{s:s,s:o,s:{s:o}}]", "name", "robot", "primitives", prims,
                               "extras", "targetNames", names);
    json_decref(targets);
    json_t *nodes = json_pack("[{s:s,s:[f,f,f],s:[i]},{s:s,s:i}]", "name", "kresling-crawl (mm)",
                              "scale", 1e-3, 1e-3, 1e-3, "children", 1, "name", "robot", "mesh", 0);
    if (Rp > 0) {
        size_t ap = vec3_accessor(acc, bv_pipe, 0, 2 * (PIPE_K + 1), pmn, pmx);
        size_t ai = accessor(acc, json_pack("{s:I,s:I,s:i,s:i,s:s}", "bufferView", (json_int_t)bv_i,
                                            "byteOffset", (json_int_t)off_pipe, "componentType",
                                            UINT, "count", 6 * PIPE_K, "type", "SCALAR"));
        json_array_append_new(meshes,
                              json_pack("{s:s,s:[{s:{s:I},s:I,s:i}]}", "name", "pipe (far half)",
                                        "primitives", "attributes", "POSITION", (json_int_t)ap,
                                        "indices", (json_int_t)ai, "material", 6));
        json_array_append_new(nodes, json_pack("{s:s,s:i}", "name", "pipe", "mesh", 1));
        json_array_append_new(json_object_get(json_array_get(nodes, 0), "children"),
                              json_integer(2));
    }
    size_t a_time = accessor(
        acc, json_pack("{s:I,s:i,s:I,s:s,s:[f],s:[f]}", "bufferView", (json_int_t)bv_time,
                       "componentType", FLOAT, "count", (json_int_t)K, "type", "SCALAR", "min",
                       (double)(float)rp->f[0].t, "max", (double)(float)rp->f[K - 1].t));
    size_t a_w =
        accessor(acc, json_pack("{s:i,s:I,s:s,s:{s:I,s:{s:I,s:i},s:{s:I}}}", "componentType", FLOAT,
                                "count", (json_int_t)(K * K), "type", "SCALAR", "sparse", "count",
                                (json_int_t)K, "indices", "bufferView", (json_int_t)bv_si,
                                "componentType", UINT, "values", "bufferView", (json_int_t)bv_sv));
    json_t *mats = json_array();
    for (int k = 0; k < 7; k++) {
        json_t *mt = json_pack("{s:s,s:{s:[f,f,f,f],s:f,s:f},s:b}", "name", material_name[k],
                               "pbrMetallicRoughness", "baseColorFactor", material_rgba[k][0],
                               material_rgba[k][1], material_rgba[k][2], material_rgba[k][3],
                               "metallicFactor", 0.0, "roughnessFactor", 0.8, "doubleSided", 1);
        if (material_rgba[k][3] < 1.0)
            json_object_set_new(mt, "alphaMode", json_string("BLEND"));
        json_array_append_new(mats, mt);
    }
    json_object_set_new(doc, "asset",
                        json_pack("{s:s,s:s}", "version", "2.0", "generator",
                                  "kresling-crawl (crawl run --animate)"));
    json_object_set_new(doc, "scene", json_integer(0));
    json_object_set_new(doc, "scenes", json_pack("[{s:s,s:[i]}]", "name", "replay", "nodes", 0));
    json_object_set_new(doc, "nodes", nodes);
    json_object_set_new(doc, "meshes", meshes);
    json_object_set_new(doc, "materials", mats);
    json_object_set_new(doc, "animations",
                        json_pack("[{s:s,s:[{s:i,s:{s:i,s:s}}],s:[{s:I,s:s,s:I}]}]", "name",
                                  "crawl", "channels", "sampler", 0, "target", "node", 1, "path",
                                  "weights", "samplers", "input", (json_int_t)a_time,
                                  "interpolation", "LINEAR", "output", (json_int_t)a_w));
    json_object_set_new(doc, "accessors", acc);
    acc = NULL;
    json_object_set_new(doc, "bufferViews", views);
    views = NULL;
    json_t *buf = json_pack("{s:I}", "byteLength", (json_int_t)B.n);
    json_object_set_new(doc, "buffers", json_pack("[o]", buf));
    if (!binary) { /* the buffer inline: a data URI closes the JSON */
        json_object_set_new(buf, "uri", json_string("@URI@"));
        text = json_dumps(doc, JSON_COMPACT);
        char *at = text ? strstr(text, "@URI@") : NULL;
        if (!at) {
            st = KC_ENOMEM;
            snprintf(err, n, "--animate: out of memory");
            goto done;
        }
        fwrite(text, 1, (size_t)(at - text), out);
        fputs("data:application/octet-stream;base64,", out);
        base64(out, B.b, B.n);
        fputs(at + 5, out);
        fputc('\n', out);
    } else {
        text = json_dumps(doc, JSON_COMPACT);
        if (!text) {
            st = KC_ENOMEM;
            snprintf(err, n, "--animate: out of memory");
            goto done;
        }
        size_t jn = strlen(text), jp = (jn + 3) & ~(size_t)3, bp = (B.n + 3) & ~(size_t)3;
        put_u32le(out, 0x46546C67u); /* "glTF" */
        put_u32le(out, 2);
        put_u32le(out, (uint32_t)(12 + 8 + jp + 8 + bp));
        put_u32le(out, (uint32_t)jp);
        put_u32le(out, 0x4E4F534Au); /* "JSON" */
        fwrite(text, 1, jn, out);
        for (size_t q = jn; q < jp; q++)
            fputc(' ', out);
        put_u32le(out, (uint32_t)bp);
        put_u32le(out, 0x004E4942u); /* "BIN\0" */
        fwrite(B.b, 1, B.n, out);
        for (size_t q = B.n; q < bp; q++)
            fputc(0, out);
    }
    goto done;
geom:
    snprintf(err, n, "--animate: the anchors' geometry failed: %s", kc_strerror(st));
done:
    free(text);
    json_decref(doc);
    json_decref(views);
    json_decref(acc);
    for (int k = 0; k < P_N; k++)
        free(L[k].i);
    free(B.b);
    free(p);
    free(p0);
    free(g);
    return st;
}
