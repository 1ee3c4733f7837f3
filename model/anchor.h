/* Foldable anchors (paper section 4.1, table 3): kinematics from the 3D Kresling fold.
 *
 * Geometric assumptions (the paper's figure is not available; these are ours, in one place):
 *  - Segment frame: axis z; bottom polygon at z = 0 with vertices B_j at angles 2 pi j / N,
 *    top polygon at z = l rotated by alpha(l): T_j at 2 pi j / N + alpha, both on radius R.
 *  - The triangular facets are (B_j, T_j, T_j+1), with an edge T_j T_j+1 on the top polygon,
 *    and (B_j, B_j+1, T_j+1), with an edge on the bottom polygon (mountain crease B_j T_j,
 *    valley crease B_j T_j+1, as in eqs. 6-7).
 *  - An anchor is a rigid connector sheet hinged on the end-polygon edge E of a facet, centred
 *    on it. In the facet plane let u be the unit vector normal to E pointing away from the
 *    facet's apex, and m the unit vector normal to E and u on the segment's outer axial side
 *    (+z for a top edge, -z for a bottom edge). The sheet points along
 *    s = cos(beta) u + sin(beta) m: the bend angle beta at the hinge is the free mount
 *    parameter (beta = 0: the sheet continues the facet; larger beta folds it back).
 *  - The foam cube continues the sheet beyond its tip: it spans [L_s, L_s + L_f] along s,
 *    [-W_f/2, W_f/2] along E and [-T_f/2, T_f/2] along the sheet normal. The sheet thickness
 *    (0.5 mm) is neglected. Foam and sheet are rigid here; the foam's compliance is the
 *    contact law of the pipe world.
 *  - The anchor radius R_a(l) is the largest distance from the axis over the foam's 8
 *    corners (distance from an axis is convex, so a corner is outermost). The tip, where
 *    the foam meets the wall, is the middle of the foam edge (parallel to the hinge) that
 *    holds that corner, at radius R_a: its axial position z (mm) and angle (rad).
 *  - A segment's anchors sit on the facets j = k N / count (k = 0 .. count-1) of one edge. */
#ifndef KC_ANCHOR_H
#define KC_ANCHOR_H

#include "model/kresling.h"

typedef struct {
    int count;           /* anchors on the segment, 0..N */
    int top;             /* 1: on facets with a top-polygon edge, 0: bottom-polygon edge */
    double sheet_length; /* mm, connector sheet along s (table 3: 15) */
    double foam_length;  /* mm, along s (table 3: 18 for segment I, 15 for II) */
    double foam_width;   /* mm, along the hinge edge (15) */
    double foam_thick;   /* mm, normal to the sheet (10) */
    double bend;         /* rad, bend angle beta at the hinge */
} kc_anchor_params;

typedef struct {
    double radius;  /* mm, distance of the outermost foam corner from the axis */
    double z;       /* mm, its axial position in the segment frame (0 = bottom polygon) */
    double angle;   /* rad, its angular position in the segment frame */
    double pos[3];  /* mm, the corner in the segment frame (x, y, z) */
} kc_anchor_tip;

/* Vertex j of the bottom (top = 0) or top (top = 1) polygon of segment s at length l (mm),
 * in the segment frame. */
void kc_segment_vertex(const kc_segment *s, int top, int j, double l, double v[3]);

/* The frame of anchor k (0..count-1) of segment s at length l (mm), in the segment frame: the
 * hinge's midpoint M (mm), the unit hinge direction e, the sheet direction sd (the bend
 * applied) and the sheet normal nd = e x sd. The sheet spans M + [0, L_s] sd, the foam
 * M + [L_s, L_s + L_f] sd + [-W_f/2, W_f/2] e + [-T_f/2, T_f/2] nd. */
void kc_anchor_frame(const kc_segment *s, const kc_anchor_params *a, int k, double l,
                     double M[3], double e[3], double sd[3], double nd[3]);

/* Tip of anchor k (0..count-1) of segment s at length l (mm). */
void kc_anchor_tip_at(const kc_segment *s, const kc_anchor_params *a, int k, double l,
                      kc_anchor_tip *tip);

/* Effective anchor radius of the segment at length l: the largest over its anchors (mm;
 * all anchors of a segment have the same radius by symmetry). */
double kc_anchor_radius(const kc_segment *s, const kc_anchor_params *a, double l);

/* Anchor designer: the bend angle (rad) for which the foam just touches a pipe of radius
 * pipe_radius (mm) at segment length cutoff (mm). KC_EDOM if no bend angle in
 * [-pi/2, pi/2] reaches the wall (too short) or every one overshoots it (too long). */
int kc_anchor_design(const kc_segment *s, const kc_anchor_params *a, double cutoff,
                     double pipe_radius, double *bend);

/* The designer with a preload: the bend angle (rad) for which the free (rigid) anchor reaches
 * preload (mm) past the wall of a pipe of radius pipe_radius (mm) at the cut-off, i.e.
 * kc_anchor_radius(cutoff) = pipe_radius + preload. preload = 0 is kc_anchor_design (the
 * paper's rule); an elastic anchor (model/elastic.h) then presses the wall at the cut-off.
 * KC_EDOM as kc_anchor_design, or for a non-finite preload or pipe_radius + preload <= 0. */
int kc_anchor_design_preload(const kc_segment *s, const kc_anchor_params *a, double cutoff,
                             double pipe_radius, double preload, double *bend);

#endif
