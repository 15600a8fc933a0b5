/* The controller of @{prefix}.c: at the communication point t the outputs are those of
 * @{prefix}_step(state_{t-1}, y_t, g_t, ystar_next_t) (for t = 0, @{prefix}_control_init with
 * the initial estimate), computed from the inputs as they are set (direct feedthrough);
 * doStep(t, 1) makes that step final. A step that fails leaves the state as it was. */
#define FMU_NPAST @{npast_slots}   /* slots for the past outputs y_{-1} .. y_{1-N} (N - 1 used) */

typedef struct {
    @{prefix}_real est0[@{PREFIX}_NEST];   /* parameters: the initial estimate (19) (and extra state) */
    @{prefix}_real past[FMU_NPAST];        /* parameters: y_{-1} .. y_{1-N} */
    @{prefix}_real y, ystar_next, g;       /* inputs of the current communication point */
    @{prefix}_state state;                 /* after the last final step: estimate_{t-1}, x_{t-1}, u_{t-1} */
    @{prefix}_state next;                  /* the step of the current point, once computed */
    long t;                                /* sample index of the current communication point */
    int valid;                             /* next and the outputs belong to the current inputs */
    @{prefix}_real out_u, out_est[@{PREFIX}_D + 3], out_gamma, out_ebar, out_D0;
    int out_active, out_status;
} fmu_model;

/* every variable at its start value, before the first sample */
static void model_reset(fmu_model *m)
{
    memset(m, 0, sizeof *m);
@{start_values}
}

/* the text of a nonzero status of @{prefix}_step / @{prefix}_control_init */
static void model_status_text(char *msg, size_t size, long t, int status)
{
    snprintf(msg, size, "step t = %ld not computed: %s%s%s%s(status %d); the state is unchanged", t,
             (status & @{PREFIX}_STATUS_NONFINITE_INPUT) ? "NONFINITE_INPUT (an input or the state is NaN or inf) " : "",
             (status & @{PREFIX}_STATUS_INVALID_INPUT) ? "INVALID_INPUT (g < 0, or b = 0) " : "",
             (status & @{PREFIX}_STATUS_OVERFLOW) ? "OVERFLOW (a result or ||w_t||^2 (20) is not finite) " : "",
             (status & @{PREFIX}_STATUS_SINGULAR) ? "SINGULAR (b_t = 0: the control (11) is undefined) " : "",
             status);
}

/* the state at t = 0: the initial estimate, x_0 = [y_0, y_{-1}, .., y_{1-N}] */
static void model_start_state(const fmu_model *m, @{prefix}_state *s)
{
    int i;
    for (i = 0; i < @{PREFIX}_D; ++i) {
        s->theta[i] = m->est0[i];
    }
    s->b = m->est0[@{PREFIX}_D];
    s->D = m->est0[@{PREFIX}_D + 1];
    s->eps = m->est0[@{PREFIX}_D + 2];
@{if_extra}    for (i = 0; i < @{PREFIX}_NEXTRA; ++i) {
@{if_extra}        s->extra[i] = m->est0[@{PREFIX}_D + 3 + i];
@{if_extra}    }
    s->x[0] = m->y;
    for (i = 1; i < @{PREFIX}_N; ++i) {
        s->x[i] = m->past[i - 1];
    }
    s->u = 0;
}

/* the outputs of the current point; 0, or the status (and msg) of a step that failed */
static int model_compute(fmu_model *m, char *msg, size_t size)
{
    @{prefix}_state s;
    @{prefix}_diag dg;
    int status;
    if (m->valid) {
        return 0;
    }
    if (m->t == 0) {   /* t = 0: no update, u_0 of (11) from the initial estimate */
        model_start_state(m, &s);
        status = @{prefix}_control_init(&s, m->ystar_next);
        dg.gamma = 0;
        dg.ebar = 0;
        dg.D0 = 0;
        dg.active = 0;
    } else {
        status = @{prefix}_step(&m->state, m->y, m->g, m->ystar_next, &s, &dg);
    }
    m->out_status = status;
    if (status != @{PREFIX}_OK) {
        model_status_text(msg, size, m->t, status);
        return status;
    }
    m->next = s;
    m->out_u = s.u;
    memcpy(m->out_est, s.theta, sizeof s.theta);
    m->out_est[@{PREFIX}_D] = s.b;
    m->out_est[@{PREFIX}_D + 1] = s.D;
    m->out_est[@{PREFIX}_D + 2] = s.eps;
    m->out_gamma = dg.gamma;
    m->out_ebar = dg.ebar;
    m->out_D0 = dg.D0;
    m->out_active = dg.active;
    m->valid = 1;
    return 0;
}

/* doStep: the step of the current point t becomes final; the next point is t + 1 */
static int model_commit(fmu_model *m, char *msg, size_t size)
{
    int status = model_compute(m, msg, size);
    if (status != 0) {
        return status;
    }
    m->state = m->next;
    m->t += 1;
    m->valid = 0;
    return 0;
}

/* an input or a parameter was set: the outputs are computed again when asked for */
static void model_changed(fmu_model *m)
{
    m->valid = 0;
}
