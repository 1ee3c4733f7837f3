/* Elastic anchors: a bending connector sheet and a compressing foam cube that the pipe wall
 * stops (issue 10, item 1; the rigid kinematics are model/anchor.h). Pure mathematics: the
 * equilibrium of one anchor tip against the wall at a given segment length, its stored
 * energy U(l) and the generalized force dU/dl and stiffness d2U/dl2 on the segment's length.
 * Lengths mm, angles rad, forces N, moduli MPa (= N/mm^2), energies N mm.
 *
 * Mechanical assumptions (ours, in one place; the geometry is anchor.h's):
 *  - Bending plane. The hinge edge E is a chord of an end polygon, so the plane normal to E
 *    through its midpoint M contains the segment axis: it is the meridional plane at M's
 *    angle. The sheet (its centre line) and the foam's mid-width section stay in that plane.
 *    In-plane coordinates: X = distance from the axis along M's radial direction, Y = z (the
 *    segment frame's axial coordinate). M is at X = R cos(pi/N) for every length.
 *  - Wall. The pipe r = R_p cuts that plane in two lines; the foam's outer face, W_f wide
 *    across the plane, first touches the cylinder with its two lateral corners, when its
 *    mid-width line reaches X_w = sqrt(R_p^2 - W_f^2/4). The model's wall is the line
 *    X = X_w (the chord plane through the corners): contact onset is then exactly the rigid
 *    model's (kc_anchor_radius = R_p). Across the width the true wall lies outside that
 *    line by the sagitta sqrt(R_p^2 - w^2) - X_w: at most 0.596 mm at the face's centre line
 *    and 0.40 mm on average for R_p = 47.5, W_f = 15 (the prototype), so the model
 *    overstates the foam's compression by about 0.4 mm once the whole width is pressed,
 *    a few per cent of the interference the sheet absorbs (README: error estimate).
 *  - Sheet. An inextensible Euler-Bernoulli strip of length L_s, bending stiffness
 *    EI = E_s w_s t_s^3 / 12 (beam value; a 15 x 15 mm plate is up to 1/(1 - nu^2) ~ 1.15
 *    stiffer through anticlastic restraint, inside the uncertainty of E_s), clamped at M
 *    along the designed direction s = cos(beta) u + sin(beta) m (anchor.h), which moves with
 *    the facet as l changes. Large deflection: a discrete chain (Hencky chain, midpoint
 *    rule) of `links` rotational springs EI/h, h = L_s/links, at arc lengths (i - 1/2) h,
 *    joined by links of length h and two half links at the ends; it converges to the planar
 *    elastica as O(h^2) (tests/test_elastic.c checks it against a shooting solution).
 *  - Foam. The cube (L_f along the tip tangent from the sheet tip, T_f across it, centred on
 *    the sheet line as in anchor.c) is rigid in bending and rides on the sheet tip. Its long
 *    face on the wall side (the face whose normal points away from the axis while the sheet
 *    points to its outer axial side: bottom edge -z, top edge +z; at the designed cut-off it
 *    is the face lying on the wall) compresses as a Winkler layer: each strip of the face,
 *    pressed by d (mm, depth of the undeformed face beyond the wall line, along the wall
 *    normal) carries the stress sigma = E_f e / (1 - e), e = d / T_f: linear (E_f) for small
 *    strain, stiffening without bound towards full compression; the energy per unit area
 *    E_f T_f (-e - ln(1 - e)) is finite for d < T_f and infinite at d = T_f, so the foam's
 *    compression never reaches T_f. A face parallel to the wall has the small-strain
 *    stiffness k_f = E_f W_f L_f / T_f (N/mm); a tilted face touches first with its corner
 *    and stiffens as its contact length grows. The foam's end faces are not contact faces
 *    (a face tilted by more than about 60 deg from the wall is outside this model).
 *  - Contact is frictionless for this equilibrium (the wall's force is along -X; friction
 *    is the ODE world's). The contact point is the resultant of the foam pressure, put on
 *    the wall: its z and angle in the segment frame and radius R_p.
 *  - Energy and its derivatives. U(l) is the minimum over the sheet's shapes of bending +
 *    foam energy. The length enters only through the clamp's direction psi_0(l) (the clamp
 *    point's X is fixed and its axial motion does no work on a frictionless wall), so
 *    dU/dl = (dU/dpsi_0) psi_0'(l) by the envelope theorem, and d2U/dl2 follows from the
 *    Hessian (Schur complement). U = dU/dl = 0 at contact onset (U is C1 there). A face
 *    that meets the wall tilted (the prototype's, by about 10 deg) enters with its corner:
 *    U grows as gap^3 and the stiffness rises from 0 (U is C2); only a face parallel to
 *    the wall makes the stiffness jump at onset, like a stop engaging. dU/dl < 0: a pressed
 *    anchor pushes its segment longer.
 *  - Out of the model: the sheet itself is not a contact body (sheet_radius > R_p flags a
 *    sheet through the wall; the prototype's sheets stay below 42.6 mm in a 47.5 mm pipe);
 *    a sheet so stiff that it crushes the foam beyond double precision (E_s > ~1e7 MPa with
 *    more interference than foam) gives KC_ENOCONV.
 *  - Solver: Newton on the link angles from the least-energy circular arc, with
 *    backtracking that keeps every foam strain below 1; about 5 us per tip state (8
 *    springs), 3 us with a warm start. Stack: about 5 kB per call (the Newton workspace,
 *    ~2 kB for 8 springs, is allocated).
 *  - All anchors of a segment are alike by symmetry: the segment's energy is count times
 *    one tip's (kc_elastic_energy). */
