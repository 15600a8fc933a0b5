/* The lane driver's time loop over one group of runs and its entry points (after metrics.c). */

/* one group of SA_W lanes (runs g0..g0+nl-1; spare lanes repeat the last run), t = 0..T in tiles */
static void sa_group(const sa_int* ip, const double* dp, void* const* pp, sa_work* w, sa_int g0, sa_int nl) {
  const sa_int T = ip[SA_I_T], mode = ip[SA_I_MODE], P = ip[SA_I_N_SAMPLES], k0 = ip[SA_I_K0];
  const sa_int tile = mode == SA_MODE_METRICS ? SA_TT_METRICS : SA_TT;
  const sa_int* sample_t = (const sa_int*)pp[SA_P_SAMPLE_T];
  sa_int* diverged = (sa_int*)pp[SA_P_DIVERGED];
  sa_int l, t, t0, tt, tn, p = 0, pw_pos = 0, pw_leaf = 0, pw_top = 0;
  for (l = 0; l < SA_W; ++l) w->run[l] = g0 + (l < nl ? l : nl - 1);
  if (mode == SA_MODE_METRICS) sa_metrics_init(ip, pp, w);
  for (t0 = 0; t0 <= T; t0 += tile) {
    tn = (T + 1 - t0 < tile) ? T + 1 - t0 : tile;
    sa_load_tile(ip, pp, w, t0, tn, nl, tile);
    if (t0 > 0 && mode == SA_MODE_RECORD) memcpy(&w->st[0], &w->st[tile], sizeof(sa_state));
    for (tt = 0; tt < tn; ++tt) {
      /* records keep the tile's states and outputs for sa_flush; metrics only the last two
       * states and one output (alternating: the working set stays in L1) */
      const sa_int keep = mode == SA_MODE_RECORD;
      sa_state* SA_RESTRICT s = w->st + (keep ? tt : (t0 + tt) & 1);
      sa_state* SA_RESTRICT n = w->st + (keep ? tt + 1 : (t0 + tt + 1) & 1);
      sa_diag* SA_RESTRICT o = w->dg + (keep ? tt : 0);
      t = t0 + tt;
      if (t == 0) {
        sa_start(ip, pp, w, n, o);
      } else {
        sa_step_lanes(s, w->sig + tt, n, o);
        sa_check(w, s, n, o, t);
      }
      if (mode == SA_MODE_METRICS) {
        sa_accumulate(ip, dp, w, n, o, w->sig + tt, t, t >= k0 ? t - k0 : -1);
        if (t > 0) sa_pairwise(pp, w, &pw_pos, &pw_leaf, &pw_top);
        while (p < P && sample_t[p] == t) sa_sample(pp, P, p++, w, n, o, nl);
      }
    }
    if (mode == SA_MODE_RECORD) sa_flush(pp, w, t0, tn, nl);
  }
  if (mode == SA_MODE_METRICS) sa_metrics_write(ip, pp, w, w->st + ((T + 1) & 1), nl);
  for (l = 0; l < nl; ++l) diverged[w->run[l]] = w->stop[l];
}

#define symadapt_lanes SA_CAT(symadapt_lanes_w, SA_W)
#define symadapt_eval_step SA_CAT(symadapt_eval_step_w, SA_W)

/* Runs r0..r1-1 in groups of SA_W: returns 0, 1 when the work arrays cannot be allocated, 2
 * when the parameters do not match this library (NE or NX). */
int symadapt_lanes(const sa_int* ip, const double* dp, void* const* pp, sa_int r0, sa_int r1) {
  sa_work* w;
  void* raw;
  sa_int g0, ntail;
  if (ip[SA_I_NE] != SA_NE || ip[SA_I_NX] != SA_NX) return 2;
  raw = malloc(sizeof(sa_work) + 64); /* the lane arrays are 64-byte aligned */
  if (!raw) return 1;
  w = (sa_work*)((char*)raw + (64 - (size_t)raw % 64) % 64);
  ntail = ip[SA_I_T] + 1 - ip[SA_I_K0];
  w->tail_e = w->tail_g = 0;
  if (ip[SA_I_MODE] == SA_MODE_METRICS && ntail > 0) {
    w->tail_e = (casadi_real*)malloc(sizeof(casadi_real) * (size_t)(ntail * SA_W));
    w->tail_g = (casadi_real*)malloc(sizeof(casadi_real) * (size_t)(ntail * SA_W));
    if (!w->tail_e || !w->tail_g) {
      free(w->tail_e); free(w->tail_g); free(raw);
      return 1;
    }
  }
  for (g0 = r0; g0 < r1; g0 += SA_W) sa_group(ip, dp, pp, w, g0, (r1 - g0 < SA_W) ? r1 - g0 : SA_W);
  free(w->tail_e); free(w->tail_g); free(raw);
  return 0;
}

/* The lane kernel alone on n independent points (for the tests: sa_step_lanes against
 * CasADi's evaluation of closed_loop_step). in[i] is input i of closed_loop_step as an
 * (n, size_i) row-major array, out[j] output j likewise; returns 0, or 1 when n < 0. */
int symadapt_eval_step(const casadi_real* const* in, casadi_real* const* out, sa_int n) {
  sa_state s, nx;
  sa_signals sig;
  sa_diag o;
  sa_int i0, l, k;
  if (n < 0) return 1;
  for (i0 = 0; i0 < n; i0 += SA_W) {
    for (l = 0; l < SA_W; ++l) {
      const sa_int i = i0 + l < n ? i0 + l : n - 1;
      for (k = 0; k < SA_NE; ++k) s.estimate[k * SA_W + l] = in[0][i * SA_NE + k];
      for (k = 0; k < SA_NX; ++k) s.x[k * SA_W + l] = in[1][i * SA_NX + k];
      s.u[l] = in[2][i]; sig.ystar_next[l] = in[3][i]; sig.v[l] = in[4][i]; sig.Delta[l] = in[5][i]; sig.g[l] = in[6][i];
    }
    sa_step_lanes(&s, &sig, &nx, &o);
    for (l = 0; l < SA_W && i0 + l < n; ++l) {
      const sa_int i = i0 + l;
      for (k = 0; k < SA_NE; ++k) out[0][i * SA_NE + k] = nx.estimate[k * SA_W + l];
      for (k = 0; k < SA_NX; ++k) out[1][i * SA_NX + k] = nx.x[k * SA_W + l];
      out[2][i] = nx.u[l]; out[3][i] = o.y[l]; out[4][i] = o.gamma[l]; out[5][i] = o.ebar[l];
      out[6][i] = o.f0[l]; out[7][i] = o.D0[l]; out[8][i] = o.active[l]; out[9][i] = o.singular[l];
    }
  }
  return 0;
}
