    if (status != @{PREFIX}_OK) {
        for (i = 0; i < @{PREFIX}_NEST; ++i) {
            est_next[i] = NAN;
        }
        @{prefix}_unpack(est_next, next);
@{if_controller}        for (i = 0; i < @{PREFIX}_N; ++i) {
@{if_controller}            next->x[i] = NAN;
@{if_controller}        }
@{if_controller}        next->u = NAN;
        @{prefix}_fail_diag(diag);
        return status;
    }
    @{prefix}_unpack(est_next, next);
@{if_controller}    for (i = 0; i < @{PREFIX}_N; ++i) {
@{if_controller}        next->x[i] = x_next[i];
@{if_controller}    }
@{if_controller}    next->u = u_next;
    if (diag) {
        diag->gamma = out[0];
        diag->ebar = out[1];
        diag->f0 = out[2];
        diag->D0 = out[3];
        diag->active = out[4] != @{zero};
        diag->norm2 = out[5];
    }
    return @{PREFIX}_OK;
}
