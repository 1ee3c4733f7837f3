/* Growable arrays: room for `need` elements, doubling the capacity (the first one `first`). */
#ifndef KC_GROW_H
#define KC_GROW_H

#include <stdlib.h>

/* a (elements of size bytes) with room for at least need of them: a itself while *cap holds
 * them, else a's realloc'd copy with *cap doubled from *cap (or from first) until it does;
 * NULL if that fails (a and *cap unchanged). */
static inline void *kc_grow(void *a, long *cap, long need, size_t size, long first)
{
    if (need <= *cap)
        return a;
    long c = *cap ? *cap : first;
    while (c < need)
        c *= 2;
    void *q = realloc(a, (size_t)c * size);
    if (q)
        *cap = c;
    return q;
}

#endif
