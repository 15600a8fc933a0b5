int main(int argc, char **argv)
{
    /* Identify y_t = theta^T chi_{t-1} + v_t on random regressors; theta_true = 0.5, 1, 1.5, ...
     * and b_true = 2, with |v_t| <= 0.1 (eps = 0.1, g_t = 0). */
    @{prefix}_state s = {{0}, 1.0@{f}, 0.0@{f}, 0.0@{f}@{extra_init}};
    @{prefix}_diag diag;
    @{prefix}_real chi[@{PREFIX}_NCHI], truth[@{PREFIX}_NCHI], y;
    unsigned long seed = 1u;
    long t, steps = 2000, moves = 0, bad[16] = {0};
    double worst = 0.0;
    int i, status;

@{stress}
    for (i = 0; i < @{PREFIX}_NCHI; ++i) {
        truth[i] = (@{prefix}_real)(0.5 * (i + 1));
    }
    truth[@{PREFIX}_D] = 2.0@{f};
    for (t = 0; t < steps; ++t) {
        y = (@{prefix}_real)(0.1 * uniform(&seed));
        for (i = 0; i < @{PREFIX}_NCHI; ++i) {
            chi[i] = (@{prefix}_real)uniform(&seed);
            y += truth[i] * chi[i];
        }
        status = @{prefix}_step(&s, chi, 0.0@{f}, y, &s, &diag);
        if (status != @{PREFIX}_OK) {
            print_status(t, status);
            return 1;
        }
        moves += diag.active;
        if (t >= steps - 500 && fabs((double)diag.ebar) > worst) {
            worst = fabs((double)diag.ebar);
        }
    }
    /* The law guarantees bounded errors, not convergence to the true parameters: it stops
     * moving once |ebar_t| lies inside the dead zone D0 it has learned (15), (21). */
    printf("after %ld steps (%ld outside the dead zone):\n", steps, moves);
    for (i = 0; i < @{PREFIX}_D; ++i) {
        printf("  theta[%d] = %.6g (data generated with %.6g)\n", i, (double)s.theta[i], (double)truth[i]);
    }
    printf("  b = %.6g (data: 2), D = %.6g, eps = %.6g (noise bound 0.1)\n", (double)s.b, (double)s.D,
           (double)s.eps);
    printf("  max |ebar| over the last 500 steps: %.6g, dead zone D0 = eps + D g = %.6g\n", worst,
           (double)s.eps);
    return 0;
}