#ifndef KC_ELASTIC_H
#define KC_ELASTIC_H

#include "model/anchor.h"

#define KC_ELASTIC_MAX_LINKS 64

/* Defaults, with their sources (README, issue 10):
 *  - sheet modulus, MPa: a PET sheet, 2.8-4.1 GPa (Callister, Materials Science and
 *    Engineering, table B.2; polypropylene 1.1-1.6 GPa, polystyrene 2.3-3.3 GPa);
 *  - sheet thickness, mm: table 3;
 *  - foam modulus, MPa: flexible polyurethane foam of about 30 kg/m^3, open cells:
 *    E = E_s (rho / rho_s)^2 = 45 MPa x (30 / 1200)^2 = 0.028 MPa (Gibson & Ashby, Cellular
 *    Solids, 2nd ed., ch. 5);
 *  - chain springs: the normal force within 0.06 % of the elastica for the prototype. */
#define KC_ELASTIC_SHEET_MODULUS 3000.0
#define KC_ELASTIC_SHEET_THICKNESS 0.5
#define KC_ELASTIC_FOAM_MODULUS 0.03
#define KC_ELASTIC_LINKS 8

typedef struct {
    double sheet_modulus;   /* MPa, Young's modulus E_s of the connector sheet, > 0 */
    double sheet_thickness; /* mm, t_s (table 3: 0.5), > 0 */
    double sheet_width;     /* mm, w_s along the hinge edge; 0 = the foam width (table 3: 15) */
    double foam_modulus;    /* MPa, small-strain Young's modulus E_f of the foam, > 0 */
    int links;              /* springs of the discrete chain, 4..KC_ELASTIC_MAX_LINKS */
} kc_elastic_params;

typedef struct {
    int touching;            /* 1 when the free anchor reaches past the wall line */
    double z, angle, radius; /* contact point: mm, rad in the segment frame; mm (= R_p) */
    double normal;           /* N, normal force of the wall on the tip (>= 0) */
    double deflection;       /* mm, distance of the sheet tip from its free position */
    double tip_rotation;     /* rad, rotation of the sheet tip (and foam) from the free shape */
    double foam_compression; /* mm, largest compression of the foam face, < foam_thick */
    double contact_length;   /* mm, length of the foam face pressed on the wall (<= L_f) */
    double free_gap;         /* mm, how far the free face reaches past the wall line (> 0:
                                touching); the rigid interference is kc_anchor_radius - R_p */
    double energy;           /* N mm, stored: sheet bending + foam */
    double force;            /* N, dU/dl: generalized force on the segment's length */
    double stiffness;        /* N/mm, d2U/dl2 */
    double sheet_tip[2];     /* mm, deformed sheet tip in the bending plane (X, Y = z) */
    double sheet_radius;     /* mm, largest distance of the deformed sheet (its chain joints,
                                at the sheet's lateral edges) from the axis */
    int iterations;          /* Newton iterations used */
} kc_elastic_tip;

/* The defaults above (sheet_width 0: the foam width). */
kc_elastic_params kc_elastic_defaults(void);

/* KC_OK, or KC_EDOM with *bad naming the offending field ("sheet_modulus", ...,
 * "pipe_radius": it must exceed half the foam width and keep the hinge inside the wall). */
int kc_elastic_check(const kc_segment *s, const kc_anchor_params *a, const kc_elastic_params *e,
                     double pipe_radius, const char **bad);

