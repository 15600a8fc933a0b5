/* Metrics mode of the lane driver (after records.c): per-run metrics along the run,
 * each as defined in numpy by symadapt/metrics.py. */

/* numpy's pairwise sum of the stream w->sq (e_t^2, t = 1..T; see lanes.pairwise_schedule):
 * 8 partial sums per leaf of <= 128 numbers, the leaves' sums on a stack added pairwise */
static void sa_pairwise(void* const* pp, sa_work* w, sa_int* pw_pos, sa_int* pw_leaf, sa_int* pw_top) {
  const sa_int* leaf_len = (const sa_int*)pp[SA_P_LEAF_LEN];
  const sa_int* leaf_comb = (const sa_int*)pp[SA_P_LEAF_COMB];
  const sa_int mlen = leaf_len[*pw_leaf], pos = *pw_pos, body = mlen - mlen % 8;
  sa_acc* SA_RESTRICT m = &w->m;
  const casadi_real* SA_RESTRICT a2 = w->sq;
  casadi_real* SA_RESTRICT res = m->pw_res;
  casadi_real* SA_RESTRICT r = m->pw_r;
  sa_int l, c;
  if (mlen < 8) {
    if (pos == 0) for (l = 0; l < SA_W; ++l) res[l] = 0.0 + a2[l];
    else for (l = 0; l < SA_W; ++l) res[l] += a2[l];
  } else if (pos < 8) {
    for (l = 0; l < SA_W; ++l) r[pos * SA_W + l] = a2[l];
  } else if (pos < body) {
    for (l = 0; l < SA_W; ++l) r[(pos % 8) * SA_W + l] += a2[l];
  } else {
    if (pos == body)
      for (l = 0; l < SA_W; ++l)
        res[l] = ((r[l] + r[SA_W + l]) + (r[2 * SA_W + l] + r[3 * SA_W + l]))
               + ((r[4 * SA_W + l] + r[5 * SA_W + l]) + (r[6 * SA_W + l] + r[7 * SA_W + l]));
    for (l = 0; l < SA_W; ++l) res[l] += a2[l];
  }
  if (pos + 1 < mlen) {
    ++*pw_pos;
    return;
  }
  /* the leaf is complete: push its sum, then add the finished pairs (left + right) */
  if (mlen >= 8 && body == mlen)
    for (l = 0; l < SA_W; ++l)
      res[l] = ((r[l] + r[SA_W + l]) + (r[2 * SA_W + l] + r[3 * SA_W + l]))
             + ((r[4 * SA_W + l] + r[5 * SA_W + l]) + (r[6 * SA_W + l] + r[7 * SA_W + l]));
  for (l = 0; l < SA_W; ++l) m->pw_stack[*pw_top * SA_W + l] = res[l];
  ++*pw_top;
  for (c = 0; c < leaf_comb[*pw_leaf]; ++c) {
    casadi_real* SA_RESTRICT lo = m->pw_stack + (*pw_top - 2) * SA_W;
    const casadi_real* SA_RESTRICT hi = m->pw_stack + (*pw_top - 1) * SA_W;
    for (l = 0; l < SA_W; ++l) lo[l] = lo[l] + hi[l];
    --*pw_top;
  }
  ++*pw_leaf;
  *pw_pos = 0;
}

