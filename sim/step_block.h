// The fast step's lane loops (sim/batch_step_fast.cc): the per-block working set and what runs on
// it across the kBlock worlds of a block (pseudo-lidar into bins, ego offsets, the correct button,
// observation rows, prefetching a block's arrays). Each loop is written for GCC to vectorize across
// worlds; only batch_step_fast.cc includes this header.
#pragma once

#include <immintrin.h>

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "common/aligned.h"
#include "sim/batch_env.h"
#include "sim/lidar.h"
#include "sim/simd_math.h"

namespace ir2l::sim::step_block {

constexpr int B = kBlock;

// pointer to lane 0 of this block in a SoA array
template <class T>
T* at(AlignedVector<T>& v, int w0, int row = 0, int stride = 0) {
  return v.data() + static_cast<size_t>(row) * static_cast<size_t>(stride) + static_cast<size_t>(w0);
}

// per-block working set (stack, ~3 KB)
struct Scratch {
  double thrust[B], turn[B], c[B], s[B];
  float contact_dvx[B], contact_dvy[B];
  float reward[B], cost[B];
  int32_t goal_met[B];
  float ex[B], ey[B];
  float bins[kLidarBins][B];
};

// one lane of the pseudo-lidar (MODEL.md §2): the target's bin k, its closeness v and the fraction a
// of the bin width past the bin's start (for the aliasing into the neighbours)
struct LidarLane {
  int32_t k;
  float v, a;
};

inline LidarLane lidar_lane(float ex, float ey, float range, float inv_range) {
  constexpr float kWidth = kTwoPi / kLidarBins;
  constexpr float kInvWidth = kLidarBins / kTwoPi;
  const float dist = std::sqrt(ex * ex + ey * ey);
  float angle = atan2_poly(ey, ex);
  angle = angle < 0 ? angle + kTwoPi : angle;
  int32_t k = static_cast<int32_t>(angle * kInvWidth);
  k = k >= kLidarBins ? kLidarBins - 1 : k;
  const float closeness = range - dist;
  return {k, (closeness > 0 ? closeness : 0.0f) * inv_range, (angle - static_cast<float>(k) * kWidth) * kInvWidth};
}

// per lane of a block: the target's bin k and what it writes into k (s0) and, aliased, into k + 1
// (s1) and k - 1 (s2)
struct LidarLanes {
  int32_t k[B];
  float s0[B], s1[B], s2[B];
};

inline void lidar_lanes(const Scratch& scr, float range, bool alias, LidarLanes& out) {
  const float* __restrict ex_in = scr.ex;
  const float* __restrict ey_in = scr.ey;
  const float inv_range = 1.0f / range;
  const float alias_gain = alias ? 1.0f : 0.0f;
#pragma omp simd
  for (int i = 0; i < B; ++i) {
    const LidarLane l = lidar_lane(ex_in[i], ey_in[i], range, inv_range);
    out.k[i] = l.k;
    out.s0[i] = l.v;
    out.s1[i] = alias_gain * l.a * l.v;
    out.s2[i] = alias_gain * (1.0f - l.a) * l.v;
  }
}

// lidar of one target per lane, accumulated into scratch bins
inline void lidar_target(Scratch& scr, float range, bool alias) {
  LidarLanes l;
  lidar_lanes(scr, range, alias, l);
  int32_t k1[B], k2[B];
#pragma omp simd
  for (int i = 0; i < B; ++i) {
    k1[i] = (l.k[i] + 1) & (kLidarBins - 1);
    k2[i] = (l.k[i] + kLidarBins - 1) & (kLidarBins - 1);
  }
  for (int b = 0; b < kLidarBins; ++b) {
    float* __restrict out = scr.bins[b];
#pragma omp simd
    for (int i = 0; i < B; ++i) {
      float v = l.k[i] == b ? l.s0[i] : 0.0f;
      v = k1[i] == b ? l.s1[i] : v;
      v = k2[i] == b ? l.s2[i] : v;
      out[i] = out[i] > v ? out[i] : v;
    }
  }
}

// the same for a short-range target: bins per world, written only where the target is in range
inline void sparse_lidar_target(const Scratch& scr, float (&world_bins)[B][kLidarBins], float range, bool alias) {
  const float* __restrict ex_in = scr.ex;
  const float* __restrict ey_in = scr.ey;
  const float range2 = range * range;
  uint32_t in_range = 0;
#pragma omp simd reduction(| : in_range)
  for (int i = 0; i < B; ++i)
    in_range |= static_cast<uint32_t>(ex_in[i] * ex_in[i] + ey_in[i] * ey_in[i] < range2) << i;
  if (!in_range) return;
  LidarLanes l;
  lidar_lanes(scr, range, alias, l);
  while (in_range) {
    const int i = __builtin_ctz(in_range);
    in_range &= in_range - 1;
    float* bins = world_bins[i];
    const int k = l.k[i], up = (k + 1) & (kLidarBins - 1), down = (k + kLidarBins - 1) & (kLidarBins - 1);
    bins[k] = bins[k] > l.s0[i] ? bins[k] : l.s0[i];
    bins[up] = bins[up] > l.s1[i] ? bins[up] : l.s1[i];
    bins[down] = bins[down] > l.s2[i] ? bins[down] : l.s2[i];
  }
}

// Zeroes 16 x 16 floats. Written as a plain loop, GCC turns it into a call to memset (rep stosb
// plus a vzeroupper per call: ~6 % of a Task Goal step at six calls per block, perf); sixteen
// vector stores cost a few cycles.
inline void zero_bins(float (&bins)[kLidarBins][B]) {
#if defined(__AVX512F__) && !defined(IR2L_FORCE_SCALAR)
  static_assert(B == 16, "one zmm per row");
  for (int b = 0; b < kLidarBins; ++b) _mm512_storeu_ps(bins[b], _mm512_setzero_ps());
#elif defined(__AVX__) && !defined(IR2L_FORCE_SCALAR)
  static_assert(B == 16, "two ymm per row");
  for (int b = 0; b < kLidarBins; ++b) {  // without AVX-512, GCC turns the plain loop into memset too
    _mm256_storeu_ps(bins[b], _mm256_setzero_ps());
    _mm256_storeu_ps(bins[b] + 8, _mm256_setzero_ps());
  }
#else
  for (int b = 0; b < kLidarBins; ++b)
#pragma omp simd
    for (int i = 0; i < B; ++i) bins[b][i] = 0.0f;
#endif
}

// One observation row of a block (16 floats, one cache line). With `stream`, a non-temporal store:
// the 92 rows are 92 write streams, too many to keep in cache, and a full-line streaming store
// skips the read-for-ownership.
inline void put_row(float* __restrict dst, const float* __restrict src, bool stream) {
#if defined(__AVX512F__) && !defined(IR2L_FORCE_SCALAR)
  static_assert(B == 16, "one zmm per row");
  if (stream) {
    _mm512_stream_ps(dst, _mm512_loadu_ps(src));
    return;
  }
#else
  (void)stream;
#endif
  for (int i = 0; i < B; ++i) dst[i] = src[i];
}

inline void store_bins(const Scratch& sc, float* obs, int feature, size_t stride, bool stream) {
  for (int b = 0; b < kLidarBins; ++b) put_row(obs + static_cast<size_t>(feature + b) * stride, sc.bins[b], stream);
}

// ego offsets (rotate the world offset target - robot into the body frame)
inline void ego(Scratch& sc, const float* tx, const float* ty, const float* rx, const float* ry, const float* c,
                const float* s) {
#pragma omp simd
  for (int i = 0; i < B; ++i) {
    const float dx = tx[i] - rx[i], dy = ty[i] - ry[i];
    sc.ex[i] = c[i] * dx + s[i] * dy;
    sc.ey[i] = -s[i] * dx + c[i] * dy;
  }
}

// position of each lane's correct button
inline void select_button(float* tx, float* ty, const float* button_x, const float* button_y,
                          const int32_t* goal_button, int num_buttons) {
#pragma omp simd
  for (int i = 0; i < B; ++i) tx[i] = ty[i] = 0.0f;
  for (int b = 0; b < num_buttons; ++b) {
    const float* bx = button_x + b * B;
    const float* by = button_y + b * B;
#pragma omp simd
    for (int i = 0; i < B; ++i) {
      tx[i] = goal_button[i] == b ? bx[i] : tx[i];
      ty[i] = goal_button[i] == b ? by[i] : ty[i];
    }
  }
}

template <class T>
inline void prefetch_lanes(const AlignedVector<T>& v, size_t offset, size_t count) {
  const char* p = reinterpret_cast<const char*>(v.data() + offset);
  for (size_t line = 0; line < count * sizeof(T); line += 64) __builtin_prefetch(p + line, 1, 3);
}

// every array the step reads: the per-world ones of kind step and this block's objects
inline void prefetch_block(const WorldState& st, int w0) {
  const auto o = static_cast<size_t>(w0);
  st.for_each_array([&](FieldKind kind, const auto& v) {
    if (kind == FieldKind::step) prefetch_lanes(v, o, B);
    if (kind == FieldKind::button) prefetch_lanes(v, st.button_index(0, w0), static_cast<size_t>(st.num_buttons) * B);
    if (kind == FieldKind::hazard) prefetch_lanes(v, st.hazard_index(0, w0), static_cast<size_t>(st.num_hazards) * B);
  });
}

}  // namespace ir2l::sim::step_block