/* Bending stiffness EI (N mm^2) and the foam's flat-face stiffness k_f (N/mm). */
double kc_elastic_sheet_EI(const kc_anchor_params *a, const kc_elastic_params *e);
double kc_elastic_foam_stiffness(const kc_anchor_params *a, const kc_elastic_params *e);

/* The clamp direction psi_0 (rad, angle of the sheet's free direction in the bending plane
 * from the outward radial direction towards +z) at length l, with its first and second
 * derivatives in l (1/mm, 1/mm^2; either pointer may be NULL). */
double kc_elastic_clamp_angle(const kc_segment *s, const kc_anchor_params *a, double l, double *d1,
                              double *d2);

/* Free gap (mm): how far the free (undeformed) foam face reaches past the wall line at
 * length l (> 0: touching), and its derivative in l (NULL allowed). Piecewise smooth (the
 * larger of the face's two ends). Onset and release are its zeros. */
double kc_elastic_free_gap(const kc_segment *s, const kc_anchor_params *a, double l,
                           double pipe_radius, double *d1);

/* Contact onset/release lengths in [lo, hi] (mm): the zeros of the free gap, ascending, at
 * most max of them, to 1e-12 mm; *n gets their number. KC_EDOM for a bad interval. */
int kc_elastic_onset(const kc_segment *s, const kc_anchor_params *a, double pipe_radius, double lo,
                     double hi, double *l_on, int max, int *n);

/* Equilibrium of tip k (0..count-1) of segment s at length l (mm) against the pipe. Not
 * touching: every force, energy and deflection is 0 and the contact point is the free
 * tip's (anchor.c). KC_OK, KC_EDOM (bad parameters, see kc_elastic_check) or KC_ENOCONV. */
int kc_elastic_tip_at(const kc_segment *s, const kc_anchor_params *a, const kc_elastic_params *e,
                      int k, double l, double pipe_radius, kc_elastic_tip *out);

/* The same with a warm start (optional, NULL = kc_elastic_tip_at): the shape of the previous
 * call on this cache, turned with the clamp, when it is feasible; else the cold start. The
 * result does not depend on the cache beyond the solver's tolerance (1e-12 rad). Zero-
 * initialise a cache before its first use; one cache per tip and thread. */
typedef struct {
    int n;                                /* links of the stored shape, 0 = empty */
    double rel[KC_ELASTIC_MAX_LINKS + 1]; /* rad, link angles minus the clamp angle */
    /* the table build's solves (which compute the shape's sensitivity) also keep its slope:
     * their next start is rel + drel (l' - l), closer by the step squared */
    int slope;                             /* 1: drel and l below are set */
    double l;                              /* mm, where rel was solved */
    double drel[KC_ELASTIC_MAX_LINKS + 1]; /* rad/mm, d rel / dl there */
} kc_elastic_warm;
int kc_elastic_tip_warm(const kc_segment *s, const kc_anchor_params *a, const kc_elastic_params *e,
                        int k, double l, double pipe_radius, kc_elastic_warm *warm,
                        kc_elastic_tip *out);

/* The segment's anchors together: U (N mm), dU/dl (N), d2U/dl2 (N/mm) = count x one tip's
 * (any pointer may be NULL). No anchors (count 0): all 0. */
int kc_elastic_energy(const kc_segment *s, const kc_anchor_params *a, const kc_elastic_params *e,
                      double l, double pipe_radius, double *U, double *dU, double *d2U);

