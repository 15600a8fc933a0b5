/* Example for @{prefix}.h: build with `make`, run ./example (demo) or ./example --stress N. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "@{prefix}.h"

static unsigned long lcg(unsigned long *s)
{
    *s = (*s * 1103515245ul + 12345ul) & 0x7ffffffful;
    return *s;
}

static double uniform(unsigned long *s)   /* in [-1, 1] */
{
    return (double)lcg(s) / (double)0x3fffffff - 1.0;
}

/* --stress N: N steps on inputs drawn over a wide range, including 0, -0, +-inf, NaN,
 * tiny and huge values; counts the status codes. Used for sanitizer runs. */
static @{prefix}_real wild(unsigned long *s)
{
    static const double special[] = {@{specials}};
    unsigned long k = (lcg(s) >> 16) % 16u;   /* high bits: the low ones cycle */
    double mant = (double)((lcg(s) >> 4) % 2000001u) / 1e6 - 1.0;
    if (k < 12u) {
        return (@{prefix}_real)special[k];
    }
    if (k == 12u) {
        return (@{prefix}_real)(mant * pow(10.0, (double)((lcg(s) >> 16) % 61u) - 30.0));
    }
    if (k == 13u) {
        return (@{prefix}_real)INFINITY * (mant < 0.0 ? -1 : 1);
    }
    if (k == 14u) {
        return (@{prefix}_real)NAN;
    }
    return (@{prefix}_real)(mant * 10.0);
}

@{main}
