/* Random streams of the scenario generators for many runs at once (symadapt/_compiled/streams.py).
 *
 *   numpy's PCG64 (XSL-RR 128/64, numpy.random.PCG64): a generator set up from the four
 *   words of SeedSequence.generate_state(4, uint64) as pcg64_set_seed does (state w0:w1,
 *   stream w2:w3, high word first), its outputs as Generator.random gives them:
 *   (x >> 11) 2^-53;
 *   the campaigns' counter-based SplitMix64 stream (symadapt/campaign/signals.py):
 *   number j of run r is mix64(key + (2^32 r + j + 1) 0x9E3779B97F4A7C15) >> 11, times 2^-53.
 *
 * Every value is an exact integer operation followed by the same one or two IEEE roundings
 * numpy performs (a product by 2^-53 is exact; u * scale is numpy's multiply), so the
 * arrays equal numpy's bit for bit (tests/test_streams.py).
 */
#include <stdint.h>

typedef long long sa_int;

#if defined(__SIZEOF_INT128__)
__extension__ typedef unsigned __int128 sa_u128;
#define SA_MUL_HI_LO(a, b, hi, lo) do { sa_u128 p_ = (sa_u128)(a) * (b); hi = (uint64_t)(p_ >> 64); lo = (uint64_t)p_; } while (0)
#else
#define SA_MUL_HI_LO(a, b, hi, lo) do {                                                            \
    const uint64_t a0_ = (a) & 0xFFFFFFFFu, a1_ = (a) >> 32, b0_ = (b) & 0xFFFFFFFFu, b1_ = (b) >> 32; \
    const uint64_t p00_ = a0_ * b0_, p01_ = a0_ * b1_, p10_ = a1_ * b0_, p11_ = a1_ * b1_;           \
    const uint64_t mid_ = (p00_ >> 32) + (p01_ & 0xFFFFFFFFu) + (p10_ & 0xFFFFFFFFu);                 \
    lo = (mid_ << 32) | (p00_ & 0xFFFFFFFFu);                                                       \
    hi = p11_ + (p01_ >> 32) + (p10_ >> 32) + (mid_ >> 32); } while (0)
#endif

/* PCG_DEFAULT_MULTIPLIER_128 */
#define SA_PCG_MUL_HI 0x2360ED051FC65DA4ull
#define SA_PCG_MUL_LO 0x4385DF649FCCF645ull

typedef struct { uint64_t hi, lo, inc_hi, inc_lo; } sa_pcg;

/* state = state * multiplier + inc (mod 2^128) */
static void sa_pcg_step(sa_pcg* g) {
  uint64_t hi, lo;
  SA_MUL_HI_LO(g->lo, SA_PCG_MUL_LO, hi, lo);
  hi += g->lo * SA_PCG_MUL_HI + g->hi * SA_PCG_MUL_LO;
  lo += g->inc_lo;
  hi += g->inc_hi + (lo < g->inc_lo);
  g->hi = hi;
  g->lo = lo;
}

/* pcg_setseq_128_srandom_r(initstate = w0:w1, initseq = w2:w3) */
static void sa_pcg_seed(sa_pcg* g, const uint64_t* w) {
  uint64_t lo;
  g->inc_hi = (w[2] << 1) | (w[3] >> 63);
  g->inc_lo = (w[3] << 1) | 1u;
  g->hi = 0;
  g->lo = 0;
  sa_pcg_step(g);
  lo = g->lo + w[1];
  g->hi += w[0] + (lo < w[1]);
  g->lo = lo;
  sa_pcg_step(g);
}

/* the next 64-bit output: the step, then rotr64(hi ^ lo, hi >> 58) */
static uint64_t sa_pcg_next(sa_pcg* g) {
  uint64_t x;
  unsigned rot;
  sa_pcg_step(g);
  x = g->hi ^ g->lo;
  rot = (unsigned)(g->hi >> 58);
  return (x >> rot) | (x << ((64u - rot) & 63u));
}

/* the first output of each of S generators (words: S x 4) */
int sa_pcg64_first(const uint64_t* words, sa_int S, uint64_t* out) {
  sa_int s;
  for (s = 0; s < S; ++s) {
    sa_pcg g;
    sa_pcg_seed(&g, words + 4 * s);
    out[s] = sa_pcg_next(&g);
  }
  return 0;
}

#define SA_PCG_GROUP 4 /* generators advanced together: their multiply chains overlap */
/* x >> 11 in [0, 2^53) as a double times 2^-53 (exact; the value fits a signed integer, whose
 * conversion is one instruction) */
#define SA_U53(x) ((double)(int64_t)((x) >> 11) * (1.0 / 9007199254740992.0))

/* out[s*rs + t] = Generator.random() number t of generator s, times scale[t] when scale is
 * not NULL, for t < n (words: S x 4) */
int sa_pcg64_doubles(const uint64_t* words, sa_int S, sa_int n, const double* scale, double* out, sa_int rs) {
  sa_int s0, t;
  int j;
  for (s0 = 0; s0 < S; s0 += SA_PCG_GROUP) {
    const int m = S - s0 < SA_PCG_GROUP ? (int)(S - s0) : SA_PCG_GROUP;
    sa_pcg g[SA_PCG_GROUP];
    double* row[SA_PCG_GROUP];
    for (j = 0; j < m; ++j) {
      sa_pcg_seed(g + j, words + 4 * (s0 + j));
      row[j] = out + (s0 + j) * rs;
    }
    if (m == SA_PCG_GROUP && scale) {
      for (t = 0; t < n; ++t)
        for (j = 0; j < SA_PCG_GROUP; ++j) row[j][t] = SA_U53(sa_pcg_next(g + j)) * scale[t];
    } else if (m == SA_PCG_GROUP) {
      for (t = 0; t < n; ++t)
        for (j = 0; j < SA_PCG_GROUP; ++j) row[j][t] = SA_U53(sa_pcg_next(g + j));
    } else {
      for (t = 0; t < n; ++t)
        for (j = 0; j < m; ++j) row[j][t] = scale ? SA_U53(sa_pcg_next(g + j)) * scale[t] : SA_U53(sa_pcg_next(g + j));
    }
  }
  return 0;
}

/* SplitMix64's finalizer */
static uint64_t sa_mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/* out[(j - j0)*R + i] = number j of run runs[i] in [0, 1), times scale[j - j0] when scale is
 * not NULL, for j0 <= j < j1: time-major, one contiguous row of runs per number */
int sa_splitmix_uniforms(uint64_t key, const uint64_t* runs, sa_int R, sa_int j0, sa_int j1, const double* scale,
                         double* out) {
  const uint64_t golden = 0x9E3779B97F4A7C15ull;
  sa_int i, j;
  for (j = j0; j < j1; ++j) {
    const uint64_t base = key + ((uint64_t)j + 1u) * golden;
    double* row = out + (j - j0) * R;
    const double c = scale ? scale[j - j0] : 1.0;
    if (scale) {
      for (i = 0; i < R; ++i) row[i] = SA_U53(sa_mix64(base + (runs[i] << 32) * golden)) * c;
    } else {
      for (i = 0; i < R; ++i) row[i] = SA_U53(sa_mix64(base + (runs[i] << 32) * golden));
    }
  }
  return 0;
}
