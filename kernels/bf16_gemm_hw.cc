// AVX512-BF16 and AMX BF16 GEMMs (kernels/bf16_gemm_hw.h). The order of operations per output
// element is the one of kernels/bf16.h: K in order, each pair's even element first (AMX as documented;
// VDPBF16PS takes the odd element first, so its packs swap the halves of every pair), K padded with
// zeros, the bias (or C) as the accumulator's start, +0 and the activation afterwards in FP32.
#include "kernels/bf16_gemm_hw.h"

#include "kernels/simd.h"

#if defined(IR2L_KERNELS_AVX512)
#include <cpuid.h>
#include <omp.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <vector>

#include "common/aligned.h"
#include "kernels/peak.h"
#include "kernels/simd_tanh.h"
#include "kernels/simd_transpose.h"
#endif

namespace ir2l::kernels {

#if !defined(IR2L_KERNELS_AVX512)

bool bf16_avx512bf16_available() { return false; }
bool bf16_amx_available() { return false; }
bool bf16_gemm_hardware(const GemmArgs&, bool) { return false; }
double bf16_unit_peak_gflops(Bf16Path, int, double, int) { return 0.0; }

#else

namespace {

using namespace simd;

std::uint64_t xcr0() {
  std::uint32_t lo = 0, hi = 0;
  __asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
  return (static_cast<std::uint64_t>(hi) << 32) | lo;
}

struct CpuBf16 {
  bool avx512bf16 = false, amx = false;
};

CpuBf16 detect() {
  CpuBf16 c;
  unsigned a = 0, b = 0, cx = 0, d = 0;
  if (!__get_cpuid(1, &a, &b, &cx, &d) || !(cx & (1u << 27))) return c;  // OSXSAVE
  const std::uint64_t x = xcr0();
  const bool zmm_state = (x & 0xE6u) == 0xE6u;  // SSE, AVX, opmask, ZMM_Hi256, Hi16_ZMM
  if (!__get_cpuid_count(7, 0, &a, &b, &cx, &d)) return c;
  const bool f = b & (1u << 16), bw = b & (1u << 30), vl = b & (1u << 31);
  const bool amx_tile = d & (1u << 24), amx_bf16 = d & (1u << 22);
  unsigned a1 = 0, b1 = 0, c1 = 0, d1 = 0;
  const bool bf16 = __get_cpuid_count(7, 1, &a1, &b1, &c1, &d1) && (a1 & (1u << 5));
  c.avx512bf16 = zmm_state && f && bw && vl && bf16;
  if (zmm_state && f && amx_tile && amx_bf16 && (x & (3ull << 17)) == (3ull << 17)) {
    // Linux: the tile data state must be requested once per process (ARCH_REQ_XCOMP_PERM)
    constexpr long kReqXcompPerm = 0x1023, kXfeatureXtiledata = 18;
    c.amx = syscall(SYS_arch_prctl, kReqXcompPerm, kXfeatureXtiledata) == 0;
  }
  return c;
}

const CpuBf16& cpu() {
  static const CpuBf16 c = detect();
  return c;
}

inline float op_a(const GemmArgs& g, int m, int k) {
  return g.trans_a ? g.A[static_cast<long>(k) * g.lda + m] : g.A[static_cast<long>(m) * g.lda + k];
}
inline float op_b(const GemmArgs& g, int k, int n) {
  return g.trans_b ? g.B[static_cast<long>(n) * g.ldb + k] : g.B[static_cast<long>(k) * g.ldb + n];
}
// BF16 bits of op(A)[m][k] / op(B)[k][n], zero outside the matrix (the padding)
inline std::uint32_t bits_a(const GemmArgs& g, int m, int k) {
  return m < g.M && k < g.K ? bf16_bits(op_a(g, m, k)) : 0u;
}
inline std::uint32_t bits_b(const GemmArgs& g, int k, int n) {
  return k < g.K && n < g.N ? bf16_bits(op_b(g, k, n)) : 0u;
}

// the start of an accumulator row of up to 16 columns: C (accumulate), the row's bias, the columns'
// bias (bias_cols), or +0
inline __m512 acc_start(const GemmArgs& g, int m, int n0, int cols) {
  if (g.accumulate) return _mm512_maskz_loadu_ps(mask_n(cols), g.C + static_cast<long>(m) * g.ldc + n0);
  if (g.bias_cols != nullptr) return _mm512_maskz_loadu_ps(mask_n(cols), g.bias_cols + n0);
  return g.bias != nullptr ? _mm512_set1_ps(g.bias[m]) : _mm512_setzero_ps();
}

// +0, activation, masked store of one accumulator row of up to 16 columns
inline void acc_finish(const GemmArgs& g, __m512 v, int m, int n0, int cols) {
  v = _mm512_add_ps(v, _mm512_setzero_ps());
  if (g.act == Activation::kTanh) v = vtanh(v);
  _mm512_mask_storeu_ps(g.C + static_cast<long>(m) * g.ldc + n0, mask_n(cols), v);
}

template <class F>
void run_tasks(int tasks, bool parallel, F&& f) {
  if (parallel && tasks > 1 && omp_get_max_threads() > 1) {
#pragma omp parallel for schedule(dynamic, 1)
    for (int t = 0; t < tasks; ++t) f(t);
  } else {
    for (int t = 0; t < tasks; ++t) f(t);
  }
}

// ---- AVX512-BF16: 12 rows x 32 columns, 24 zmm accumulators, one K pair per step -------------------
constexpr int kMr = 12, kNr = 32;

__attribute__((target("avx512f,avx512bw,avx512vl,avx512bf16"))) void avx512bf16_block(const GemmArgs& g, int kp,
                                                                                      const std::uint32_t* ap,
                                                                                      const std::uint32_t* bp, int m0,
                                                                                      int n0) {
  const int rows = std::min(kMr, g.M - m0), cols = std::min(kNr, g.N - n0);
  __m512 acc[kMr][2];
#pragma GCC unroll 12
  for (int r = 0; r < kMr; ++r) {
    const int m = std::min(m0 + r, g.M - 1);  // padded rows: any valid start, never stored
    acc[r][0] = acc_start(g, m, n0, cols);
    acc[r][1] = acc_start(g, m, n0 + 16, cols - 16);
  }
  for (int k = 0; k < kp; ++k) {
    const __m512i b0 = _mm512_loadu_si512(bp + k * kNr), b1 = _mm512_loadu_si512(bp + k * kNr + 16);
#pragma GCC unroll 12
    for (int r = 0; r < kMr; ++r) {
      const __m512i a = _mm512_set1_epi32(static_cast<int>(ap[k * kMr + r]));
      acc[r][0] =
          _mm512_dpbf16_ps(acc[r][0], reinterpret_cast<const __m512bh&>(a), reinterpret_cast<const __m512bh&>(b0));
      acc[r][1] =
          _mm512_dpbf16_ps(acc[r][1], reinterpret_cast<const __m512bh&>(a), reinterpret_cast<const __m512bh&>(b1));
    }
  }
  for (int r = 0; r < rows; ++r) {
    acc_finish(g, acc[r][0], m0 + r, n0, cols);
    if (cols > 16) acc_finish(g, acc[r][1], m0 + r, n0 + 16, cols - 16);
  }
}

// ---- AVX512-BF16 packs, vectorised: each K pair (k, k + 1) as one 32-bit word, low half k + 1 and
// high half k (VDPBF16PS adds the high, odd-numbered element first); zeros for the padding -----------

// 16 floats rounded to BF16 (nearest even; NaN quietened as bf16_bits), the BF16 bits in the high half
// of each 32-bit lane (the low half is not cleared)
__attribute__((target("avx512f,avx512bw"))) inline __m512i round_high(__m512 x) {
  const __m512i u = _mm512_castps_si512(x);
  const __m512i lsb = _mm512_and_si512(_mm512_srli_epi32(u, 16), _mm512_set1_epi32(1));
  const __m512i r = _mm512_add_epi32(u, _mm512_add_epi32(lsb, _mm512_set1_epi32(0x7FFF)));
  const __mmask16 nan =
      _mm512_cmpgt_epu32_mask(_mm512_and_si512(u, _mm512_set1_epi32(0x7FFFFFFF)), _mm512_set1_epi32(0x7F800000));
  return _mm512_mask_or_epi32(r, nan, u, _mm512_set1_epi32(0x00400000));
}

// pairs of two rows: out[j] = (bf16(r0[j]) << 16) | bf16(r1[j]) for j < n, r1 == nullptr reading zeros
// (the padding pair of an odd K); lanes from n to 16 zero
__attribute__((target("avx512f,avx512bw"))) inline __m512i pair_rows(const float* r0, const float* r1, int n) {
  const __mmask16 m = mask_n(n);
  const __m512i h0 = round_high(_mm512_maskz_loadu_ps(m, r0));
  const __m512i h1 = r1 != nullptr ? round_high(_mm512_maskz_loadu_ps(m, r1)) : _mm512_setzero_si512();
  const __m512i v = _mm512_mask_blend_epi16(0xAAAAAAAAu, _mm512_srli_epi32(h1, 16), h0);
  return _mm512_maskz_mov_epi32(m, v);
}

// one row whose K elements are contiguous: pairs j0 .. j0 + 15 of it, word j = (bf16(x[2j]) << 16) |
// bf16(x[2j + 1]), x[K] and beyond read as zero
__attribute__((target("avx512f,avx512bw"))) inline __m512i row_pairs16(const float* x, int K, int j0) {
  // 32-bit word j of the result: 16-bit words 4j + 3 (the odd element's BF16) and 4j + 1 (the even's)
  alignas(64) static constexpr std::uint16_t kIdx[32] = {3,  1,  7,  5,  11, 9,  15, 13, 19, 17, 23,
                                                         21, 27, 25, 31, 29, 35, 33, 39, 37, 43, 41,
                                                         47, 45, 51, 49, 55, 53, 59, 57, 63, 61};
  const int k0 = 2 * j0;
  const __m512i lo = round_high(_mm512_maskz_loadu_ps(mask_n(K - k0), x + k0));
  const __m512i hi = round_high(_mm512_maskz_loadu_ps(mask_n(K - k0 - 16), x + k0 + 16));
  return _mm512_permutex2var_epi16(lo, _mm512_load_si512(kIdx), hi);
}

// a panel of `width` rows (12 of A or 32 of B) whose pairs are contiguous in memory (A not transposed,
// B transposed): rows [r0, rows) of x (leading dimension ld) into panel[k * width + r], 16 rows x 16
// pairs at a time through a register transpose
__attribute__((target("avx512f,avx512bw"))) void pack_contiguous(const float* x, long ld, int r0, int rows, int K,
                                                                 int width, std::uint32_t* panel) {
  const int kp = (K + 1) / 2;
  for (int j0 = 0; j0 < kp; j0 += 16) {
    const int nj = std::min(16, kp - j0);
    for (int g0 = 0; g0 < width; g0 += 16) {
      const int n = std::min(16, width - g0);  // rows of this group in the panel
      __m512 r[16], t[16];
#pragma GCC unroll 16
      for (int i = 0; i < 16; ++i) {
        const int row = r0 + g0 + i;
        r[i] = i < n && row < rows ? _mm512_castsi512_ps(row_pairs16(x + row * ld, K, j0)) : _mm512_setzero_ps();
      }
      transpose16x16(r, t);
      for (int j = 0; j < nj; ++j)
        _mm512_mask_storeu_epi32(panel + (j0 + j) * width + g0, mask_n(n), _mm512_castps_si512(t[j]));
    }
  }
}

// a panel whose pairs lie in two rows of x (A transposed, B not): columns [c0, cols) of rows 2k, 2k + 1
__attribute__((target("avx512f,avx512bw"))) void pack_row_pairs(const float* x, long ld, int c0, int cols, int K,
                                                                int width, std::uint32_t* panel) {
  constexpr int kAhead = 8;  // pairs: the rows are far apart (ld), too far for the hardware prefetcher
  const int kp = (K + 1) / 2, n = std::min(width, cols - c0);
  for (int k = 0; k < kp; ++k) {
    const float* e = x + 2L * k * ld + c0;
    const float* o = 2 * k + 1 < K ? e + ld : nullptr;
    if (2 * (k + kAhead) + 1 < K)
      for (int v = 0; v < n; v += 16) {
        _mm_prefetch(reinterpret_cast<const char*>(e + 2L * kAhead * ld + v), _MM_HINT_T0);
        _mm_prefetch(reinterpret_cast<const char*>(e + (2L * kAhead + 1) * ld + v), _MM_HINT_T0);
      }
    for (int v = 0; v < width; v += 16)
      _mm512_mask_storeu_epi32(panel + k * width + v, mask_n(width - v), pair_rows(e + v, o ? o + v : nullptr, n - v));
  }
}

void gemm_avx512bf16(const GemmArgs& g, bool parallel) {
  thread_local AlignedVector<std::uint32_t> packed_a;
  const int kp = (g.K + 1) / 2;  // K pairs (the last one padded with a zero when K is odd)
  const int n_mb = (g.M + kMr - 1) / kMr, n_nb = (g.N + kNr - 1) / kNr;
  packed_a.resize(static_cast<std::size_t>(n_mb) * kp * kMr);
  std::uint32_t* pa = packed_a.data();
  run_tasks(n_mb, parallel, [&](int mb) {
    std::uint32_t* ap = pa + static_cast<long>(mb) * kp * kMr;
    if (g.trans_a)  // A[k][m]
      pack_row_pairs(g.A, g.lda, mb * kMr, g.M, g.K, kMr, ap);
    else
      pack_contiguous(g.A, g.lda, mb * kMr, g.M, g.K, kMr, ap);
  });
  // a task: packs one B panel into its own buffer (it stays in L2) and runs a run of row blocks on it
  const int threads = parallel ? omp_get_max_threads() : 1;
  const int chunks = std::clamp((4 * threads + n_nb - 1) / n_nb, 1, n_mb);
  const int per = (n_mb + chunks - 1) / chunks;
  run_tasks(n_nb * chunks, parallel, [&](int t) {
    thread_local AlignedVector<std::uint32_t> packed_b;
    const int nb = t / chunks, ch = t % chunks;
    packed_b.resize(static_cast<std::size_t>(kp) * kNr);
    std::uint32_t* bp = packed_b.data();
    if (g.trans_b)  // B[n][k]
      pack_contiguous(g.B, g.ldb, nb * kNr, g.N, g.K, kNr, bp);
    else
      pack_row_pairs(g.B, g.ldb, nb * kNr, g.N, g.K, kNr, bp);
    for (int mb = ch * per; mb < std::min(n_mb, (ch + 1) * per); ++mb)
      avx512bf16_block(g, kp, pa + static_cast<long>(mb) * kp * kMr, bp, mb * kMr, nb * kNr);
  });
}

// ---- AMX: 32 x 32 blocks as 2 x 2 accumulator tiles (tmm0-3), A tiles tmm4-5, B tiles tmm6-7 ------
constexpr int kT = 16;   // tile rows, and FP32 columns of a tile
constexpr int kKt = 32;  // BF16 elements of K per tile row

struct alignas(64) TileConfig {
  std::uint8_t palette = 1, start_row = 0;
  std::uint8_t reserved[14] = {};
  std::uint16_t colsb[16] = {};
  std::uint8_t rows[16] = {};
};

struct AmxPacks {
  AlignedVector<std::uint16_t> a, b;
};

// A: [16-row block][K chunk][16 rows][32 k] ; B (VNNI): [16-column block][K chunk][16 pairs][16 cols][2]
__attribute__((target("avx512f,avx512bw,avx512vl,amx-tile,amx-bf16"))) void amx_block(
    const GemmArgs& g, int kc, const std::uint16_t* a0, const std::uint16_t* a1, const std::uint16_t* b0,
    const std::uint16_t* b1, int m0, int n0) {
  alignas(64) float tile[4][kT][kT];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int r = 0; r < kT; ++r) {
        const int m = m0 + i * kT + r, n = n0 + j * kT;
        const int cols = std::min(kT, g.N - n);
        _mm512_store_ps(tile[2 * i + j][r], m < g.M && cols > 0 ? acc_start(g, m, n, cols) : _mm512_setzero_ps());
      }
  constexpr long kStride = kT * sizeof(float);  // 64 bytes per tile row, every tile
  _tile_loadd(0, tile[0], kStride);
  _tile_loadd(1, tile[1], kStride);
  _tile_loadd(2, tile[2], kStride);
  _tile_loadd(3, tile[3], kStride);
  constexpr long kChunk = kT * kKt;  // BF16 elements of one packed tile
  for (int k = 0; k < kc; ++k) {
    _tile_loadd(4, a0 + k * kChunk, 64);
    _tile_loadd(5, a1 + k * kChunk, 64);
    _tile_loadd(6, b0 + k * kChunk, 64);
    _tile_loadd(7, b1 + k * kChunk, 64);
    _tile_dpbf16ps(0, 4, 6);
    _tile_dpbf16ps(1, 4, 7);
    _tile_dpbf16ps(2, 5, 6);
    _tile_dpbf16ps(3, 5, 7);
  }
  _tile_stored(0, tile[0], kStride);
  _tile_stored(1, tile[1], kStride);
  _tile_stored(2, tile[2], kStride);
  _tile_stored(3, tile[3], kStride);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int r = 0; r < kT; ++r) {
        const int m = m0 + i * kT + r, n = n0 + j * kT;
        if (m < g.M && n < g.N) acc_finish(g, _mm512_load_ps(tile[2 * i + j][r]), m, n, std::min(kT, g.N - n));
      }
}

