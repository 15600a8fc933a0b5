int @{prefix}_control_init(@{prefix}_state *s, @{prefix}_real ystar_next)
{
    @{prefix}_real est[@{PREFIX}_NEST], x[@{PREFIX}_N], ys = ystar_next, u = @{zero}, singular;
@{init_work}    int i, status = @{PREFIX}_OK;

    @{prefix}_pack(s, est);
    for (i = 0; i < @{PREFIX}_N; ++i) {
        x[i] = s->x[i];
    }
    if (!(@{prefix}_finite(est, @{PREFIX}_NEST) && @{prefix}_finite(x, @{PREFIX}_N) && @{prefix}_finite(&ys, 1))) {
        status = @{PREFIX}_STATUS_NONFINITE_INPUT;
    } else if (est[@{PREFIX}_D] == @{zero}) {
        status = @{PREFIX}_STATUS_INVALID_INPUT;
    } else {
@{init_bind}        (void)@{init_call};
        if (!@{prefix}_finite(&u, 1)) {
            status = @{PREFIX}_STATUS_OVERFLOW;
            u = NAN;
@{if_other_law}        } else if (singular != @{zero}) {   /* the law flags its control (11) as undefined */
@{if_other_law}            status = @{PREFIX}_STATUS_SINGULAR;
        }
    }
    s->u = status == @{PREFIX}_OK ? u : NAN;
    return status;
}

int @{prefix}_step(const @{prefix}_state *prev, @{prefix}_real y, @{prefix}_real g, @{prefix}_real ystar_next,
             @{prefix}_state *next, @{prefix}_diag *diag)
{
    @{prefix}_real est[@{PREFIX}_NEST], x[@{PREFIX}_N], uv, yv = y, gv = g, ys = ystar_next;
    @{prefix}_real est_next[@{PREFIX}_NEST], x_next[@{PREFIX}_N], u_next, singular;
    @{prefix}_real out[6];    /* gamma, ebar, f0, D0, active, norm2 */
@{work}    int i, status = @{PREFIX}_OK;

    @{prefix}_pack(prev, est);
    for (i = 0; i < @{PREFIX}_N; ++i) {
        x[i] = prev->x[i];
    }
    uv = prev->u;
    /* the inputs are checked before the kernel: a basis may map a non-finite x to a finite
     * phi(x) (for example through fmax), so the outputs alone would not show it */
    if (!(@{prefix}_finite(est, @{PREFIX}_NEST) && @{prefix}_finite(x, @{PREFIX}_N) && @{prefix}_finite(&uv, 1)
          && @{prefix}_finite(&yv, 1) && @{prefix}_finite(&gv, 1) && @{prefix}_finite(&ys, 1))) {
        status = @{PREFIX}_STATUS_NONFINITE_INPUT;
    } else if (gv < @{zero} || est[@{PREFIX}_D] == @{zero}) {
        status = @{PREFIX}_STATUS_INVALID_INPUT;
    } else {
@{bind}        (void)@{call};
        if (!(@{prefix}_finite(est_next, @{PREFIX}_NEST) && @{prefix}_finite(out, 6) && @{prefix}_finite(&u_next, 1))) {
            status = @{PREFIX}_STATUS_OVERFLOW;
        } else if (singular != @{zero}) {   /* b_t = 0: the guarded (11) is flagged, not used */
            status = @{PREFIX}_STATUS_SINGULAR;
        }
    }
@{tail}
