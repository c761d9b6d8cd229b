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
#include "kernels/bf16_avx512bf16.h"
#include "kernels/peak.h"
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
using namespace bf16_hw;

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

template <class F>
void run_tasks(int tasks, bool parallel, F&& f) {
  if (parallel && tasks > 1 && omp_get_max_threads() > 1) {
#pragma omp parallel for schedule(dynamic, 1)
    for (int t = 0; t < tasks; ++t) f(t);
  } else {
    for (int t = 0; t < tasks; ++t) f(t);
  }
}

void gemm_avx512bf16(const GemmArgs& g, bool parallel) {
  thread_local AlignedVector<std::uint32_t> packed_a;
  const int kp = (g.K + 1) / 2;  // K pairs (the last one padded with a zero when K is odd)
  const int n_mb = (g.M + kMr - 1) / kMr, n_nb = (g.N + kNr - 1) / kNr;
  packed_a.resize(static_cast<std::size_t>(n_mb) * kp * kMr);
  std::uint32_t* pa = packed_a.data();
  run_tasks(n_mb, parallel, [&](int mb) { pack_a_block(g, mb, pa + static_cast<long>(mb) * kp * kMr); });
  // a task: packs one B panel into its own buffer (it stays in L2) and runs a run of row blocks on it
  const int threads = parallel ? omp_get_max_threads() : 1;
  const int chunks = std::clamp((4 * threads + n_nb - 1) / n_nb, 1, n_mb);
  const int per = (n_mb + chunks - 1) / chunks;
  run_tasks(n_nb * chunks, parallel, [&](int t) {
    thread_local AlignedVector<std::uint32_t> packed_b;
    const int nb = t / chunks, ch = t % chunks;
    packed_b.resize(static_cast<std::size_t>(kp) * kNr);
    std::uint32_t* bp = packed_b.data();
    pack_b_panel(g, nb, bp);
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