__attribute__((target("amx-tile"))) void amx_begin() {
  TileConfig cfg;
  for (int t = 0; t < 8; ++t) {
    cfg.rows[t] = kT;
    cfg.colsb[t] = 64;
  }
  _tile_loadconfig(&cfg);
}
__attribute__((target("amx-tile"))) void amx_end() { _tile_release(); }

void gemm_amx(const GemmArgs& g, bool parallel) {
  thread_local AmxPacks s;
  const int kc = (g.K + kKt - 1) / kKt;
  const int n_mb = (g.M + 2 * kT - 1) / (2 * kT) * 2, n_nb = (g.N + 2 * kT - 1) / (2 * kT) * 2;  // 16-blocks
  constexpr long kChunk = kT * kKt;
  s.a.resize(static_cast<std::size_t>(n_mb) * kc * kChunk);
  s.b.resize(static_cast<std::size_t>(n_nb) * kc * kChunk);
  std::uint16_t* pa = s.a.data();
  std::uint16_t* pb = s.b.data();
  run_tasks(n_mb, parallel, [&](int mb) {
    for (int k = 0; k < kc; ++k) {
      std::uint16_t* t = pa + (static_cast<long>(mb) * kc + k) * kChunk;
      for (int r = 0; r < kT; ++r)
        for (int e = 0; e < kKt; ++e) t[r * kKt + e] = static_cast<std::uint16_t>(bits_a(g, mb * kT + r, k * kKt + e));
    }
  });
  run_tasks(n_nb, parallel, [&](int nb) {
    for (int k = 0; k < kc; ++k) {
      std::uint16_t* t = pb + (static_cast<long>(nb) * kc + k) * kChunk;
      for (int p = 0; p < kT; ++p)
        for (int c = 0; c < kT; ++c)
          for (int h = 0; h < 2; ++h)
            t[(p * kT + c) * 2 + h] = static_cast<std::uint16_t>(bits_b(g, k * kKt + 2 * p + h, nb * kT + c));
    }
  });
  const int bm = n_mb / 2, bn = n_nb / 2;  // 32 x 32 blocks
  auto block = [&](int t) {
    const int i = t % bm, j = t / bm;
    amx_block(g, kc, pa + static_cast<long>(2 * i) * kc * kChunk, pa + static_cast<long>(2 * i + 1) * kc * kChunk,
              pb + static_cast<long>(2 * j) * kc * kChunk, pb + static_cast<long>(2 * j + 1) * kc * kChunk, 2 * i * kT,
              2 * j * kT);
  };
  const int tasks = bm * bn;
  if (parallel && tasks > 1 && omp_get_max_threads() > 1) {
#pragma omp parallel
    {
      amx_begin();
#pragma omp for schedule(dynamic, 1)
      for (int t = 0; t < tasks; ++t) block(t);
      amx_end();
    }
  } else {
    amx_begin();
    for (int t = 0; t < tasks; ++t) block(t);
    amx_end();
  }
}

