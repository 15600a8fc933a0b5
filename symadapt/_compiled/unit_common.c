/* Definitions shared by the two halves of a lane library (symadapt/_compiled); a fragment the
 * generator puts in front of both units (build.py), never compiled alone:
 *
 *   the loop unit    CasADi's C of closed_loop_step and closed_loop_init, the step run over
 *                    SA_W lanes (sa_step_lanes, lanes.py) for each lane width, and
 *                    sa_init_lane: compiled for every closed loop;
 *   the driver unit  driver.c: the time loop over groups of SA_W runs, records, metrics;
 *                    compiled once per shape (SA_NE, SA_NX, SA_D) and lane width and kept in
 *                    the cache, then linked with each loop unit of that shape.
 *
 * This part comes once; unit_width.c follows it once per lane width SA_W.
 */
#ifndef SA_UNIT_COMMON
#define SA_UNIT_COMMON

#ifndef casadi_real
#define casadi_real double /* as in CasADi's generated code (the loop unit defines it first) */
#endif
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

typedef long long sa_int;

#if defined(__GNUC__)
#define SA_RESTRICT __restrict__
#define SA_HIDDEN __attribute__((visibility("hidden")))
#else
#define SA_RESTRICT
#define SA_HIDDEN
#endif
#define SA_CAT2(a, b) a##b
#define SA_CAT(a, b) SA_CAT2(a, b)

/* t = 0 of one run: out = u, singular, gamma, f0, D0, active (CasADi's closed_loop_init; ystar_next = y*_1) */
SA_HIDDEN void sa_init_lane(const casadi_real* estimate, const casadi_real* x, const casadi_real* ystar_next,
                            const casadi_real* g, casadi_real* out);

#endif
