#ifndef KC_PROVENANCE_H
#define KC_PROVENANCE_H
void kc_provenance_dummy(void);
#endif