/* metrics mode: fold time t (state s, outputs o, signals sig) into the accumulators */
static void sa_accumulate(const sa_int* ip, const double* dp, sa_work* w, const sa_state* SA_RESTRICT s,
                          const sa_diag* SA_RESTRICT o, const sa_signals* SA_RESTRICT sig, sa_int t,
                          sa_int tail_index) {
  sa_acc* SA_RESTRICT m = &w->m;
  const casadi_real* SA_RESTRICT tv = w->tv;
  const sa_int has_true = ip[SA_I_HAS_TRUE];
  const casadi_real grow = 1.0 + dp[SA_D_V_RTOL], vabs = dp[SA_D_V_ATOL];
  const sa_int later = t > 0; /* V_t - V_{t-1} exists */
  sa_int l, k;
  for (l = 0; l < SA_W; ++l) {
    const sa_int a = w->alive[l];
    const casadi_real e = m->target[l] - o->y[l]; /* e_t = y*_t - y_t   (8) */
    const casadi_real ae = fabs(e);
    const casadi_real ab = fabs(s->estimate[SA_D * SA_W + l]);
    const casadi_real au = fabs(s->u[l]);
    const casadi_real ay = fabs(o->y[l]);
    casadi_real pe[SA_NP], nr[SA_NV], p2, n2;
    for (k = 0; k < SA_NP; ++k) {
      const casadi_real dk = s->estimate[k * SA_W + l] - m->tp[k];
      pe[k] = dk * dk;
    }
    for (k = 0; k < SA_NV; ++k) nr[k] = s->estimate[k * SA_W + l] * s->estimate[k * SA_W + l];
    p2 = SA_PW_NP(pe);
    n2 = SA_PW_NV(nr);
    m->max_e[l] = (a & (ae > m->max_e[l])) ? ae : m->max_e[l];
    m->min_b[l] = (a & (ab < m->min_b[l])) ? ab : m->min_b[l];
    m->max_u[l] = (a & (au > m->max_u[l])) ? au : m->max_u[l];
    m->max_y[l] = (a & (ay > m->max_y[l])) ? ay : m->max_y[l];
    m->max_p[l] = (a & (p2 > m->max_p[l])) ? p2 : m->max_p[l];
    m->max_n[l] = (a & (n2 > m->max_n[l])) ? n2 : m->max_n[l];
    m->n_act[l] += a & (o->active[l] != 0.0);
    w->sq[l] = e * e;
  }
  if (has_true) {
    for (l = 0; l < SA_W; ++l) {
      const sa_int a = w->alive[l];
      casadi_real q[SA_NV], V, dv;
      for (k = 0; k < SA_NV; ++k) {
        const casadi_real dk = tv[k * SA_W + l] - s->estimate[k * SA_W + l];
        q[k] = dk * dk;
      }
      V = SA_PW_NV(q);
      dv = V - m->v_prev[l];
      m->v_inc[l] += a & later & (V > m->v_prev[l] * grow + vabs);
      m->dv_max[l] = (a & later & (dv > m->dv_max[l])) ? dv : m->dv_max[l];
      m->v_prev[l] = a ? V : m->v_prev[l];
    }
  }
  if (tail_index >= 0) {
    casadi_real* SA_RESTRICT te = w->tail_e + tail_index * SA_W;
    casadi_real* SA_RESTRICT tg = w->tail_g + tail_index * SA_W;
    for (l = 0; l < SA_W; ++l) {
      const sa_int a = w->alive[l];
      const casadi_real ae = fabs(m->target[l] - o->y[l]);
      m->tmax_e[l] = (a & (ae > m->tmax_e[l])) ? ae : m->tmax_e[l];
      te[l] = ae;
      tg[l] = sig->g[l];
    }
    if (has_true) {
      for (l = 0; l < SA_W; ++l) {
        const sa_int a = w->alive[l];
        const casadi_real den = tv[(SA_D + 2) * SA_W + l] + tv[(SA_D + 1) * SA_W + l] * sig->g[l];
        const casadi_real r = fabs(m->target[l] - o->y[l]) / (den > 0 ? den : 1.0);
        m->tr_true[l] = (a & (r > m->tr_true[l])) ? r : m->tr_true[l];
        m->den_ok[l] &= (a == 0) | (den > 0);
      }
    }
  }
  for (l = 0; l < SA_W; ++l) m->target[l] = sig->ystar_next[l]; /* y*_{t+1}: the target of the next y */
}

/* metrics mode: write the samples of time t (y, u, estimate) of the lanes */
static void sa_sample(void* const* pp, sa_int P, sa_int p, sa_work* w, const sa_state* s, const sa_diag* o,
                      sa_int nl) {
  casadi_real* sy = (casadi_real*)pp[SA_P_S_Y];
  casadi_real* su = (casadi_real*)pp[SA_P_S_U];
  casadi_real* se = (casadi_real*)pp[SA_P_S_EST];
  sa_int l, k;
  for (l = 0; l < nl; ++l) {
    const sa_int r = w->run[l], a = w->alive[l];
    sy[r * P + p] = a ? o->y[l] : sa_nan;
    su[r * P + p] = a ? s->u[l] : sa_nan;
    for (k = 0; k < SA_NE; ++k) se[(r * P + p) * SA_NE + k] = a ? s->estimate[k * SA_W + l] : sa_nan;
  }
}