// ---- peak probes: no memory traffic, independent accumulators ----------------------------------------
__attribute__((target("avx512f,avx512bw,avx512vl,avx512bf16"), noipa)) float dp_chains(long iters) {
  __m512 acc[12];
  for (int c = 0; c < 12; ++c) acc[c] = _mm512_set1_ps(static_cast<float>(c));
  const __m512i a = _mm512_set1_epi32(0x3F803F80), b = _mm512_set1_epi32(0x3A803A80);  // 1.0, ~1e-3
  for (long i = 0; i < iters; ++i) {
#pragma GCC unroll 12
    for (int c = 0; c < 12; ++c)
      acc[c] = _mm512_dpbf16_ps(acc[c], reinterpret_cast<const __m512bh&>(a), reinterpret_cast<const __m512bh&>(b));
  }
  __m512 s = acc[0];
  for (int c = 1; c < 12; ++c) s = _mm512_add_ps(s, acc[c]);
  return _mm512_reduce_add_ps(s);
}
constexpr double kDpFlops = 12.0 * 16 * 2 * 2;  // per iteration: 12 instructions x 16 lanes x 2 MACs

__attribute__((target("avx512f,amx-tile,amx-bf16"), noipa)) float tdp_chains(long iters) {
  alignas(64) std::uint16_t src[kT * kKt];
  for (int i = 0; i < kT * kKt; ++i) src[i] = 0x3A80;
  alignas(64) float out[kT * kT];
  amx_begin();
  _tile_zero(0);
  _tile_zero(1);
  _tile_zero(2);
  _tile_zero(3);
  _tile_loadd(4, src, 64);
  _tile_loadd(5, src, 64);
  _tile_loadd(6, src, 64);
  _tile_loadd(7, src, 64);
  for (long i = 0; i < iters; ++i) {
    _tile_dpbf16ps(0, 4, 6);
    _tile_dpbf16ps(1, 4, 7);
    _tile_dpbf16ps(2, 5, 6);
    _tile_dpbf16ps(3, 5, 7);
  }
  _tile_stored(0, out, 64);
  amx_end();
  return out[0];
}
constexpr double kTdpFlops = 4.0 * kT * kT * kKt * 2;  // per iteration: 4 tiles of 16 x 16 x 32 MACs

