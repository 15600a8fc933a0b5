int main(int argc, char **argv)
{
    /* Closed loop: the controller against a plant simulated here in the example. */
    @{prefix}_state s = {{0}, 0.5@{f}, 0.0@{f}, 0.0@{f}@{extra_init}, {0}, 0.0@{f}};
    @{prefix}_diag diag;
    @{prefix}_real y = 0.0@{f}, ystar = 1.0@{f}, ystar_next;
    unsigned long seed = 1u;
    long t, steps = 200, bad[16] = {0};
    int i, status;

@{stress}
@{if_c2}    /* This basis grows faster than linearly, (C2): the paper's stability result rests on the
@{if_c2}     * sector bound (5), (C1), so nothing keeps this loop bounded. A step that cannot be
@{if_c2}     * computed is reported with its status bits decoded, and the demo ends there. */
@{if_c2}    printf("basis '@{basis_name}' (N = %d, d = %d): @{growth_detail}.\n"
@{if_c2}           "The stability result of the paper needs the sector bound (5), (C1): this loop may leave every bound.\n",
@{if_c2}           @{PREFIX}_N, @{PREFIX}_D);
    /* plant: @{plant_text}; initial estimate theta = @{theta0_text}, b = 0.5, D = eps = 0 */
    for (i = 0; i < @{PREFIX}_D; ++i) {
        s.theta[i] = @{theta0}@{f};
    }
    /* y*_t, the target of y_t, is 1 for t <= steps / 2 and 2 after; the control u_t steers y_{t+1}
     * to y*_{t+1}, so each call is given the next target */
    status = @{prefix}_control_init(&s, 1.0@{f});
    if (status != @{PREFIX}_OK) {
        print_status(0, status);
        return @{fail_exit};
    }
    for (t = 1; t <= steps; ++t) {
        double x = (double)s.x[0], u = (double)s.u;
        double g = fabs(sin(0.6 * (double)t));
        y = (@{prefix}_real)(@{plant} + 0.5 * ((lcg(&seed) >> 16) & 1u ? 1.0 : -1.0) * 0.2
                   + g * 0.5 * (uniform(&seed) + 1.0));
        ystar_next = t + 1 <= steps / 2 ? 1.0@{f} : 2.0@{f};
        status = @{prefix}_step(&s, y, (@{prefix}_real)g, ystar_next, &s, &diag);
        if (status != @{PREFIX}_OK) {
            print_status(t, status);
@{if_c2}            printf("the (C2) basis is outside the paper's stability result; the demo ends at step %ld\n", t);
            return @{fail_exit};
        }
        if (t % 20 == 0) {
            printf("t = %3ld  y = %9.5f  y* = %4.1f  u = %9.5f  b = %8.5f  active = %d\n", t, (double)y,
                   (double)ystar, (double)s.u, (double)s.b, diag.active);
        }
        ystar = ystar_next;
    }
    return 0;
}