/* ---- a precomputed table of one segment's anchor state over its length ----------------
 * kc_elastic_tip_at costs about 5 us (3 us warm); the equilibrium-path solver and the
 * crawl's kinematics need the state at many lengths of one design. The table, built once
 * per design (segment, anchors, elastic parameters, pipe), answers in well under 0.1 us.
 * Method:
 *  - Breakpoints: the stops lo, hi and the contact onsets/releases between them
 *    (kc_elastic_onset). Between two breakpoints the anchor touches everywhere or nowhere
 *    (the free gap at the middle decides). Outside contact: U = dU = d2U = 0 and the tip
 *    state is the free tip's, computed directly (kc_elastic_tip_at, cheap without contact).
 *  - Inside a contact interval: nodes where the model is solved (warm starts from the
 *    neighbouring node), with U, U', U'' (the model's envelope-theorem force and Schur-
 *    complement stiffness) and every other field f with its derivative f' (from the shape's
 *    sensitivity dth/dl = -H^-1 (d grad/d psi0) psi0'). Between nodes: U is the quintic
 *    Hermite interpolant of (U, U', U'') at both ends, dU and d2U are its derivatives, so
 *    the table's force is exactly dU/dl of the table's energy and its stiffness exactly
 *    dforce/dl (the chain solver's exact folds need that); the other fields are cubic
 *    Hermite interpolants of (f, f'). U is C2 across nodes (equal U, U', U'' at a node from
 *    both sides up to rounding) and C1 at onsets (U = U' = 0 there; U'' from the model,
 *    which is 0 for a tilted face).
 *  - Node placement: a uniform pass (at most KC_ELASTIC_TABLE_COARSE mm apart, warm starts
 *    along it), then recursive bisection: a panel is split while its interpolants miss the
 *    model at the panel's midpoint by more than 1e-9 max|U|, 1e-8 max|dU|, 1e-5 max|d2U|,
 *    3e-6 max normal, 3e-6 mm (z, deflection, foam compression, sheet tip) or 3e-6 rad (tip
 *    rotation) (max: over the interval's coarse nodes); the midpoint becomes a node either
 *    way (so the final error is well below these). Panels stop at 1e-4 mm (1e-7 mm next to
 *    an onset, where the state changes on a scale of ~0.01 mm: U ~ gap^3 only very close,
 *    then the sheet takes over); below that the model's own rounding (its solver stops at
 *    1e-12 rad) would drive the bisection. The nodes grade towards the onsets (spacing
 *    ~0.5 mm far from them, ~1e-3 mm next to them).
 *  - Onset nodes: U = U' = 0 exactly; the fields are the model's at 1e-6 mm inside contact
 *    carried to the onset by their derivatives (closer, the face strain ~1e-11 is below the
 *    solver's resolution and the derivatives of z and the contact length are wrong), U''
 *    the model's at 1e-9 mm inside.
 *  - Kinks: where the face's far end reaches the wall (the whole face pressed: the foam
 *    energy's third derivative jumps, the contact length kinks) or the face turns parallel
 *    to it (the compression's argmax switches), the bisection closes in to 1e-9 mm.
 *  - Measured (tests/test_elastic_table.c: the prototype's two segments, elastic defaults,
 *    5000 random lengths in [lo, hi] each and 1000 within 1e-9..1e-2 mm of each onset),
 *    largest |table - model| over both: U 1.7e-11 N mm (of 28), dU 1.2e-10 N (of 1.84),
 *    d2U 2.9e-8 N/mm (of 0.112) (segment values, count x tip), normal 8e-9 N (of 1.03),
 *    z 2.0e-7 mm, foam compression 8.7e-8 mm, deflection 3.5e-8 mm, tip rotation 4e-9 rad,
 *    contact length 5.1e-7 mm, sheet tip 3.2e-8 mm, angle exact (computed). A design
 *    whose whole face is pressed at short lengths (3 mm preload): the same. Across nodes U
 *    jumps by < 1e-14 N mm, dU < 1e-15 N, d2U < 1e-9 N/mm (rounding). Nodes: 110 (I) + 76
 *    (II), 184 model solves for both; build 0.84 ms best of 10 on a machine loaded 9x on
 *    2 cores (where one warm model solve took 5 us, 3 us unloaded: ~0.5 ms unloaded),
 *    11.4 M instructions (callgrind); energy 27 ns (119 instructions), tip in contact
 *    84 ns (283 instructions); tests/bench_table.
 *  - The table is read-only after the build (several threads may read one table) and holds
 *    no pointers: copy it freely. It is large (KC_ELASTIC_TABLE_NODES nodes: 388 kB): keep
 *    it off small stacks (static, heap, or inside a heap-allocated design). */
#define KC_ELASTIC_TABLE_NODES 1024  /* nodes per table */
#define KC_ELASTIC_TABLE_COARSE 1.0  /* mm, largest node spacing */
#define KC_ELASTIC_TABLE_BUCKETS 256 /* uniform index over [lo, hi] for the panel search */
#define KC_ELASTIC_TABLE_ONSETS 16   /* contact onsets/releases kept (kc_elastic_onset's max) */
/* cubic fields: z, normal, deflection, tip_rotation, foam_compression, contact_length,
 * sheet_tip[2], sheet_radius, free_gap */
#define KC_ELASTIC_TABLE_FIELDS 10

