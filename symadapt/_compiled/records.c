/* Record mode of the lane driver (after driver.c): a tile's values to the record channels. */

/* write n doubles b to p: the whole cache lines with non-temporal stores where the CPU has
 * them (a record is written once and not read back here: no read-for-ownership of its lines) */
static void sa_put(casadi_real* SA_RESTRICT p, const casadi_real* SA_RESTRICT b, sa_int n) {
  sa_int i = 0;
#if defined(__SSE2__)
  while (i < n && ((size_t)(p + i) & 63)) {
    p[i] = b[i];
    ++i;
  }
  for (; i + 8 <= n; i += 8) {
    _mm_stream_pd(p + i, _mm_loadu_pd(b + i));
    _mm_stream_pd(p + i + 2, _mm_loadu_pd(b + i + 2));
    _mm_stream_pd(p + i + 4, _mm_loadu_pd(b + i + 4));
    _mm_stream_pd(p + i + 6, _mm_loadu_pd(b + i + 6));
  }
#endif
  for (; i < n; ++i) p[i] = b[i];
}

#if defined(__AVX512F__)
#include <immintrin.h>
/* the 8 x 8 block src[i*ss + j] (i: time, j: lane) as dst[j*ds + i] (a lane's values along time) */
static void sa_transpose8(const casadi_real* src, sa_int ss, casadi_real* dst, sa_int ds) {
  const __m512d r0 = _mm512_loadu_pd(src), r1 = _mm512_loadu_pd(src + ss), r2 = _mm512_loadu_pd(src + 2 * ss),
                r3 = _mm512_loadu_pd(src + 3 * ss), r4 = _mm512_loadu_pd(src + 4 * ss),
                r5 = _mm512_loadu_pd(src + 5 * ss), r6 = _mm512_loadu_pd(src + 6 * ss),
                r7 = _mm512_loadu_pd(src + 7 * ss);
  /* pairs of rows interleaved, then 128-bit lanes gathered twice: column j of the block */
  const __m512d t0 = _mm512_unpacklo_pd(r0, r1), t1 = _mm512_unpackhi_pd(r0, r1);
  const __m512d t2 = _mm512_unpacklo_pd(r2, r3), t3 = _mm512_unpackhi_pd(r2, r3);
  const __m512d t4 = _mm512_unpacklo_pd(r4, r5), t5 = _mm512_unpackhi_pd(r4, r5);
  const __m512d t6 = _mm512_unpacklo_pd(r6, r7), t7 = _mm512_unpackhi_pd(r6, r7);
  const __m512d u0 = _mm512_shuffle_f64x2(t0, t2, 0x88), u1 = _mm512_shuffle_f64x2(t0, t2, 0xdd);
  const __m512d u2 = _mm512_shuffle_f64x2(t1, t3, 0x88), u3 = _mm512_shuffle_f64x2(t1, t3, 0xdd);
  const __m512d u4 = _mm512_shuffle_f64x2(t4, t6, 0x88), u5 = _mm512_shuffle_f64x2(t4, t6, 0xdd);
  const __m512d u6 = _mm512_shuffle_f64x2(t5, t7, 0x88), u7 = _mm512_shuffle_f64x2(t5, t7, 0xdd);
  _mm512_storeu_pd(dst, _mm512_shuffle_f64x2(u0, u4, 0x88));
  _mm512_storeu_pd(dst + 4 * ds, _mm512_shuffle_f64x2(u0, u4, 0xdd));
  _mm512_storeu_pd(dst + 2 * ds, _mm512_shuffle_f64x2(u1, u5, 0x88));
  _mm512_storeu_pd(dst + 6 * ds, _mm512_shuffle_f64x2(u1, u5, 0xdd));
  _mm512_storeu_pd(dst + ds, _mm512_shuffle_f64x2(u2, u6, 0x88));
  _mm512_storeu_pd(dst + 5 * ds, _mm512_shuffle_f64x2(u2, u6, 0xdd));
  _mm512_storeu_pd(dst + 3 * ds, _mm512_shuffle_f64x2(u3, u7, 0x88));
  _mm512_storeu_pd(dst + 7 * ds, _mm512_shuffle_f64x2(u3, u7, 0xdd));
}
#elif defined(__AVX__)
#include <immintrin.h>
/* the 4 x 4 block src[i*ss + j] as dst[j*ds + i] */
static void sa_transpose4(const casadi_real* src, sa_int ss, casadi_real* dst, sa_int ds) {
  const __m256d r0 = _mm256_loadu_pd(src), r1 = _mm256_loadu_pd(src + ss), r2 = _mm256_loadu_pd(src + 2 * ss),
                r3 = _mm256_loadu_pd(src + 3 * ss);
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  _mm256_storeu_pd(dst, _mm256_permute2f128_pd(t0, t2, 0x20));
  _mm256_storeu_pd(dst + ds, _mm256_permute2f128_pd(t1, t3, 0x20));
  _mm256_storeu_pd(dst + 2 * ds, _mm256_permute2f128_pd(t0, t2, 0x31));
  _mm256_storeu_pd(dst + 3 * ds, _mm256_permute2f128_pd(t1, t3, 0x31));
}
#endif

