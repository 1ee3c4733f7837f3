#include "model/anchor.h"

#include <math.h>
#include <gsl/gsl_math.h> /* M_PI */

#include "model/roots.h"

/* The design bend (kc_anchor_design) by Brent to 1e-15 rad (the rounding of angles of order
 * 1 rad); 200 iterations only stop a bracket that never closes. */
static const kc_root_tol design_root_tol = {1e-15, 0.0, 200};

static void sub(const double *a, const double *b, double *r)
{
    for (int i = 0; i < 3; i++)
        r[i] = a[i] - b[i];
}

static double dot(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross(const double *a, const double *b, double *r)
{
    r[0] = a[1] * b[2] - a[2] * b[1];
    r[1] = a[2] * b[0] - a[0] * b[2];
    r[2] = a[0] * b[1] - a[1] * b[0];
}

static void unit(double *a)
{
    double n = sqrt(dot(a, a));
    for (int i = 0; i < 3; i++)
        a[i] /= n;
}

void kc_segment_vertex(const kc_segment *s, int top, int j, double l, double v[3])
{
    double rot = top ? kc_alpha_at_length(s, l) : 0.0, z = top ? l : 0.0;
    double ang = 2.0 * M_PI * j / s->p.N + rot;
    v[0] = s->R * cos(ang);
    v[1] = s->R * sin(ang);
    v[2] = z;
}

/* The bend-free part of the frame: M, e as kc_anchor_frame, u the facet's direction away
 * from its apex (normal to the hinge), m = e x u turned to the sheet's side; the bend turns
 * the sheet from u towards m (anchor_sheet). */
static void anchor_hinge(const kc_segment *s, const kc_anchor_params *a, int k, double l,
                         double M[3], double e[3], double u[3], double m[3])
{
    int N = s->p.N, j = a->count > 0 ? k * N / a->count : 0;
    double E0[3], E1[3], A[3];
    if (a->top) { /* facet (B_j, T_j, T_j+1) */
        kc_segment_vertex(s, 1, j, l, E0);
        kc_segment_vertex(s, 1, j + 1, l, E1);
        kc_segment_vertex(s, 0, j, l, A);
    } else { /* facet (B_j, B_j+1, T_j+1) */
        kc_segment_vertex(s, 0, j, l, E0);
        kc_segment_vertex(s, 0, j + 1, l, E1);
        kc_segment_vertex(s, 1, j + 1, l, A);
    }
    double MA[3];
    sub(E1, E0, e);
    unit(e);
    for (int i = 0; i < 3; i++)
        M[i] = 0.5 * (E0[i] + E1[i]);
    sub(M, A, MA); /* away from the apex */
    double pe = dot(MA, e);
    for (int i = 0; i < 3; i++)
        u[i] = MA[i] - pe * e[i];
    unit(u);
    cross(e, u, m);
    if (m[2] * (a->top ? 1.0 : -1.0) < 0.0)
        for (int i = 0; i < 3; i++)
            m[i] = -m[i];
}

/* The sheet's direction sd at the bend and the foam's normal nd. */
static void anchor_sheet(double bend, const double e[3], const double u[3], const double m[3],
                         double sd[3], double nd[3])
{
    for (int i = 0; i < 3; i++)
        sd[i] = cos(bend) * u[i] + sin(bend) * m[i];
    cross(e, sd, nd);
}

void kc_anchor_frame(const kc_segment *s, const kc_anchor_params *a, int k, double l,
                     double M[3], double e[3], double sd[3], double nd[3])
{
    double u[3], m[3];
    anchor_hinge(s, a, k, l, M, e, u, m);
    anchor_sheet(a->bend, e, u, m, sd, nd);
}

/* The foam's corner c (0..3) along the hinge direction: its distance along the sheet and
 * along nd. */
static void foam_corner(const kc_anchor_params *a, int c, double *along, double *normal)
{
    *along = a->sheet_length + ((c & 1) ? a->foam_length : 0.0);
    *normal = ((c & 2) ? 0.5 : -0.5) * a->foam_thick;
}

/* The radius of the outermost of corner edge c's two ends (+-W/2 along e). */
static double corner_radius(const kc_anchor_params *a, const double M[3], const double e[3],
                            const double sd[3], const double nd[3], int c)
{
    double along, normal, rmax = 0.0;
    foam_corner(a, c, &along, &normal);
    for (int side = -1; side <= 1; side += 2) {
        double p[3];
        for (int i = 0; i < 3; i++)
            p[i] = M[i] + along * sd[i] + side * 0.5 * a->foam_width * e[i] + normal * nd[i];
        rmax = fmax(rmax, hypot(p[0], p[1]));
    }
    return rmax;
}

void kc_anchor_tip_at(const kc_segment *s, const kc_anchor_params *a, int k, double l,
                      kc_anchor_tip *tip)
{
    double M[3], e[3], sd[3], nd[3];
    kc_anchor_frame(s, a, k, l, M, e, sd, nd);
    /* the foam's 4 edges along the hinge direction, each a pair of corners (+-W/2); the
     * outermost corner sets the radius, the middle of its edge the tip's position (a
     * corner alone would flip between the two ends of a nearly axial edge) */
    tip->radius = -1.0;
    for (int c = 0; c < 4; c++) {
        double along, normal, mid[3], rmax = corner_radius(a, M, e, sd, nd, c);
        foam_corner(a, c, &along, &normal);
        for (int i = 0; i < 3; i++)
            mid[i] = M[i] + along * sd[i] + normal * nd[i];
        if (rmax > tip->radius) {
            double rm = hypot(mid[0], mid[1]);
            tip->radius = rmax;
            tip->z = mid[2];
            tip->angle = atan2(mid[1], mid[0]);
            tip->pos[0] = mid[0] * rmax / rm;
            tip->pos[1] = mid[1] * rmax / rm;
            tip->pos[2] = mid[2];
        }
    }
}

double kc_anchor_radius(const kc_segment *s, const kc_anchor_params *a, double l)
{
    if (a->count <= 0)
        return 0.0;
    kc_anchor_tip t;
    kc_anchor_tip_at(s, a, 0, l, &t);
    return t.radius;
}

/* The design's function of the bend: kc_anchor_radius at the cut-off minus the target, with
 * the hinge's frame (which the bend does not change) computed once. */
typedef struct {
    const kc_anchor_params *a;
    double M[3], e[3], u[3], m[3];
    double target;
} design_ctx;

static double design_fn(double bend, void *v)
{
    design_ctx *d = v;
    double sd[3], nd[3], r = -1.0;
    anchor_sheet(bend, d->e, d->u, d->m, sd, nd);
    for (int c = 0; c < 4; c++)
        r = fmax(r, corner_radius(d->a, d->M, d->e, sd, nd, c));
    return r - d->target;
}

int kc_anchor_design(const kc_segment *s, const kc_anchor_params *a, double cutoff,
                     double pipe_radius, double *bend)
{
    kc_anchor_params one = *a;
    one.count = a->count > 0 ? a->count : 1;
    design_ctx d = {.a = &one, .target = pipe_radius};
    anchor_hinge(s, &one, 0, cutoff, d.M, d.e, d.u, d.m);
    const int M = 180;
    double lo = -M_PI / 2, f0 = design_fn(lo, &d);
    /* scan for the first crossing (the radius need not be monotonic in the bend) */
    for (int k = 1; k <= M; k++) {
        double b = -M_PI / 2 + M_PI * k / M, f1 = design_fn(b, &d);
        if ((f0 < 0.0) != (f1 < 0.0)) {
            double x = kc_root_brent(design_fn, &d, lo, f0, b, f1, &design_root_tol);
            *bend = isnan(x) ? 0.5 * (lo + b) : x;
            return KC_OK;
        }
        lo = b;
        f0 = f1;
    }
    return KC_EDOM;
}

int kc_anchor_design_preload(const kc_segment *s, const kc_anchor_params *a, double cutoff,
                             double pipe_radius, double preload, double *bend)
{
    if (!isfinite(preload) || !(pipe_radius + preload > 0.0))
        return KC_EDOM;
    return kc_anchor_design(s, a, cutoff, pipe_radius + preload, bend);
}
