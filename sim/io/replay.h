/* The 3D replay of a run (`crawl run --animate FILE.html|FILE.glb|FILE.gltf`, and the still
 * `--frame T --plot FILE`): frames collected from the engine's steps (kc_observer), the
 * robot's geometry at each frame from the model (model/anchor.h, model/elastic.h), and the
 * writers. Units: mm, s, rad.
 *
 * World frame: x along the pipe axis (tail to head), y up (gravity is -y on a level pipe),
 * z = x cross y; a point of segment i's own frame (model/anchor.h: z its axis, bottom
 * polygon at z = 0) at (p_x, p_y, p_z) is at axial tail + X_i + p_z, turned by the plate's
 * world angle theta + shape.plate_angle[i] about the axis (X_i = sum of the lengths before
 * segment i). The robot's tilt off the axis (engine "ode", free body) is not drawn. */
#ifndef KC_REPLAY_H
#define KC_REPLAY_H

#include <stdio.h>

#include "sim/engine/anchors.h"
#include "sim/engine/engine.h"
#include "sim/io/output.h"

#define KC_REPLAY_FPS 25.0      /* frames per simulated second, outside the jumps */
#define KC_REPLAY_SNAP_DT 2e-3  /* s, smallest spacing of the frames kept in the jumps */
#define KC_REPLAY_SHEET 5       /* points drawn along each connector sheet */
#define KC_REPLAY_MAX_N 64      /* polygon sides (the schema's limit of segments.*.N) */
#define KC_REPLAY_HTML_UNIT 0.1 /* mm: the page's points are integers of this (frame "p") */

/* Contact states of a tip (colours of the replay) */
enum { KC_TIP_FREE, KC_TIP_STICK, KC_TIP_SLIDE };

/* One frame: the step's state, as the engine reported it. */
typedef struct {
    double t;                          /* s */
    int phase, cycle;                  /* 0..3 (I..IV), 0-based */
    double tail, head, theta;          /* mm, mm, rad */
    double l[KC_CHAIN_MAX];            /* mm, segment lengths */
    double plate_angle[KC_MAX_PLATES]; /* rad, the plates' world turn about the axis */
    int state[KC_CHAIN_MAX];           /* per segment: KC_TIP_FREE, _STICK, _SLIDE */
} kc_replay_frame;

/* The frames of a run, thinned: the first step at or after each multiple of 1 / KC_REPLAY_FPS s
 * of simulated time (so frames are at most 1 / KC_REPLAY_FPS + drive.dt_max apart), every step of
 * a jump (phases II and IV) at least KC_REPLAY_SNAP_DT apart, the first and last step and
 * every phase change. */
typedef struct {
    long n, cap;
    kc_replay_frame *f;
    int n_segments;
    double t_next;           /* s, private: when the next frame is due */
    int last_phase;          /* private */
    kc_replay_frame pending; /* private: the last step seen, kept at the end */
    int has_pending;
} kc_replay;
/* The observer filling rp (zeroed first); KC_ENOMEM stops the run. */
kc_observer kc_replay_collect(kc_replay *rp);
/* Close the collection: keep the run's last step. */
int kc_replay_finish(kc_replay *rp);
void kc_replay_free(kc_replay *rp);
/* The index of the frame at time t (s): the last one at or before t (0 before the first). */
long kc_replay_find(const kc_replay *rp, double t);

/* The robot as the run built it: segments, anchors with the bends the run used (r->bend),
 * the elastic anchors' tables. */
typedef struct {
    int n;
    kc_segment seg[KC_CHAIN_MAX];
    kc_anchor_params anc[KC_CHAIN_MAX];
    kc_anchor_tables tabs;
    double pipe_radius; /* mm, NAN: no pipe */
    int n_tips;         /* anchors of all segments, in segment order */
    int tip_seg[KC_MAX_TIPS], tip_k[KC_MAX_TIPS];
} kc_replay_model;
int kc_replay_model_init(kc_replay_model *m, const kc_def *d, const kc_run_result *r,
                         kc_error *err);
void kc_replay_model_free(kc_replay_model *m);

/* The geometry of one frame, world frame (mm). */
typedef struct {
    double v[KC_CHAIN_MAX][2][KC_REPLAY_MAX_N][3]; /* bottom (0), top (1) polygon vertices */
    double sheet[KC_MAX_TIPS][KC_REPLAY_SHEET][3]; /* along each sheet, hinge to tip */
    double foam[KC_MAX_TIPS][8][3];  /* foam corners: bit 0 far end, bit 1 +normal, bit 2 +e */
    double tip[KC_MAX_TIPS][3];      /* contact point (rigid: the tip of anchor.h; elastic:
                                        the wall's resultant, model/elastic.h) */
    double tip_radius[KC_MAX_TIPS];  /* mm, the rigid tip's radius; elastic: the pipe's
                                        while touching, else the free tip's */
    double compression[KC_MAX_TIPS]; /* mm, the elastic foam's compression (rigid: 0) */
} kc_replay_geom;
/* KC_OK, or the elastic table's status. */
int kc_replay_geometry(const kc_replay_model *m, const kc_replay_frame *f, kc_replay_geom *g);

/* Vertex index of a frame's point list (the layout of the HTML's and glTF's frames):
 * per segment its 2 N polygon vertices, then per tip its KC_REPLAY_SHEET sheet points, its 8
 * foam corners and its contact point. */
int kc_replay_n_points(const kc_replay_model *m);
void kc_replay_points(const kc_replay_model *m, const kc_replay_geom *g, double (*p)[3]);

/* The outputs. The HTML page: self-contained (three.js and the viewer inlined), the frames
 * as JSON. glTF 2.0 (binary .glb, or .gltf with the buffer inlined as a data URI): one mesh
 * whose morph targets are the frames, its weights animated. The still: the 3D view at frame
 * f drawn by PLplot (painter's algorithm), to a PNG or SVG file named path. KC_OK, KC_EIO,
 * KC_ENOMEM, with a message in err. */
int kc_replay_write_html(FILE *out, const kc_replay_model *m, const kc_replay *rp,
                         const char *title, char *err, size_t n);
int kc_replay_write_gltf(FILE *out, int binary, const kc_replay_model *m, const kc_replay *rp,
                         char *err, size_t n);
int kc_replay_plot(kc_out *out, const kc_replay_model *m, const kc_replay *rp, long frame,
                   char *err, size_t n);

/* The replay output for FILE's extension: KC_REPLAY_HTML (.html, .htm), KC_REPLAY_GLB (.glb),
 * KC_REPLAY_GLTF (.gltf), case-insensitive; else -1 with a message naming the allowed ones. */
enum { KC_REPLAY_HTML, KC_REPLAY_GLB, KC_REPLAY_GLTF };
#define KC_REPLAY_ALLOWED ".html, .htm, .glb, .gltf"
int kc_replay_format(const char *file, char *err, size_t n);
/* After a run that collected rp (kc_replay_collect): the replay of definition d in format fmt
 * to out (title: shown on the page), or the still at time t (s) to a named kc_out (PLplot:
 * kc_replay_plot and kc_replay_still are in sim/io/replay_plot.c, built into the plot module
 * that crawl loads on demand, sim/cli/plot_module.h). */
int kc_replay_save(const kc_def *d, const kc_run_result *r, kc_replay *rp, int fmt, FILE *out,
                   const char *title, char *err, size_t n);
int kc_replay_still(const kc_def *d, const kc_run_result *r, kc_replay *rp, double t, kc_out *out,
                    char *err, size_t n);

#endif
