// A 16 x 16 transpose of 32-bit elements held in sixteen AVX-512 registers (internal to kernels/):
// the transposing packs of the FP32 GEMM (gemm.cc) and of the AVX512-BF16 GEMM (bf16_gemm_hw.cc)
// move whole cache lines with it instead of single elements. AVX-512 builds only.
#pragma once

#include "kernels/simd.h"

#if defined(IR2L_KERNELS_AVX512)
namespace ir2l::kernels::simd {

// t[j] lane i = r[i] lane j (r is overwritten)
inline void transpose16x16(__m512 r[16], __m512 t[16]) {
  __m512 u[16];
#pragma GCC unroll 8
  for (int i = 0; i < 16; i += 2) {
    u[i] = _mm512_unpacklo_ps(r[i], r[i + 1]);
    u[i + 1] = _mm512_unpackhi_ps(r[i], r[i + 1]);
  }
#pragma GCC unroll 4
  for (int i = 0; i < 16; i += 4) {
    r[i] = _mm512_shuffle_ps(u[i], u[i + 2], 0x44);
    r[i + 1] = _mm512_shuffle_ps(u[i], u[i + 2], 0xEE);
    r[i + 2] = _mm512_shuffle_ps(u[i + 1], u[i + 3], 0x44);
    r[i + 3] = _mm512_shuffle_ps(u[i + 1], u[i + 3], 0xEE);
  }
  // r[4q + c] holds, in 128-bit lane L, column 4L + c of rows 4q..4q+3
#pragma GCC unroll 4
  for (int c = 0; c < 4; ++c) {
    u[c] = _mm512_shuffle_f32x4(r[c], r[4 + c], 0x88);      // lanes L=0,2 of rows 0-3 | 4-7
    u[4 + c] = _mm512_shuffle_f32x4(r[c], r[4 + c], 0xDD);  // lanes L=1,3
    u[8 + c] = _mm512_shuffle_f32x4(r[8 + c], r[12 + c], 0x88);
    u[12 + c] = _mm512_shuffle_f32x4(r[8 + c], r[12 + c], 0xDD);
  }
#pragma GCC unroll 4
  for (int c = 0; c < 4; ++c) {
    t[c] = _mm512_shuffle_f32x4(u[c], u[8 + c], 0x88);            // column c      (lane 0)
    t[8 + c] = _mm512_shuffle_f32x4(u[c], u[8 + c], 0xDD);        // column 8 + c  (lane 2)
    t[4 + c] = _mm512_shuffle_f32x4(u[4 + c], u[12 + c], 0x88);   // column 4 + c  (lane 1)
    t[12 + c] = _mm512_shuffle_f32x4(u[4 + c], u[12 + c], 0xDD);  // column 12 + c (lane 3)
  }
}

}  // namespace ir2l::kernels::simd
#endif
