/* One generalized Kresling segment (paper section 2, equations (1)-(9)).
 *
 * Pure geometry and energy; no state, no allocation. Lengths in mm, angles in rad.
 * Energy: E(l) = 0.5 eps^2 (nondimensional, eq. 9); the segment's strain energy is
 * U = K E with the sheet stiffness K (N mm), so force F = dU/dl (N) and stiffness
 * dF/dl (N/mm). The equilibrium solver minimises sum_i K_i E_i; with equal K (the
 * default) this is the paper's E_t = sum_i E_i (appendix). */
#ifndef KC_KRESLING_H
#define KC_KRESLING_H

#include "model/status.h"

typedef struct {
    int N;         /* polygon sides, >= 3 */
    double P;      /* polygon side length, mm, > 0 */
    double lambda; /* angle ratio, (0, 1]; bistable iff > 0.5 */
    double L0;     /* length at the contracted stable state (0), mm, > 0 */
    double l_min;  /* lower hard stop, mm; NAN selects the default L0 */
    double l_max;  /* upper hard stop, mm; NAN selects the default: geometric maximum */
    double K;      /* sheet stiffness, N mm, > 0 */
} kc_segment_params;

typedef struct {
    kc_segment_params p;
    /* derived geometry, eqs. (1)-(5) */
    double phi;     /* pi/N, rad */
    double gamma;   /* pi/2 - phi, rad */
    double R;       /* circumscribed radius of the end polygon, mm */
    double D_i, B_i;/* valley and mountain crease of the traditional Kresling, mm */
    double D_g, B_g;/* the same for the generalized Kresling, mm */
    double theta_g; /* angle between polygon side and valley crease, rad */
    double alpha0;  /* relative rotation at state (0), rad: 2 lambda gamma */
    double alpha1;  /* relative rotation at state (1), rad: 2 (1 - lambda) gamma */
    double l1;      /* length at state (1), mm (bistable only; else NAN) */
    double l_geo_min, l_geo_max; /* lengths at the ends of the monotonic alpha range, mm */
    double lo, hi;  /* the hard stops in force, mm */
    int bistable;   /* lambda > 0.5 */
    /* inflection points of E(l) strictly inside (lo, hi), ascending: E'' changes sign */
    int n_infl;
    double infl[4];
    double l_top;   /* barrier top: the local maximum of E between the states, mm */
    double barrier; /* E(l_top), nondimensional (the energy barrier, both states at E = 0) */
    /* private */
    double th0;     /* alpha0 + 2 phi */
    double c0, s0h, c0h; /* cos(th0), sin(th0/2), cos(th0/2) */
    double sphi, cphi, spsi, cpsi; /* sin, cos of phi and of psi = th0/2 - phi */
    int th0_is_pi;  /* lambda == 1: state (0) sits on the end of the monotonic range */
} kc_segment;

/* Derive every quantity from p. Returns KC_OK, KC_EDOM (N, P, L0, K, lambda or stops out
 * of range; *bad names the offending field) or KC_ENOTBISTABLE when require_bistable and
 * lambda <= 0.5. The allowed stop ranges are [l_geo_min, L0] for l_min and [l1, l_geo_max]
 * for l_max (bistable) or [L0, l_geo_max] (monostable). */
int kc_segment_init(kc_segment *s, const kc_segment_params *p, int require_bistable,
                    const char **bad);
/* kc_segment_init without the search of the inflections and the barrier top (E'' and E'
 * sampled at some 600 lengths: nearly all of its 0.3 M instructions): the same status and
 * *bad, the geometry and the stops; n_infl = 0, l_top = barrier = NAN. For the checks of a
 * definition, which need the geometry only. */
int kc_segment_check(kc_segment *s, const kc_segment_params *p, int require_bistable,
                     const char **bad);

/* Smallest end-polygon radius R = P / (2 sin(pi / N)), relative to L0: the whole geometric
 * range l_geo_max - L0 is of order R^2 / L0, so below 1e-6 L0 the two stable states differ
 * by less than about 1e-12 of L0 and the lengths are not resolved in double precision (a
 * P of 1e-320 mm even made R^2 underflow to 0: a division by zero). R^2 must also be a
 * normal double. */
#define KC_R_MIN_PER_L0 1e-6
/* Smallest allowed P (mm) for this N and L0 (see KC_R_MIN_PER_L0); kc_segment_init rejects
 * smaller ones with bad = "P". */
double kc_segment_P_min(int N, double L0);

/* Allowed range of l_min and l_max for these parameters (valid N, P, lambda, L0; else NAN). */
void kc_segment_stop_ranges(const kc_segment_params *p, double lmin_range[2],
                            double lmax_range[2]);

/* Kinematics, eqs. (6)-(7): length and mountain crease at rotation alpha (rad). */
double kc_length_at_alpha(const kc_segment *s, double alpha);
double kc_crease_at_alpha(const kc_segment *s, double alpha);
/* Rotation alpha (rad) at length l on the monotonic branch, l in [l_geo_min, l_geo_max]. */
double kc_alpha_at_length(const kc_segment *s, double l);

/* Energy at length l (mm) and its derivatives: E (-), dE/dl (1/mm), d2E/dl2 (1/mm^2).
 * Analytic. At the geometric maximum dE/dl = +inf; d2E may be +-inf at the ends. */
void kc_energy(const kc_segment *s, double l, double *E, double *dE, double *d2E);
double kc_energy_E(const kc_segment *s, double l);

/* Axial force (N) and stiffness (N/mm): K dE/dl and K d2E/dl2. */
void kc_force(const kc_segment *s, double l, double *F, double *k);

#endif