/* lanes l..l+7 of a tile channel (value of lane j at time tt: src[tt*vs + j]) as rows along
 * time: rows[j*SA_TT + tt], for tt < tn. The transposes only move values. */
static void sa_lane_rows(const casadi_real* SA_RESTRICT src, sa_int vs, sa_int tn, casadi_real* SA_RESTRICT rows) {
  sa_int tt = 0, j;
#if defined(__AVX512F__)
  for (; tt + 8 <= tn; tt += 8) sa_transpose8(src + tt * vs, vs, rows + tt, SA_TT);
#elif defined(__AVX__)
  for (; tt + 4 <= tn; tt += 4) {
    sa_transpose4(src + tt * vs, vs, rows + tt, SA_TT);
    sa_transpose4(src + tt * vs + 4, vs, rows + 4 * SA_TT + tt, SA_TT);
  }
#endif
  for (; tt < tn; ++tt)
    for (j = 0; j < 8; ++j) rows[j * SA_TT + tt] = src[tt * vs + j];
}

/* record mode: write times t0..t0+tn-1 of the tile to the channels, lane by lane along time,
 * NaN from a lane's stop on. A channel along time (ts = 1) and the whole estimate (its NE
 * channels interleaved) are written as contiguous runs (8 lanes transposed at once when
 * SA_W is a multiple of 8); any other layout value by value. */
