/* The plant (3): y_{t+1} = f(x_t) + b u_t + v_{t+1} + Delta_{t+1}, the CasADi kernel of
 * Plant.output_expression below. The output at the communication point t is y_t (no direct
 * feedthrough); doStep(t, 1) computes y_{t+1} from x_t and the inputs u, v_next, Delta_next
 * of the point t (held over [t, t+1)). A step whose y is not finite leaves the state as it was. */
typedef double fmu_real;
#define casadi_real fmu_real
#define casadi_int int

@{kernels}

typedef struct {
    double x0[@{N}];                    /* parameters: y_0, y_{-1}, .., y_{1-N} */
    double u, v_next, Delta_next;     /* inputs of the current communication point */
    double x[@{N}];                     /* x_t = [y_t, .., y_{t-N+1}] */
    long t;                           /* sample index of the current communication point */
    double out_y;
} fmu_model;

/* every variable at its start value, before the first sample */
static void model_reset(fmu_model *m)
{
    memset(m, 0, sizeof *m);
@{start_values}
}

/* the output of the current point: y_t (y_0 is a parameter) */
static int model_compute(fmu_model *m, char *msg, size_t size)
{
    (void)msg;
    (void)size;
    m->out_y = m->t == 0 ? m->x0[0] : m->x[0];
    return 0;
}

/* doStep: y_{t+1} = f(x_t) + b u_t + v_{t+1} + Delta_{t+1}; then x_{t+1} */
static int model_commit(fmu_model *m, char *msg, size_t size)
{
@{work}    fmu_real x[@{N}], y = 0;
    int i;
    for (i = 0; i < @{N}; ++i) {
        x[i] = m->t == 0 ? m->x0[i] : m->x[i];
    }
@{bind}    (void)@{call};
    if (!fmu_finite(y)) {
        snprintf(msg, size, "step t = %ld -> %ld not computed: y = %g is not finite (overflow); the state is "
                 "unchanged", m->t, m->t + 1, y);
        return 4;
    }
    for (i = @{N} - 1; i > 0; --i) {
        m->x[i] = x[i - 1];
    }
    m->x[0] = y;
    m->out_y = y;
    m->t += 1;
    return 0;
}

/* an input or a parameter was set (the output y_t does not depend on the inputs) */
static void model_changed(fmu_model *m)
{
    (void)m;
}
