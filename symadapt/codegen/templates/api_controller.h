/* u_0 = (y*_1 - theta_0^T phi(x_0)) / b_0   (11), written to s->u, steering y_1 to ystar_next = y*_1;
 * t = 0 has no update.
 * Returns @{PREFIX}_OK or a status bit mask (then s->u is NaN). */
int @{prefix}_control_init(@{prefix}_state *s, @{prefix}_real ystar_next);

/* One step t-1 -> t: the law (15)-(24) with chi_{t-1} = [phi(prev->x), prev->u] (18), the
 * measured y_t and the bound g_t (>= 0, (7)); then x_t and u_t (11) with the new estimate,
 * steering y_{t+1} to ystar_next = y*_{t+1}, written to next->u. next may equal prev
 * (in-place); diag may be NULL.
 * Returns @{PREFIX}_OK (0) or a bit mask of @{PREFIX}_STATUS_*; on a nonzero status every field of
 * *next and *diag is NaN (active = -1). */
int @{prefix}_step(const @{prefix}_state *prev, @{prefix}_real y, @{prefix}_real g, @{prefix}_real ystar_next,
             @{prefix}_state *next, @{prefix}_diag *diag);
