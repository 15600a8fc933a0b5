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

@{plant_code}
/* The status bits of @{prefix}_step and @{prefix}_control_init, decoded (see @{prefix}.h). */
static void print_status(long t, int status)
{
    printf("step %ld not computed:", t);
    if (status & @{PREFIX}_STATUS_NONFINITE_INPUT) {
        printf(" NONFINITE_INPUT (an input, state or argument, is NaN or +-inf);");
    }
    if (status & @{PREFIX}_STATUS_INVALID_INPUT) {
        printf(" INVALID_INPUT (@{invalid_text});");
    }
    if (status & @{PREFIX}_STATUS_OVERFLOW) {
        printf(" OVERFLOW (finite inputs, but a result or ||w_t||^2 (20) is not finite);");
    }
@{if_controller}    if (status & @{PREFIX}_STATUS_SINGULAR) {
@{if_controller}        printf(" SINGULAR (b_t = 0 after the update: the control (11) is undefined);");
@{if_controller}    }
    printf(" every output is NaN\n");
}

@{main}
