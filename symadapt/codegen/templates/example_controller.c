int main(int argc, char **argv)
{
    /* Closed loop: the controller against a plant simulated here in the example. */
    static const double theta0[@{PREFIX}_D] = {@{theta0_list}};
    @{prefix}_state s = {{0}, (@{prefix}_real)@{b0}, (@{prefix}_real)@{D0}, (@{prefix}_real)@{eps0}@{extra_init}, {0}, 0.0@{f}};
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
    /* initial estimate: theta = @{theta0_text} */
    printf("plant: @{plant_text}\n");
    for (i = 0; i < @{PREFIX}_D; ++i) {
        s.theta[i] = (@{prefix}_real)theta0[i];
    }
    /* y*_t, the target of y_t, is 1 for t <= steps / 2 and 2 after; the control u_t steers y_{t+1}
     * to y*_{t+1}, so each call is given the next target */
    status = @{prefix}_control_init(&s, 1.0@{f});
    if (status != @{PREFIX}_OK) {
        print_status(0, status);
        return @{fail_exit};
    }
    for (t = 1; t <= steps; ++t) {
        double xs[@{PREFIX}_N], x = (double)s.x[0], u = (double)s.u;
        double g = fabs(sin(0.6 * (double)t));
        for (i = 0; i < @{PREFIX}_N; ++i) {
            xs[i] = (double)s.x[i];
        }
        (void)x;
        (void)xs;
        y = (@{prefix}_real)(@{plant} + @{noise});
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
    printf("end: |y - y*| = %.5f; learned eps = %.5f, D = %.5f: the law keeps |e_t| within its learned dead zone "
           "eps_t + D_t g_t (31), not within the true bounds\n", fabs((double)y - (double)ystar), (double)s.eps,
           (double)s.D);
    return 0;
}