double probe_once(Bf16Path path, int threads, long iters) {
  std::vector<float> sink(static_cast<std::size_t>(threads), 0.0f);
  const auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel num_threads(threads)
  sink[static_cast<std::size_t>(omp_get_thread_num())] = path == Bf16Path::kAmx ? tdp_chains(iters) : dp_chains(iters);
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  volatile float keep = sink[0];
  (void)keep;
  return (path == Bf16Path::kAmx ? kTdpFlops : kDpFlops) * static_cast<double>(iters) * threads / sec / 1e9;
}

}  // namespace

double bf16_unit_peak_gflops(Bf16Path path, int threads, double seconds, int repeats) {
  if (path == Bf16Path::kEmulated || !bf16_path_available(path) || threads < 1 || repeats < 1) return 0.0;
  return calibrated_median([&](long iters) { return probe_once(path, threads, iters); }, 1 << 12, seconds, repeats);
}

bool bf16_avx512bf16_available() { return cpu().avx512bf16; }
bool bf16_amx_available() { return cpu().amx; }

bool bf16_gemm_hardware(const GemmArgs& g, bool parallel) {
  switch (bf16_active_path()) {
    case Bf16Path::kAmx:
      gemm_amx(g, parallel);
      return true;
    case Bf16Path::kAvx512Bf16:
      gemm_avx512bf16(g, parallel);
      return true;
    case Bf16Path::kEmulated:
      break;
  }
  return false;
}

#endif

}  // namespace ir2l::kernels