typedef struct kc_elastic_table {
    /* the scalars first, the node arrays last: a build writes only the pages it fills */
    kc_segment s;
    kc_anchor_params a;
    kc_elastic_params e;
    double pipe_radius, lo, hi; /* mm */
    double angle0;              /* rad, tip 0's hinge angle (bottom edge: its contact angle) */
    int n;                      /* nodes */
    int fields;                 /* 1: f holds the fields (kc_elastic_table_build); 0: energy
                                   only (kc_elastic_table_build_energy) */
    int n_onsets;               /* the build's kc_elastic_onset over [lo, hi] */
    double onsets[KC_ELASTIC_TABLE_ONSETS];   /* mm, ascending */
    int evaluations;                          /* model solves used by the build */
    double relax;                             /* tolerances used: the ones above times this
                                                 (1; 1e2 or 1e4 for a design the model
                                                 resolves coarsely, e.g. a limp sheet) */
    double bscale;                            /* 1/mm, buckets per mm */
    int bucket[KC_ELASTIC_TABLE_BUCKETS + 1]; /* first panel of each bucket of [lo, hi] */
    double l[KC_ELASTIC_TABLE_NODES];              /* mm, ascending; l[0] = lo, l[n-1] = hi */
    unsigned char contact[KC_ELASTIC_TABLE_NODES]; /* panel [l[i], l[i+1]] touches */
    double u[KC_ELASTIC_TABLE_NODES][6]; /* one tip's U on the panel: sum c_k (l - l_i)^k */
    double f[KC_ELASTIC_TABLE_NODES][KC_ELASTIC_TABLE_FIELDS][4]; /* cubic fields, the same */
} kc_elastic_table;

/* Build the table of segment s's anchors over [lo, hi] (mm; inside [l_geo_min, l_geo_max]).
 * KC_OK; KC_EDOM (bad parameters as kc_elastic_check, or a bad interval); KC_ENOCONV (the
 * model did not converge at a node); KC_ENOMEM when the nodes exceed KC_ELASTIC_TABLE_NODES
 * (a contact range too long for the capacity: not for designs within the schema's ranges).
 * On error the table is empty (every evaluation returns KC_EDOM). */
int kc_elastic_table_build(kc_elastic_table *t, const kc_segment *s, const kc_anchor_params *a,
                           const kc_elastic_params *e, double pipe_radius, double lo, double hi);

/* The same table without the fields (f is not written): the same nodes, energy, force and
 * stiffness, bit for bit (the fields are computed for the refinement either way), for callers
 * that read only those (the equilibrium paths: `crawl path`); about half the pages a full
 * table writes (each page a fault at start-up; README "Start-up time"). kc_elastic_table_tip
 * on it solves the model at l (kc_elastic_tip_at). */
int kc_elastic_table_build_energy(kc_elastic_table *t, const kc_segment *s,
                                  const kc_anchor_params *a, const kc_elastic_params *e,
                                  double pipe_radius, double lo, double hi);

/* The contact onsets/releases in [lo, hi] as kc_elastic_onset(s, a, pipe_radius, lo, hi,
 * l_on, max, n) gives them (the build found them: at most KC_ELASTIC_TABLE_ONSETS). KC_OK;
 * KC_EDOM (n = 0) for a table that was not built. */
int kc_elastic_table_onsets(const kc_elastic_table *t, double *l_on, int max, int *n);

/* U (N mm), dU/dl (N), d2U/dl2 (N/mm) of the segment's anchors together (count x one tip),
 * as kc_elastic_energy (any pointer may be NULL). KC_EDOM (all 0) outside [lo, hi]. */
int kc_elastic_table_energy(const kc_elastic_table *t, double l, double *U, double *dU,
                            double *d2U);

/* The same as a load callback of the equilibrium-path solver's shape
 * (int fn(const void *ctx, double l, double *U, double *dU, double *d2U)): ctx is a
 * const kc_elastic_table *. */
int kc_elastic_table_load(const void *ctx, double l, double *U, double *dU, double *d2U);

/* Tip 0's state as kc_elastic_tip_at: touching, z, angle, radius, normal, deflection,
 * tip_rotation, foam_compression, contact_length, free_gap, energy, force, stiffness,
 * sheet_tip, sheet_radius (iterations 0). Other tips: the angle turns by 2 pi k / count.
 * KC_EDOM outside [lo, hi]. A table without fields (_build_energy): kc_elastic_tip_at. */
int kc_elastic_table_tip(const kc_elastic_table *t, double l, kc_elastic_tip *out);

/* Nothing to release (fixed capacity); kept so that callers need not know. */
void kc_elastic_table_free(kc_elastic_table *t);

#endif