static void sa_flush(void* const* pp, sa_work* w, sa_int t0, sa_int tn, sa_int nl) {
  casadi_real* const* ch = (casadi_real* const*)pp[SA_P_CH];
  const sa_int* ch_rs = (const sa_int*)pp[SA_P_CH_RS];
  const sa_int* ch_ts = (const sa_int*)pp[SA_P_CH_TS];
  const sa_int dstep = (sa_int)(sizeof(sa_diag) / sizeof(casadi_real));
  const sa_int sstep = (sa_int)(sizeof(sa_state) / sizeof(casadi_real));
  const casadi_real* val[SA_NCH];
  sa_int step[SA_NCH], good[SA_W];
  casadi_real* SA_RESTRICT buf = w->buf;
  casadi_real* SA_RESTRICT rows = w->rows;
  sa_int c, k, l, j, tt, whole = ch[SA_NCH0] != 0;
  val[0] = w->dg[0].y; val[1] = w->st[1].u; val[2] = w->dg[0].gamma; val[3] = w->dg[0].ebar;
  val[4] = w->dg[0].f0; val[5] = w->dg[0].D0; val[6] = w->dg[0].active;
  for (c = 0; c < SA_NCH0; ++c) step[c] = dstep;
  step[1] = sstep;
  for (c = 0; c < SA_NE; ++c) {
    val[SA_NCH0 + c] = w->st[1].estimate + c * SA_W;
    step[SA_NCH0 + c] = sstep;
    whole &= ch[SA_NCH0 + c] == ch[SA_NCH0] + c && ch_ts[SA_NCH0 + c] == SA_NE
             && ch_rs[SA_NCH0 + c] == ch_rs[SA_NCH0];
  }
  for (l = 0; l < SA_W; ++l) {
    /* lane l's values are recorded for t < stop: tt < good[l] */
    const sa_int stop = w->stop[l] < 0 ? t0 + tn : w->stop[l];
    good[l] = stop <= t0 ? 0 : (stop - t0 < tn ? stop - t0 : tn);
  }
#if SA_W % 8 == 0
  for (l = 0; l < nl; l += 8) {
    const sa_int nb = nl - l < 8 ? nl - l : 8;
    for (c = 0; c < SA_NCH; ++c) {
      const sa_int ts = ch_ts[c];
      if (!ch[c] || (whole && c >= SA_NCH0)) continue;
      if (ts == 1) {
        sa_lane_rows(val[c] + l, step[c], tn, rows);
        for (j = 0; j < nb; ++j) {
          casadi_real* SA_RESTRICT row = rows + j * SA_TT;
          for (tt = good[l + j]; tt < tn; ++tt) row[tt] = sa_nan;
          sa_put(ch[c] + w->run[l + j] * ch_rs[c] + t0, row, tn);
        }
      } else {
        for (j = 0; j < nb; ++j) {
          const casadi_real* SA_RESTRICT src = val[c] + l + j;
          casadi_real* SA_RESTRICT p = ch[c] + w->run[l + j] * ch_rs[c] + t0 * ts;
          for (tt = 0; tt < good[l + j]; ++tt) p[tt * ts] = src[tt * step[c]];
          for (; tt < tn; ++tt) p[tt * ts] = sa_nan;
        }
      }
    }
    if (whole) {
      for (k = 0; k < SA_NE; ++k) sa_lane_rows(val[SA_NCH0 + k] + l, sstep, tn, rows + k * 8 * SA_TT);
      for (j = 0; j < nb; ++j) {
        for (tt = 0; tt < good[l + j]; ++tt)
          for (k = 0; k < SA_NE; ++k) buf[tt * SA_NE + k] = rows[(k * 8 + j) * SA_TT + tt];
        for (; tt < tn; ++tt)
          for (k = 0; k < SA_NE; ++k) buf[tt * SA_NE + k] = sa_nan;
        sa_put(ch[SA_NCH0] + w->run[l + j] * ch_rs[SA_NCH0] + t0 * SA_NE, buf, tn * SA_NE);
      }
    }
  }
#else
  for (l = 0; l < nl; ++l) {
    const sa_int r = w->run[l];
    for (c = 0; c < SA_NCH; ++c) {
      const sa_int ts = ch_ts[c], vs = step[c];
      const casadi_real* SA_RESTRICT src = val[c] + l;
      casadi_real* SA_RESTRICT p;
      if (!ch[c] || (whole && c >= SA_NCH0)) continue;
      p = ch[c] + r * ch_rs[c] + t0 * ts;
      if (ts == 1) {
        for (tt = 0; tt < good[l]; ++tt) buf[tt] = src[tt * vs];
        for (; tt < tn; ++tt) buf[tt] = sa_nan;
        sa_put(p, buf, tn);
      } else {
        for (tt = 0; tt < good[l]; ++tt) p[tt * ts] = src[tt * vs];
        for (; tt < tn; ++tt) p[tt * ts] = sa_nan;
      }
    }
    if (whole) {
      for (tt = 0; tt < good[l]; ++tt)
        for (k = 0; k < SA_NE; ++k) buf[tt * SA_NE + k] = val[SA_NCH0 + k][tt * sstep + l];
      for (; tt < tn; ++tt)
        for (k = 0; k < SA_NE; ++k) buf[tt * SA_NE + k] = sa_nan;
      sa_put(ch[SA_NCH0] + r * ch_rs[SA_NCH0] + t0 * SA_NE, buf, tn * SA_NE);
    }
  }
#endif
#if defined(__SSE2__)
  _mm_sfence();
#endif
}