static void sa_metrics_init(const sa_int* ip, void* const* pp, sa_work* w) {
  sa_acc* m = &w->m;
  const casadi_real* tv = (const casadi_real*)pp[SA_P_TRUE_VEC];
  const casadi_real* tp = (const casadi_real*)pp[SA_P_TRUE_PARAM];
  sa_int l, k;
  for (l = 0; l < SA_W; ++l) {
    m->max_e[l] = -INFINITY; m->tmax_e[l] = -INFINITY; m->min_b[l] = INFINITY; m->max_u[l] = -INFINITY;
    m->max_y[l] = -INFINITY; m->max_p[l] = -INFINITY; m->max_n[l] = -INFINITY; m->tr_true[l] = -INFINITY;
    m->dv_max[l] = -INFINITY; m->v_prev[l] = 0.0; m->n_act[l] = 0; m->v_inc[l] = 0; m->den_ok[l] = 1;
    m->pw_res[l] = 0.0;
    for (k = 0; k < SA_NV; ++k) w->tv[k * SA_W + l] = ip[SA_I_HAS_TRUE] ? tv[w->run[l] * ip[SA_I_TRUE_RS] + k] : 0.0;
  }
  for (k = 0; k < SA_NP; ++k) m->tp[k] = tp[k];
}

/* metrics mode: the per-run values after the last step (NaN where a window is empty) */
static void sa_metrics_write(const sa_int* ip, void* const* pp, sa_work* w, const sa_state* s, sa_int nl) {
  const sa_int T = ip[SA_I_T], k0 = ip[SA_I_K0], has_true = ip[SA_I_HAS_TRUE];
  sa_acc* m = &w->m;
  sa_int l, k, t;
#define SA_OUT(name) ((casadi_real*)pp[SA_P_M_##name])
  for (l = 0; l < nl; ++l) {
    const sa_int r = w->run[l];
    const sa_int n = w->stop[l] < 0 ? T + 1 : w->stop[l]; /* recorded steps t = 0..n-1 */
    const casadi_real eps_f = s->estimate[(SA_D + 2) * SA_W + l], D_f = s->estimate[(SA_D + 1) * SA_W + l];
    casadi_real ratio = -INFINITY;
    sa_int den_ok = 1;
    SA_OUT(MAX_ABS_E)[r] = n > 0 ? m->max_e[l] : sa_nan;
    SA_OUT(TAIL_MAX_ABS_E)[r] = n > k0 ? m->tmax_e[l] : sa_nan;
    SA_OUT(MIN_ABS_B)[r] = n > 0 ? m->min_b[l] : sa_nan;
    SA_OUT(MAX_ABS_U)[r] = n > 0 ? m->max_u[l] : sa_nan;
    SA_OUT(MAX_ABS_Y)[r] = n > 0 ? m->max_y[l] : sa_nan;
    SA_OUT(MAX_PARAM_ERROR)[r] = n > 0 ? sqrt(m->max_p[l]) : sa_nan;
    SA_OUT(MAX_NORM)[r] = n > 0 ? sqrt(m->max_n[l]) : sa_nan;
    for (k = 0; k < SA_NE; ++k) SA_OUT(FINAL_ESTIMATE)[r * SA_NE + k] = n > 0 ? s->estimate[k * SA_W + l] : sa_nan;
    ((sa_int*)pp[SA_P_M_N_ACTIVE])[r] = m->n_act[l];
    SA_OUT(RMS_E)[r] = n == T + 1 ? sqrt(m->pw_stack[l] / (casadi_real)T) : sa_nan;
    for (t = k0; t < n; ++t) {
      const casadi_real den = eps_f + D_f * w->tail_g[(t - k0) * SA_W + l];
      const casadi_real q = w->tail_e[(t - k0) * SA_W + l] / (den > 0 ? den : 1.0);
      den_ok &= den > 0;
      ratio = q > ratio ? q : ratio;
    }
    SA_OUT(TAIL_RATIO)[r] = (n > k0 && den_ok) ? ratio : sa_nan;
    if (has_true) {
      SA_OUT(TAIL_RATIO_TRUE)[r] = (n > k0 && m->den_ok[l]) ? m->tr_true[l] : sa_nan;
      ((sa_int*)pp[SA_P_M_V_INCREASES])[r] = m->v_inc[l];
      SA_OUT(MAX_V_INCREASE)[r] = n > 1 ? m->dv_max[l] : sa_nan;
    }
  }
#undef SA_OUT
}

