// Fast GEMM: packing, micro-kernel, task grid. See gemm.h for the contract.
#include "kernels/gemm.h"

#include <omp.h>
#include <xmmintrin.h>

#include <algorithm>
#include <cmath>

#include "common/aligned.h"
#include "kernels/bf16_gemm_hw.h"
#include "kernels/check.h"
#include "kernels/simd.h"
#include "kernels/simd_tanh.h"
#include "kernels/simd_transpose.h"

namespace ir2l::kernels {
namespace {

using namespace simd;

#if defined(IR2L_KERNELS_AVX512)
constexpr int kMR = 12, kNV = 2;
#elif defined(IR2L_KERNELS_AVX2)
constexpr int kMR = 6, kNV = 2;
#else
constexpr int kMR = 4, kNV = 4;
#endif
constexpr int kNR = kNV * kVW;  // columns per micro-panel
// K blocking: a K up to kKFull is accumulated whole in registers (one pass, C written once with the
// bias and activation fused); longer reductions (dW over the batch) run in blocks of kKC.
constexpr int kKFull = 1024;
constexpr int kKC = 512;
inline int k_block(int K) { return K <= kKFull ? K : kKC; }
constexpr int kPanelsPerTile = std::max(1, 128 / kNR);
constexpr int kNC = kPanelsPerTile * kNR;  // columns per task tile
constexpr int kPfB = 8;                    // B prefetch distance (k steps)

#if defined(IR2L_KERNELS_AVX512)
// t[j][i] = src[i * ld + j] for i < rows (zero rows past `rows`), j < 16: a 16 x 16 in-register
// transpose (the transposing packs of dW = dZ·Xᵀ move whole cache lines instead of single floats)
inline void transpose16(const float* src, long ld, int rows, __m512 t[16]) {
  __m512 r[16];
#pragma GCC unroll 16
  for (int i = 0; i < 16; ++i) r[i] = i < rows ? _mm512_loadu_ps(src + i * ld) : _mm512_setzero_ps();
  transpose16x16(r, t);
}
#endif

// ap[k][r] = op(A)[m0 + r][k0 + k], zero rows past `rows`
void pack_a(const GemmArgs& g, int m0, int rows, int k0, int kc, float* ap) {
  if (!g.trans_a) {
    int kv = 0;
#if defined(IR2L_KERNELS_AVX512)
    static_assert(kMR <= 16);
    for (; kv + 16 <= kc; kv += 16) {
      __m512 t[16];
      transpose16(g.A + static_cast<long>(m0) * g.lda + k0 + kv, g.lda, rows, t);
#pragma GCC unroll 16
      for (int j = 0; j < 16; ++j) _mm512_mask_storeu_ps(ap + (kv + j) * kMR, __mmask16((1u << kMR) - 1u), t[j]);
    }
#endif
    for (int r = 0; r < kMR; ++r) {
      if (r < rows) {
        const float* src = g.A + static_cast<long>(m0 + r) * g.lda + k0;
        for (int k = kv; k < kc; ++k) ap[k * kMR + r] = src[k];
      } else {
        for (int k = kv; k < kc; ++k) ap[k * kMR + r] = 0.0f;
      }
    }
  } else {
    for (int k = 0; k < kc; ++k) {
      const float* src = g.A + static_cast<long>(k0 + k) * g.lda + m0;
      for (int r = 0; r < kMR; ++r) ap[k * kMR + r] = r < rows ? src[r] : 0.0f;
    }
  }
}

// bp[p][k][c] = op(B)[k0 + k][n0 + p*NR + c], zero columns past `cols`
void pack_b(const GemmArgs& g, int k0, int kc, int n0, int cols, float* bp) {
  const int panels = (cols + kNR - 1) / kNR;
  for (int p = 0; p < panels; ++p) {
    float* dst = bp + static_cast<long>(p) * kc * kNR;
    const int c0 = p * kNR;
    const int nc = std::min(kNR, cols - c0);
    if (!g.trans_b) {
      for (int k = 0; k < kc; ++k) {
        const float* src = g.B + static_cast<long>(k0 + k) * g.ldb + n0 + c0;
        float* d = dst + k * kNR;
        if (nc == kNR) {
          for (int c = 0; c < kNR; ++c) d[c] = src[c];
        } else {
          for (int c = 0; c < kNR; ++c) d[c] = c < nc ? src[c] : 0.0f;
        }
      }
    } else {
      int kv = 0;
#if defined(IR2L_KERNELS_AVX512)
      static_assert(kNR % 16 == 0);
      for (; kv + 16 <= kc; kv += 16) {
        for (int c16 = 0; c16 < kNR; c16 += 16) {
          __m512 t[16];
          transpose16(g.B + static_cast<long>(n0 + c0 + c16) * g.ldb + k0 + kv, g.ldb, std::max(0, nc - c16), t);
#pragma GCC unroll 16
          for (int j = 0; j < 16; ++j) _mm512_storeu_ps(dst + (kv + j) * kNR + c16, t[j]);
        }
      }
#endif
      for (int c = 0; c < kNR; ++c) {
        if (c < nc) {
          const float* src = g.B + static_cast<long>(n0 + c0 + c) * g.ldb + k0;
          for (int k = kv; k < kc; ++k) dst[k * kNR + c] = src[k];
        } else {
          for (int k = kv; k < kc; ++k) dst[k * kNR + c] = 0.0f;
        }
      }
    }
  }
}

// MXCSR with flush-to-zero (bit 15) and denormals-are-zero (bit 6): the BF16 units' own rules, set
// around the emulation's K loop only (the epilogue's tanh runs in the caller's mode, as on AMX)
constexpr unsigned kFtzDaz = 0x8040u;

// one multiply-add of the micro-kernel. The portable scalar build has no FMA instruction: its FP32
// path multiplies and adds, and its BF16 path calls std::fma, since the defined order is fused (a
// product of BF16 numbers is exact, but one below FLT_MIN is flushed before an unfused add)
template <bool kBf16>
inline V fma_step(V a, V b, V c) {
#if defined(IR2L_KERNELS_SCALAR)
  if constexpr (kBf16) return std::fma(a, b, c);
#endif
  return vfma(a, b, c);
}

// C block [rows][cols] (rows <= MR, cols <= NR) from packed ap [kc][MR], bp [kc][NR]
// bias: per row (bias[r]); bias_cols: per column (bias_cols[c]); at most one is set
// kBf16: ap and bp hold BF16-rounded values; the K loop runs with FTZ and DAZ, and the last K block
// adds +0 (kernels/bf16.h): the emulation of the BF16 units, bit for bit
template <bool kBf16>
inline void micro_kernel(int kc, const float* __restrict ap, const float* __restrict bp, float* __restrict c, int ldc,
                         int rows, int cols, const float* bias, const float* bias_cols, bool first, bool last,
                         Activation act) {
  V acc[kMR][kNV];
  if (first && bias_cols != nullptr) {
    V bc[kNV];
#pragma GCC unroll 8
    for (int v = 0; v < kNV; ++v) bc[v] = vload_n(bias_cols + v * kVW, cols - v * kVW);
#pragma GCC unroll 16
    for (int r = 0; r < kMR; ++r)
#pragma GCC unroll 8
      for (int v = 0; v < kNV; ++v) acc[r][v] = bc[v];
  } else if (first) {
#pragma GCC unroll 16
    for (int r = 0; r < kMR; ++r) {
      const V b0 = (bias != nullptr && r < rows) ? vset1(bias[r]) : vzero();
#pragma GCC unroll 8
      for (int v = 0; v < kNV; ++v) acc[r][v] = b0;
    }
  } else {
#pragma GCC unroll 16
    for (int r = 0; r < kMR; ++r)
#pragma GCC unroll 8
      for (int v = 0; v < kNV; ++v)
        acc[r][v] = r < rows ? vload_n(c + static_cast<long>(r) * ldc + v * kVW, cols - v * kVW) : vzero();
  }
  unsigned csr = 0;
  if constexpr (kBf16) {
    csr = _mm_getcsr();
    _mm_setcsr(csr | kFtzDaz);
  }
  for (int k = 0; k < kc; ++k) {
#if !defined(IR2L_KERNELS_SCALAR)
    __builtin_prefetch(bp + (k + kPfB) * kNR, 0, 3);
#endif
    V b[kNV];
#pragma GCC unroll 8
    for (int v = 0; v < kNV; ++v) b[v] = vload(bp + k * kNR + v * kVW);
#pragma GCC unroll 16
    for (int r = 0; r < kMR; ++r) {
      const V a = vset1(ap[k * kMR + r]);
#pragma GCC unroll 8
      for (int v = 0; v < kNV; ++v) acc[r][v] = fma_step<kBf16>(a, b[v], acc[r][v]);
    }
  }
  if constexpr (kBf16) {
    if (last) {
#pragma GCC unroll 16
      for (int r = 0; r < kMR; ++r)
#pragma GCC unroll 8
        for (int v = 0; v < kNV; ++v) acc[r][v] = vadd(acc[r][v], vzero());
    }
    _mm_setcsr(csr);
  }
  if (last && act == Activation::kTanh) {
#pragma GCC unroll 16
    for (int r = 0; r < kMR; ++r)
#pragma GCC unroll 8
      for (int v = 0; v < kNV; ++v) acc[r][v] = vtanh(acc[r][v]);
  }
  if (cols == kNR) {
#pragma GCC unroll 16
    for (int r = 0; r < kMR; ++r)
      if (r < rows)
#pragma GCC unroll 8
        for (int v = 0; v < kNV; ++v) vstore(c + static_cast<long>(r) * ldc + v * kVW, acc[r][v]);
  } else {
    for (int r = 0; r < kMR; ++r)
      if (r < rows)
        for (int v = 0; v < kNV; ++v) vstore_n(c + static_cast<long>(r) * ldc + v * kVW, acc[r][v], cols - v * kVW);
  }
}

struct Scratch {
  AlignedVector<float> a, b, c;
};

Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

// one task: rows [m0, m1) x columns [n0, n0 + cols)
void run_task(const GemmArgs& g, int m0, int m1, int n0, int cols) {
  Scratch& s = scratch();
  const int kcb = k_block(g.K);
  const int kc_max = kcb;
  const std::size_t need_b = static_cast<std::size_t>(kc_max) * kNC;
  if (g.packed_b == nullptr && s.b.size() < need_b) s.b.resize(need_b);
  const int mpad = (g.M + kMR - 1) / kMR * kMR;
  const int panels = (cols + kNR - 1) / kNR;
  // A wide C (large ldc) puts the micro-kernel's rows 4 KiB-aliased in L1 and on many pages: the
  // task then works on a compact copy of its C block (ld = NC + 16) and writes it back at the end.
  // (only when C is revisited, i.e. with several K blocks; a single pass writes C once)
  const bool staged = g.K > kcb && g.ldc > kNC + 64;
  const int ldt = kNC + 16;
  float* cbase = g.C + static_cast<long>(m0) * g.ldc + n0;
  int ldc = g.ldc;
  if (staged) {
    const std::size_t need_c = static_cast<std::size_t>(m1 - m0) * ldt;
    if (s.c.size() < need_c) s.c.resize(need_c);
    if (g.accumulate)
      for (int r = 0; r < m1 - m0; ++r)
        std::copy(cbase + static_cast<long>(r) * g.ldc, cbase + static_cast<long>(r) * g.ldc + cols,
                  s.c.data() + static_cast<long>(r) * ldt);
    cbase = s.c.data();
    ldc = ldt;
  }
  for (int k0 = 0; k0 < g.K; k0 += kcb) {
    const int kc = std::min(kcb, g.K - k0);
    const bool first = k0 == 0 && !g.accumulate;
    const bool last = k0 + kc == g.K;
    // the tile's B panels: packed here, or the caller's (one K block: panel q at q * K * NR)
    const float* btile = s.b.data();
    if (g.packed_b != nullptr)
      btile = g.packed_b + static_cast<long>(n0 / kNR) * g.K * kNR;
    else {
      pack_b(g, k0, kc, n0, cols, s.b.data());
      if (g.precision == Precision::kBf16)
        bf16_round_inplace(s.b.data(), static_cast<std::size_t>((cols + kNR - 1) / kNR) * kc * kNR);
    }
    // one A panel (MR x kc) against every B micro-panel of the tile (the packed tile stays in L2)
    for (int m = m0; m < m1; m += kMR) {
      const int rows = std::min(kMR, m1 - m);
      const float* ap = g.packed_a + static_cast<long>(k0) * mpad + static_cast<long>(m / kMR) * kc * kMR;
      const float* bias = (first && g.bias != nullptr) ? g.bias + m : nullptr;
      for (int p = 0; p < panels; ++p) {
        const int pc = std::min(kNR, cols - p * kNR);
        const float* bp = btile + static_cast<long>(p) * kc * kNR;
        const float* bias_cols = (first && g.bias_cols != nullptr) ? g.bias_cols + n0 + p * kNR : nullptr;
        float* c = cbase + static_cast<long>(m - m0) * ldc + p * kNR;
        if (g.precision == Precision::kBf16)
          micro_kernel<true>(kc, ap, bp, c, ldc, rows, pc, bias, bias_cols, first, last, g.act);
        else
          micro_kernel<false>(kc, ap, bp, c, ldc, rows, pc, bias, bias_cols, first, last, g.act);
      }
    }
  }
  if (staged)
    for (int r = 0; r < m1 - m0; ++r)
      std::copy(s.c.data() + static_cast<long>(r) * ldt, s.c.data() + static_cast<long>(r) * ldt + cols,
                g.C + static_cast<long>(m0 + r) * g.ldc + n0);
}

}  // namespace

std::size_t packed_a_size(int M, int K) {
  return static_cast<std::size_t>((M + kMR - 1) / kMR * kMR) * static_cast<std::size_t>(K);
}

// layout: K blocks (k_block(K)); inside one, the M blocks of MR rows, each [kc][MR]
void pack_a_matrix(const GemmArgs& g, float* out, bool parallel) {
  require_ptr(out, "pack_a_matrix", "out");
  const int kcb = k_block(g.K);
  const int n_mb = (g.M + kMR - 1) / kMR, n_kb = (g.K + kcb - 1) / kcb;
  const int mpad = n_mb * kMR;
  const int jobs = n_mb * n_kb;
#pragma omp parallel for schedule(static) if (parallel && jobs > 8)
  for (int j = 0; j < jobs; ++j) {
    const int kb = j / n_mb, mb = j % n_mb;
    const int k0 = kb * kcb, kc = std::min(kcb, g.K - k0), m = mb * kMR;
    float* ap = out + static_cast<long>(k0) * mpad + static_cast<long>(mb) * kc * kMR;
    pack_a(g, m, std::min(kMR, g.M - m), k0, kc, ap);
    if (g.precision == Precision::kBf16) bf16_round_inplace(ap, static_cast<std::size_t>(kc) * kMR);
  }
}

int gemm_row_block() { return kMR; }
int gemm_col_block() { return kNR; }

int gemm_max_packed_b_k() { return kKFull; }

std::size_t packed_b_size(int N, int K) {
  return static_cast<std::size_t>((N + kNR - 1) / kNR * kNR) * static_cast<std::size_t>(K);
}

// layout: panel q (columns q*NR ..) at q * K * NR, each [K][NR] (pack_b's layout for the whole of N)
void pack_b_matrix(const GemmArgs& g, float* out) {
  require_ptr(out, "pack_b_matrix", "out");
  require_positive(g.N, "pack_b_matrix", "N");
  require_positive(g.K, "pack_b_matrix", "K");
  require(g.K <= kKFull, "pack_b_matrix", "K must be <= gemm_max_packed_b_k() (one K block)");
  if (!g.trans_b)
    require_matrix(g.B, g.K, g.N, g.ldb, "pack_b_matrix", "B");
  else
    require_matrix(g.B, g.N, g.K, g.ldb, "pack_b_matrix", "B (transposed)");
  pack_b(g, 0, g.K, 0, g.N, out);
  if (g.precision == Precision::kBf16) bf16_round_inplace(out, packed_b_size(g.N, g.K));
}

void gemm_rows(const GemmArgs& g, int m0, int m1) {
  require(g.packed_a != nullptr, "gemm_rows", "packed_a must be set");
  require(m0 >= 0 && m0 <= m1 && m1 <= g.M && m0 % kMR == 0, "gemm_rows", "row range [m0, m1) out of range");
  if (m0 == m1) return;
  for (int n0 = 0; n0 < g.N; n0 += kNC) run_task(g, m0, m1, n0, std::min(kNC, g.N - n0));
}

void check_gemm(const GemmArgs& g, const char* fn) {
  require_positive(g.M, fn, "M (output rows)");
  require_positive(g.N, fn, "N (output columns)");
  require_positive(g.K, fn, "K (inner dimension)");
  if (g.packed_a == nullptr) {
    if (!g.trans_a)
      require_matrix(g.A, g.M, g.K, g.lda, fn, "A");
    else
      require_matrix(g.A, g.K, g.M, g.lda, fn, "A (transposed)");
  }
  if (g.packed_b == nullptr) {
    if (!g.trans_b)
      require_matrix(g.B, g.K, g.N, g.ldb, fn, "B");
    else
      require_matrix(g.B, g.N, g.K, g.ldb, fn, "B (transposed)");
  }
  require_matrix(g.C, g.M, g.N, g.ldc, fn, "C");
  require(!(g.accumulate && g.bias != nullptr), fn, "bias must be null when accumulating");
  require(!(g.accumulate && g.bias_cols != nullptr), fn, "bias_cols must be null when accumulating");
  require(!(g.bias != nullptr && g.bias_cols != nullptr), fn, "bias and bias_cols are exclusive");
  require(g.packed_b == nullptr || g.K <= kKFull, fn, "packed_b needs K <= gemm_max_packed_b_k()");
}

void gemm(const GemmArgs& g_in, bool parallel) {
  check_gemm(g_in, "gemm");
  if (g_in.precision == Precision::kBf16 && g_in.packed_a == nullptr && g_in.packed_b == nullptr &&
      bf16_gemm_hardware(g_in, parallel))
    return;
  GemmArgs g = g_in;
  if (g.packed_a == nullptr) {
    Scratch& s = scratch();  // the calling thread's buffer, shared read-only with the team below
    const std::size_t need = packed_a_size(g.M, g.K);
    if (s.a.size() < need) s.a.resize(need);
    pack_a_matrix(g, s.a.data(), parallel);
    g.packed_a = s.a.data();
  }
  const int n_tiles = (g.N + kNC - 1) / kNC;
  const int n_mblocks = (g.M + kMR - 1) / kMR;
  // the task grid only balances load; results do not depend on it
  const int threads = parallel ? omp_get_max_threads() : 1;
  const int want = threads > 1 ? 4 * threads : 1;
  const int row_chunks = std::clamp((want + n_tiles - 1) / n_tiles, 1, n_mblocks);
  const int mblocks_per_chunk = (n_mblocks + row_chunks - 1) / row_chunks;
  const int rows_per_chunk = mblocks_per_chunk * kMR;
  const int n_chunks = (g.M + rows_per_chunk - 1) / rows_per_chunk;
  const int tasks = n_tiles * n_chunks;
  auto task = [&](int t) {
    const int tile = t % n_tiles, chunk = t / n_tiles;
    const int n0 = tile * kNC;
    const int m0 = chunk * rows_per_chunk;
    run_task(g, m0, std::min(g.M, m0 + rows_per_chunk), n0, std::min(kNC, g.N - n0));
  };
  if (parallel && threads > 1 && tasks > 1) {
#pragma omp parallel for schedule(dynamic, 1)
    for (int t = 0; t < tasks; ++t) task(t);
  } else {
    for (int t = 0; t < tasks; ++t) task(t);
  }
}

}  // namespace ir2l::kernels
