    if (argc == 3 && strcmp(argv[1], "--stress") == 0) {
@{if_extra}        const @{prefix}_state start = s;   /* wild values could make the law's own state invalid */
        steps = atol(argv[2]);
        for (t = 0; t < steps; ++t) {
            for (i = 0; i < @{PREFIX}_D; ++i) {
                s.theta[i] = wild(&seed);
            }
            s.b = wild(&seed);
            s.D = wild(&seed);
            s.eps = wild(&seed);
@{if_extra}            for (i = 0; i < @{PREFIX}_NEXTRA; ++i) {
@{if_extra}                s.extra[i] = start.extra[i];
@{if_extra}            }
@{if_update}            for (i = 0; i < @{PREFIX}_NCHI; ++i) {
@{if_update}                chi[i] = wild(&seed);
@{if_update}            }
@{if_controller}            for (i = 0; i < @{PREFIX}_N; ++i) {
@{if_controller}                s.x[i] = wild(&seed);
@{if_controller}            }
@{if_controller}            s.u = wild(&seed);
            y = wild(&seed);
@{if_controller}            ystar_next = wild(&seed);
@{if_update}            status = @{prefix}_step(&s, chi, wild(&seed), y, &s, &diag);
@{if_controller}            status = @{prefix}_step(&s, y, wild(&seed), ystar_next, &s, &diag);
            bad[status & 15]++;
        }
        printf("stress: %ld steps; status 0: %ld, nonfinite input: %ld, invalid input: %ld, overflow: %ld, "
               "singular: %ld\n", steps, bad[0], bad[1], bad[2], bad[4], bad[8]);
        return 0;
    }
