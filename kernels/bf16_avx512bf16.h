// The AVX512-BF16 micro-kernel and its packs (internal to kernels/: bf16_gemm_hw.cc runs whole GEMMs
// on them, bf16_packed_hw.cc the packed towers' operands), and the accumulator start and finish that
// the AMX path shares. Every function follows the order of kernels/bf16.h: K in pairs, the pair's
// odd element first (VDPBF16PS), so the packs swap the halves of every pair; zeros for the padding.
// Only in builds that target AVX-512 (IR2L_KERNELS_AVX512).
#pragma once

#if defined(IR2L_KERNELS_AVX512)
#include <algorithm>
#include <cstdint>

#include "kernels/gemm.h"
#include "kernels/simd.h"
#include "kernels/simd_tanh.h"
#include "kernels/simd_transpose.h"

namespace ir2l::kernels::bf16_hw {

using namespace simd;

// the start of an accumulator row of up to 16 columns: C (accumulate), the row's bias, the columns'
// bias (bias_cols), or +0
static inline __m512 acc_start(const GemmArgs& g, int m, int n0, int cols) {
  if (g.accumulate) return _mm512_maskz_loadu_ps(mask_n(cols), g.C + static_cast<long>(m) * g.ldc + n0);
  if (g.bias_cols != nullptr) return _mm512_maskz_loadu_ps(mask_n(cols), g.bias_cols + n0);
  return g.bias != nullptr ? _mm512_set1_ps(g.bias[m]) : _mm512_setzero_ps();
}

// +0, activation, masked store of one accumulator row of up to 16 columns
static inline void acc_finish(const GemmArgs& g, __m512 v, int m, int n0, int cols) {
  v = _mm512_add_ps(v, _mm512_setzero_ps());
  if (g.act == Activation::kTanh) v = vtanh(v);
  _mm512_mask_storeu_ps(g.C + static_cast<long>(m) * g.ldc + n0, mask_n(cols), v);
}

// ---- AVX512-BF16: 12 rows x 32 columns, 24 zmm accumulators, one K pair per step -------------------
constexpr int kMr = 12, kNr = 32;

__attribute__((target("avx512f,avx512bw,avx512vl,avx512bf16"))) static void avx512bf16_block(const GemmArgs& g, int kp,
                                                                                             const std::uint32_t* ap,
                                                                                             const std::uint32_t* bp,
                                                                                             int m0, int n0) {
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
__attribute__((target("avx512f,avx512bw"))) static inline __m512i round_high(__m512 x) {
  const __m512i u = _mm512_castps_si512(x);
  const __m512i lsb = _mm512_and_si512(_mm512_srli_epi32(u, 16), _mm512_set1_epi32(1));
  const __m512i r = _mm512_add_epi32(u, _mm512_add_epi32(lsb, _mm512_set1_epi32(0x7FFF)));
  const __mmask16 nan =
      _mm512_cmpgt_epu32_mask(_mm512_and_si512(u, _mm512_set1_epi32(0x7FFFFFFF)), _mm512_set1_epi32(0x7F800000));
  return _mm512_mask_or_epi32(r, nan, u, _mm512_set1_epi32(0x00400000));
}

// pairs of two rows: out[j] = (bf16(r0[j]) << 16) | bf16(r1[j]) for j < n, r1 == nullptr reading zeros
// (the padding pair of an odd K); lanes from n to 16 zero
__attribute__((target("avx512f,avx512bw"))) static inline __m512i pair_rows(const float* r0, const float* r1, int n) {
  const __mmask16 m = mask_n(n);
  const __m512i h0 = round_high(_mm512_maskz_loadu_ps(m, r0));
  const __m512i h1 = r1 != nullptr ? round_high(_mm512_maskz_loadu_ps(m, r1)) : _mm512_setzero_si512();
  const __m512i v = _mm512_mask_blend_epi16(0xAAAAAAAAu, _mm512_srli_epi32(h1, 16), h0);
  return _mm512_maskz_mov_epi32(m, v);
}

// one row whose K elements are contiguous: pairs j0 .. j0 + 15 of it, word j = (bf16(x[2j]) << 16) |
// bf16(x[2j + 1]), x[K] and beyond read as zero
__attribute__((target("avx512f,avx512bw"))) static inline __m512i row_pairs16(const float* x, int K, int j0) {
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
__attribute__((target("avx512f,avx512bw"))) static void pack_contiguous(const float* x, long ld, int r0, int rows,
                                                                        int K, int width, std::uint32_t* panel) {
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
__attribute__((target("avx512f,avx512bw"))) static void pack_row_pairs(const float* x, long ld, int c0, int cols, int K,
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

// op(A)'s row block mb (rows mb * kMr ...) and op(B)'s column panel nb (columns nb * kNr ...) of g,
// as the micro-kernel reads them
static inline void pack_a_block(const GemmArgs& g, int mb, std::uint32_t* panel) {
  if (g.trans_a)  // A[k][m]
    pack_row_pairs(g.A, g.lda, mb * kMr, g.M, g.K, kMr, panel);
  else
    pack_contiguous(g.A, g.lda, mb * kMr, g.M, g.K, kMr, panel);
}
static inline void pack_b_panel(const GemmArgs& g, int nb, std::uint32_t* panel) {
  if (g.trans_b)  // B[n][k]
    pack_contiguous(g.B, g.ldb, nb * kNr, g.N, g.K, kNr, panel);
  else
    pack_row_pairs(g.B, g.ldb, nb * kNr, g.N, g.K, kNr, panel);
}

}  // namespace ir2l::kernels::bf16_hw
#endif
