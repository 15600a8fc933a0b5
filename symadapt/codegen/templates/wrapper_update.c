int @{prefix}_step(const @{prefix}_state *prev, const @{prefix}_real chi[@{PREFIX}_NCHI], @{prefix}_real g, @{prefix}_real y,
             @{prefix}_state *next, @{prefix}_diag *diag)
{
    @{prefix}_real est[@{PREFIX}_NEST], c[@{PREFIX}_NCHI], est_next[@{PREFIX}_NEST], gv = g, yv = y;
    @{prefix}_real out[6];    /* gamma, ebar, f0, D0, active, norm2 */
@{work}    int i, status = @{PREFIX}_OK;

    @{prefix}_pack(prev, est);
    for (i = 0; i < @{PREFIX}_NCHI; ++i) {
        c[i] = chi[i];
    }
@{if_paper_law}    /* g < 0 is rejected before the kernel runs (with the printed normalization 1 + ||chi||^2 + g
@{if_paper_law}     * of (22)-(24) it could divide by zero). Non-finite inputs are detected from the outputs:
@{if_paper_law}     * a NaN or +-inf in the estimate reaches estimate_next, in chi or y reaches ebar (16), in g
@{if_paper_law}     * reaches D0 (21), so one test on the results covers them; the inputs are examined only
@{if_paper_law}     * on that (rare) path, to tell the caller which status applies. The kernel is safe on any
@{if_paper_law}     * input with g >= 0 or NaN: its divisors are ||w||^2 >= 1 (or NaN) and the policy's bounded c_t. */
@{if_paper_law}    if (gv < @{zero} && @{prefix}_finite(&gv, 1)) {   /* finite g < 0; g = -inf is a non-finite input */
@{if_paper_law}        status = @{PREFIX}_STATUS_INVALID_INPUT;
@{if_paper_law}    } else {
@{if_other_law}    /* the inputs are checked before the kernel: this law need not carry a NaN or +-inf of
@{if_other_law}     * every input into its results (it may not use g at all, or clamp a value) */
@{if_other_law}    if (!(@{prefix}_finite(est, @{PREFIX}_NEST) && @{prefix}_finite(c, @{PREFIX}_NCHI) && @{prefix}_finite(&gv, 1) && @{prefix}_finite(&yv, 1))) {
@{if_other_law}        status = @{PREFIX}_STATUS_NONFINITE_INPUT;
@{if_other_law}    } else if (gv < @{zero}) {
@{if_other_law}        status = @{PREFIX}_STATUS_INVALID_INPUT;
@{if_other_law}    } else {
@{bind}        (void)@{call};
        if (!(@{prefix}_finite(est_next, @{PREFIX}_NEST) && @{prefix}_finite(out, 6))) {
@{if_paper_law}            status = (@{prefix}_finite(est, @{PREFIX}_NEST) && @{prefix}_finite(c, @{PREFIX}_NCHI) && @{prefix}_finite(&gv, 1)
@{if_paper_law}                      && @{prefix}_finite(&yv, 1)) ? @{PREFIX}_STATUS_OVERFLOW : @{PREFIX}_STATUS_NONFINITE_INPUT;
@{if_other_law}            status = @{PREFIX}_STATUS_OVERFLOW;
        }
    }
@{tail}
