/* One update t-1 -> t of the law (15)-(24).
 * chi = chi_{t-1} = [phi_1(x_{t-1}) .. phi_d(x_{t-1}), u_{t-1}]   (@{PREFIX}_NCHI values, (18))
 * g   = g_t >= 0, the known bound of (7); y = y_t, the measured output.
 * next may equal prev (in-place); diag may be NULL.
 * Returns @{PREFIX}_OK (0) or a bit mask of @{PREFIX}_STATUS_*; on a nonzero status every field of
 * *next and *diag is NaN (active = -1), never a plausible number. */
int @{prefix}_step(const @{prefix}_state *prev, const @{prefix}_real chi[@{PREFIX}_NCHI], @{prefix}_real g, @{prefix}_real y,
             @{prefix}_state *next, @{prefix}_diag *diag);
