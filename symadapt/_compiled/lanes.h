/* Types shared by the two halves of a lane library (symadapt/_compiled):
 *
 *   the loop unit    CasADi's C of closed_loop_step and closed_loop_init and the step run
 *                    over the lanes, sa_step_lanes (lanes.py), plus sa_init_lane: compiled
 *                    for every closed loop;
 *   the driver unit  driver.c: the time loop over groups of SA_W runs, records, metrics;
 *                    compiled once per shape (SA_W, SA_NE, SA_NX, SA_D) and kept in the
 *                    cache, then linked with each loop unit of that shape.
 *
 * Both are preceded by the generator's definitions (SA_W, SA_NE, SA_NX, SA_D, ...).
 * Entry k of lane l of a lane array is at [k*SA_W + l].
 */
#ifndef SA_LANES_H
#define SA_LANES_H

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
#define SA_ALIGN __attribute__((aligned(64)))
#define SA_RESTRICT __restrict__
#else
#define SA_ALIGN
#define SA_RESTRICT
#endif

/* the lanes' state (s, n), signals at t (sig) and step outputs (o) */
typedef struct { casadi_real estimate[SA_NE * SA_W] SA_ALIGN; casadi_real x[SA_NX * SA_W] SA_ALIGN;
                 casadi_real u[SA_W] SA_ALIGN; } sa_state;
typedef struct { casadi_real ystar[SA_W] SA_ALIGN; casadi_real v[SA_W] SA_ALIGN; casadi_real Delta[SA_W] SA_ALIGN;
                 casadi_real g[SA_W] SA_ALIGN; } sa_signals;
typedef struct { casadi_real y[SA_W] SA_ALIGN; casadi_real gamma[SA_W] SA_ALIGN; casadi_real ebar[SA_W] SA_ALIGN;
                 casadi_real f0[SA_W] SA_ALIGN; casadi_real D0[SA_W] SA_ALIGN; casadi_real active[SA_W] SA_ALIGN;
                 casadi_real singular[SA_W] SA_ALIGN; } sa_diag;

#if defined(__GNUC__)
#define SA_HIDDEN __attribute__((visibility("hidden")))
#else
#define SA_HIDDEN
#endif

/* the loop unit's functions */
SA_HIDDEN void sa_step_lanes(const sa_state* SA_RESTRICT s, const sa_signals* SA_RESTRICT sig,
                             sa_state* SA_RESTRICT n, sa_diag* SA_RESTRICT o);
/* t = 0 of one run: out = u, singular, gamma, f0, D0, active (closed_loop_init) */
SA_HIDDEN void sa_init_lane(const casadi_real* estimate, const casadi_real* x, const casadi_real* ystar,
                            const casadi_real* g, casadi_real* out);

#endif
