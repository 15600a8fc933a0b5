int main(int argc, char **argv)
{
    /* Closed loop: the controller against a plant simulated here in the example. */
    @{prefix}_state s = {{0}, 0.5@{f}, 0.0@{f}, 0.0@{f}@{extra_init}, {0}, 0.0@{f}};
    @{prefix}_diag diag;
    @{prefix}_real y = 0.0@{f}, ystar;
    unsigned long seed = 1u;
    long t, steps = 200, bad[16] = {0};
    int i, status;

@{stress}
    for (i = 0; i < @{PREFIX}_D; ++i) {
        s.theta[i] = 1.5@{f};
    }
    if (@{prefix}_control_init(&s, 1.0@{f}) != @{PREFIX}_OK) {
        return 1;
    }
    for (t = 1; t <= steps; ++t) {
        double x = (double)s.x[0], u = (double)s.u;
        double g = fabs(sin(0.6 * (double)t));
        /* plant: @{plant_text} */
        y = (@{prefix}_real)(@{plant} + 0.5 * ((lcg(&seed) >> 16) & 1u ? 1.0 : -1.0) * 0.2
                   + g * 0.5 * (uniform(&seed) + 1.0));
        ystar = t <= steps / 2 ? 1.0@{f} : 2.0@{f};
        status = @{prefix}_step(&s, y, (@{prefix}_real)g, ystar, &s, &diag);
        if (status != @{PREFIX}_OK) {
            printf("step %ld: status %d\n", t, status);
            return 1;
        }
        if (t % 20 == 0) {
            printf("t = %3ld  y = %9.5f  y* = %4.1f  u = %9.5f  b = %8.5f  active = %d\n", t, (double)y,
                   (double)ystar, (double)s.u, (double)s.b, diag.active);
        }
    }
    return 0;
}
