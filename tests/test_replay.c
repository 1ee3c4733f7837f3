/* The 3D replay's geometry (sim/io/replay.h) against the model, at every frame of a run of
 * the prototype: the facets' edges and creases from the frame's vertices against the
 * Kresling formulas (independent: the law of cosines on the two polygons, and
 * model/kresling.h kc_crease_at_alpha), the plates joining the segments, the end plates at
 * the run's tail and head, the tips' radii against the contact model (rigid: the anchor
 * radius of model/anchor.h; elastic: the contact point on the wall, the foam pressed past
 * the wall line by the model's compression, model/elastic.h), and the thinning of the frames
 * (fps, jumps kept). */
#include <gsl/gsl_math.h>
#include <stdlib.h>

#include "model/status.h"
#include "sim/io/replay.h"
#include "sim/io/runs.h"
#include "tests/check.h"

#define PROTO KC_SRC("scenes/prototype.cfg")

static kc_scene sc;
static kc_replay rp;
static kc_replay_model m;
static kc_run_result res;
static kc_replay_geom g;

/* the prototype run with sets[0..n), its frames and robot */
static int run(const char *const *sets, int n)
{
    char err[1024];
    kc_replay_free(&rp);
    kc_replay_model_free(&m);
    kc_run_free(&res);
    memset(&rp, 0, sizeof rp);
    if (kc_scene_load(&sc, PROTO, sets, n, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    kc_observer ob = kc_replay_collect(&rp);
    int st = kc_scene_run_with(&sc, NULL, NULL, NULL, &ob, 1, &res, err, sizeof err);
    if (st) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    kc_error e;
    CHECK(kc_replay_finish(&rp) == KC_OK);
    st = kc_replay_model_init(&m, &sc.def, &res, &e);
    if (st)
        fprintf(stderr, "%s\n", e.text);
    return st != KC_OK;
}

static double dist(const double *a, const double *b)
{
    return sqrt(gsl_pow_2(a[0] - b[0]) + gsl_pow_2(a[1] - b[1]) + gsl_pow_2(a[2] - b[2]));
}

/* the segments at every frame: edges P, creases by the law of cosines and by the model */
static void check_segments(void)
{
    double worst_edge = 0, worst_m = 0, worst_v = 0, worst_plate = 0, worst_end = 0;
    for (long k = 0; k < rp.n; k++) {
        const kc_replay_frame *f = &rp.f[k];
        CHECK(kc_replay_geometry(&m, f, &g) == KC_OK);
        for (int i = 0; i < m.n; i++) {
            const kc_segment *s = &m.seg[i];
            int N = s->p.N;
            double l = f->l[i], a = kc_alpha_at_length(s, l), R = s->R;
            double mountain = sqrt(l * l + 2 * R * R * (1 - cos(a)));
            double valley = sqrt(l * l + 2 * R * R * (1 - cos(a + 2 * M_PI / N)));
            for (int j = 0; j < N; j++) {
                const double *B0 = g.v[i][0][j], *B1 = g.v[i][0][(j + 1) % N];
                const double *T0 = g.v[i][1][j], *T1 = g.v[i][1][(j + 1) % N];
                worst_edge = fmax(worst_edge,
                                  fmax(fabs(dist(B0, B1) - s->p.P), fabs(dist(T0, T1) - s->p.P)));
                worst_m = fmax(worst_m, fmax(fabs(dist(B0, T0) - mountain),
                                             fabs(dist(B0, T0) - kc_crease_at_alpha(s, a))));
                worst_v = fmax(worst_v, fabs(dist(B0, T1) - valley));
                if (i + 1 < m.n && m.seg[i + 1].p.N == N) /* one plate: top of i, bottom of i+1 */
                    worst_plate = fmax(worst_plate, dist(T0, g.v[i + 1][0][j]));
            }
        }
        worst_end = fmax(worst_end, fabs(g.v[0][0][0][0] - f->tail));
        worst_end = fmax(worst_end, fabs(g.v[m.n - 1][1][0][0] - f->head));
    }
    printf("  %ld frames: edges within %.2g mm of P, mountain creases %.2g mm, valley %.2g mm, "
           "plates %.2g mm, end plates %.2g mm\n",
           rp.n, worst_edge, worst_m, worst_v, worst_plate, worst_end);
    CHECK(worst_edge < 1e-9);
    CHECK(worst_m < 1e-9);
    CHECK(worst_v < 1e-9);
    CHECK(worst_plate < 1e-9);
    CHECK(worst_end < 1e-9);
}

/* The wall line of an elastic tip's bending plane (model/elastic.h): X_w = sqrt(Rp^2 - W^2/4);
 * how far the drawn foam reaches past it (the largest X over its corners, in the meridional
 * plane of the hinge: the radial distance of the corners' mid-width points) */
static double foam_past_wall(const kc_replay_model *mm, int t)
{
    const kc_anchor_params *a = &mm->anc[mm->tip_seg[t]];
    double Xw = sqrt(mm->pipe_radius * mm->pipe_radius - 0.25 * a->foam_width * a->foam_width);
    double reach = -INFINITY;
    for (int b = 0; b < 4; b++) { /* mid-width of corners b and b + 4 (bit 2: +-e) */
        double mid[3];
        for (int c = 0; c < 3; c++)
            mid[c] = 0.5 * (g.foam[t][b][c] + g.foam[t][b + 4][c]);
        reach = fmax(reach, hypot(mid[1], mid[2]) - Xw);
    }
    return reach;
}

static void check_tips(int elastic)
{
    double worst_free = 0, worst_wall = 0, worst_comp = 0, worst_sheet = 0;
    long touching = 0;
    for (long k = 0; k < rp.n; k++) {
        const kc_replay_frame *f = &rp.f[k];
        CHECK(kc_replay_geometry(&m, f, &g) == KC_OK);
        for (int t = 0; t < m.n_tips; t++) {
            int i = m.tip_seg[t];
            const kc_anchor_params *a = &m.anc[i];
            double rmax = 0.0, rigid = kc_anchor_radius(&m.seg[i], a, f->l[i]);
            for (int b = 0; b < 8; b++)
                rmax = fmax(rmax, hypot(g.foam[t][b][1], g.foam[t][b][2]));
            double sheet = 0.0;
            for (int q = 0; q + 1 < KC_REPLAY_SHEET; q++)
                sheet += dist(g.sheet[t][q], g.sheet[t][q + 1]);
            worst_sheet = fmax(worst_sheet, fabs(sheet - a->sheet_length) / a->sheet_length);
            kc_elastic_tip et;
            if (!elastic || kc_elastic_table_tip(m.tabs.t[i], f->l[i], &et) || !et.touching) {
                /* rigid, or a free elastic anchor: the rigid anchor's radius */
                worst_free = fmax(worst_free, fabs(rmax - rigid));
                worst_free = fmax(worst_free, fabs(g.tip_radius[t] - rigid));
                continue;
            }
            touching++;
            worst_wall = fmax(worst_wall, fabs(hypot(g.tip[t][1], g.tip[t][2]) - m.pipe_radius));
            worst_comp = fmax(worst_comp, fabs(foam_past_wall(&m, t) - et.foam_compression));
        }
    }
    printf("  tips: free radius within %.2g mm of the anchor model; %ld touching: on the wall "
           "within %.2g mm, foam past the wall line within %.2g mm of the compression; sheet "
           "length within %.2g\n",
           worst_free, touching, worst_wall, worst_comp, worst_sheet);
    CHECK(worst_free < 1e-9);
    CHECK(worst_wall < 1e-9);
    CHECK(worst_comp < 1e-6);
    CHECK(!elastic || touching > 0);
    CHECK(worst_sheet < (elastic ? 0.02 : 1e-12)); /* the bent sheet: a cubic's chord sum */
}

static void test_elastic(void)
{
    const char *sets[] = {"drive.cycles=2"};
    CHECK(run(sets, 1) == 0);
    CHECK(m.tabs.t[0] && m.tabs.t[1]);
    check_segments();
    check_tips(1);
}

static void test_rigid(void)
{
    const char *sets[] = {"drive.cycles=1", "anchors.0.model=\"rigid\"",
                          "anchors.1.model=\"rigid\""};
    CHECK(run(sets, 3) == 0);
    CHECK(!m.tabs.t[0] && !m.tabs.t[1]);
    check_segments();
    check_tips(0);
}

/* frames: at most 1 / KC_REPLAY_FPS + one coarse step apart outside the jumps, every jump step at
 * least KC_REPLAY_SNAP_DT apart, the first and the last step */
static void test_thinning(void)
{
    const char *sets[] = {"drive.cycles=2"};
    CHECK(run(sets, 1) == 0);
    long jump = 0;
    double gap_max = 0.0, gap_min = INFINITY;
    for (long k = 1; k < rp.n; k++) {
        double dt = rp.f[k].t - rp.f[k - 1].t;
        int j = rp.f[k].phase & 1;
        jump += j;
        if (!j && !(rp.f[k - 1].phase & 1) && k + 1 < rp.n)
            gap_max = fmax(gap_max, dt);
        gap_min = fmin(gap_min, dt);
    }
    double T = rp.f[rp.n - 1].t - rp.f[0].t;
    printf("  %ld frames over %.3f s (%ld in jumps), largest gap outside them %.4f s\n", rp.n, T,
           jump, gap_max);
    CHECK(gap_max <= 1.0 / KC_REPLAY_FPS + sc.def.drive_dt_max + 1e-9);
    CHECK(gap_min > 0.0);
    CHECK(jump >= 4 * 5); /* 2 cycles x 2 jumps, each drawn by several frames */
    CHECK(rp.n < (long)(1.05 * T * KC_REPLAY_FPS) + jump + 10);
    CHECK_NEAR(rp.f[rp.n - 1].t, res.cycle[0].time + res.cycle[1].time, 1e-9);
    CHECK(kc_replay_find(&rp, -1.0) == 0);
    CHECK(kc_replay_find(&rp, 1e9) == rp.n - 1);
    long q = kc_replay_find(&rp, 1.0);
    CHECK(rp.f[q].t <= 1.0 && rp.f[q + 1].t > 1.0);
}

static void tear_down(void)
{
    kc_replay_free(&rp);
    kc_replay_model_free(&m);
    kc_run_free(&res);
}

static const check_case cases[] = {CHECK_CASE(test_elastic), CHECK_CASE(test_rigid),
                                   CHECK_CASE(test_thinning)};

int main(int argc, char **argv)
{
    return check_run(argc, argv, cases, CHECK_COUNT(cases), NULL, tear_down);
}
