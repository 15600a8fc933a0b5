/* The lane arrays of one lane width SA_W (a fragment put after unit_common.c, once per width; the names
 * carry the width, so several widths live in one translation unit). Entry k of lane l of a
 * lane array is at [k*SA_W + l]; with a multiple of 8 lanes every array starts on a cache line. */
#undef SA_ALIGN
#if defined(__GNUC__) && SA_W % 8 == 0
#define SA_ALIGN __attribute__((aligned(64)))
#else
#define SA_ALIGN
#endif
#undef sa_state
#undef sa_signals
#undef sa_diag
#undef sa_step_lanes
#define sa_state SA_CAT(sa_state_w, SA_W)
#define sa_signals SA_CAT(sa_signals_w, SA_W)
#define sa_diag SA_CAT(sa_diag_w, SA_W)
#define sa_step_lanes SA_CAT(sa_step_lanes_w, SA_W)

/* the lanes' state (s, n), signals of the step at t (sig: y*_{t+1}, v_t, Delta_t, g_t) and step outputs (o) */
typedef struct { casadi_real estimate[SA_NE * SA_W] SA_ALIGN; casadi_real x[SA_NX * SA_W] SA_ALIGN;
                 casadi_real u[SA_W] SA_ALIGN; } sa_state;
typedef struct { casadi_real ystar_next[SA_W] SA_ALIGN; casadi_real v[SA_W] SA_ALIGN; casadi_real Delta[SA_W] SA_ALIGN;
                 casadi_real g[SA_W] SA_ALIGN; } sa_signals;
typedef struct { casadi_real y[SA_W] SA_ALIGN; casadi_real gamma[SA_W] SA_ALIGN; casadi_real ebar[SA_W] SA_ALIGN;
                 casadi_real f0[SA_W] SA_ALIGN; casadi_real D0[SA_W] SA_ALIGN; casadi_real active[SA_W] SA_ALIGN;
                 casadi_real singular[SA_W] SA_ALIGN; } sa_diag;

/* the step over the lanes (the loop unit) */
SA_HIDDEN void sa_step_lanes(const sa_state* SA_RESTRICT s, const sa_signals* SA_RESTRICT sig,
                             sa_state* SA_RESTRICT n, sa_diag* SA_RESTRICT o);
