/* The provenance of the outputs (provenance.h). */
#include "sim/io/provenance.h"
void kc_provenance_dummy(void) {}
