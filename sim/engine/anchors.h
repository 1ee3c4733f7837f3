/* The anchors of a definition, for the engine and for `crawl path`: bend angles designed for
 * the cycle's cut-offs, the elastic anchors' tables for the pipe, their coupling to the chain.
 * Units: mm, rad, N. */
#ifndef KC_ANCHORS_H
#define KC_ANCHORS_H

#include "model/anchor.h"
#include "model/chain.h"
#include "model/elastic.h"
#include "sim/engine/def.h"
#include "sim/engine/error.h"

/* The definition's anchors per segment (count 0: none): bend angles as given, or designed so
 * the foam just touches the pipe at the cut-off (anchors.*.cutoff, else cut[segment], the
 * cycle's cut-offs in chain order, NAN or cut = NULL when there are none). has[], bend[]
 * (rad) and cutoff[] (mm, NAN when the bend was given) per segment. KC_ESCENE with the key
 * in err when a bend cannot be designed. Thread-safe. */
int kc_def_anchors(const kc_def *d, const kc_segment *seg, const double cut[2],
                   kc_anchor_params anc[KC_CHAIN_MAX], int has[KC_CHAIN_MAX],
                   double bend[KC_CHAIN_MAX], double cutoff[KC_CHAIN_MAX], kc_error *err);

/* The elastic parameters of anchor group g (model/elastic.h). */
kc_elastic_params kc_def_elastic(const kc_def *d, int g);

/* The elastic anchors' tables (model/elastic.h), one per segment with elastic anchors
 * (NULL: none or rigid), built for the definition's pipe by kc_def_anchor_tables. */
typedef struct {
    kc_elastic_table *t[KC_CHAIN_MAX];
} kc_anchor_tables;
/* Build the tables of the elastic anchor groups (anc[]: designed, per segment); no pipe:
 * none. KC_OK, or KC_ESCENE / KC_ENOMEM naming the anchor group. Free with
 * kc_anchor_tables_free (also after a failure). Thread-safe. */
int kc_def_anchor_tables(const kc_def *d, const kc_segment *seg,
                         const kc_anchor_params anc[KC_CHAIN_MAX], kc_anchor_tables *tabs,
                         kc_error *err);
/* The same tables without their tip fields (kc_elastic_table_build_energy: the same energy,
 * force and stiffness, bit for bit), for the equilibrium paths (kc_paths_run). */
int kc_def_anchor_energy_tables(const kc_def *d, const kc_segment *seg,
                                const kc_anchor_params anc[KC_CHAIN_MAX], kc_anchor_tables *tabs,
                                kc_error *err);
void kc_anchor_tables_free(kc_anchor_tables *tabs);

/* Coupling (key coupling): the touching elastic anchors' stored energy on their segments'
 * lengths, as loads of the chain (model/chain.h kc_chain_set_load) read from the tables,
 * which must outlive every use of c. Returns the number of loaded segments (0: none, or
 * coupling = false), or -status with the anchor group's key in err. */
int kc_def_couple(const kc_def *d, kc_chain *c, const kc_anchor_tables *tabs, kc_error *err);

#endif
