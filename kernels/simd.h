// A thin SIMD layer: one float vector type `V` of kVW lanes and the handful of operations the kernels
// need. AVX-512 (16 lanes) when the compiler targets it, else AVX2+FMA (8 lanes), else one plain float
// (kVW = 1) — always the plain float when IR2L_FORCE_SCALAR is set. Internal to kernels/.
#pragma once

#include <cmath>

#if !defined(IR2L_FORCE_SCALAR) && defined(__AVX512F__)
#define IR2L_KERNELS_AVX512 1
// GCC 12 (PR 105593) warns -Wmaybe-uninitialized inside the AVX-512 headers' _mm512_undefined_*;
// the location is the header itself, so silencing it around the include is enough.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#elif !defined(IR2L_FORCE_SCALAR) && defined(__AVX2__) && defined(__FMA__)
#define IR2L_KERNELS_AVX2 1
#include <immintrin.h>
#else
#define IR2L_KERNELS_SCALAR 1
#endif

namespace ir2l::kernels::simd {

#if defined(IR2L_KERNELS_AVX512)
inline constexpr int kVW = 16;
inline constexpr const char* kIsa = "avx512";
using V = __m512;
inline __mmask16 mask_n(int n) {
  return n >= 16 ? __mmask16(0xFFFF) : (n <= 0 ? __mmask16(0) : __mmask16((1u << n) - 1u));
}
inline V vload(const float* p) { return _mm512_loadu_ps(p); }
inline void vstore(float* p, V a) { _mm512_storeu_ps(p, a); }
inline V vload_n(const float* p, int n) { return _mm512_maskz_loadu_ps(mask_n(n), p); }
inline void vstore_n(float* p, V a, int n) { _mm512_mask_storeu_ps(p, mask_n(n), a); }
inline V vset1(float x) { return _mm512_set1_ps(x); }
inline V vzero() { return _mm512_setzero_ps(); }
inline V vfma(V a, V b, V c) { return _mm512_fmadd_ps(a, b, c); }    // a*b + c
inline V vfnma(V a, V b, V c) { return _mm512_fnmadd_ps(a, b, c); }  // c - a*b
inline V vadd(V a, V b) { return _mm512_add_ps(a, b); }
inline V vsub(V a, V b) { return _mm512_sub_ps(a, b); }
inline V vmul(V a, V b) { return _mm512_mul_ps(a, b); }
inline V vdiv(V a, V b) { return _mm512_div_ps(a, b); }
// 1/a to ~1 ulp: 14-bit estimate and one Newton step (no divider; |a| in normal range)
inline V vrcp(V a) {
  const V r = _mm512_rcp14_ps(a);
  return _mm512_fmadd_ps(r, _mm512_fnmadd_ps(a, r, _mm512_set1_ps(1.0f)), r);
}
inline V vmin(V a, V b) { return _mm512_min_ps(a, b); }
inline V vmax(V a, V b) { return _mm512_max_ps(a, b); }
// maskz forms avoid GCC 12's -Wmaybe-uninitialized false positive on _mm512_undefined_ps
inline V vsqrt(V a) { return _mm512_maskz_sqrt_ps(__mmask16(0xFFFF), a); }
// horizontal sum in a fixed order (pairwise halving)
inline float vsum(V a) {
  alignas(64) float t[16];
  _mm512_store_ps(t, a);
  for (int w = 8; w >= 1; w /= 2)
    for (int i = 0; i < w; ++i) t[i] += t[i + w];
  return t[0];
}
#elif defined(IR2L_KERNELS_AVX2)
inline constexpr int kVW = 8;
inline constexpr const char* kIsa = "avx2";
using V = __m256;
inline __m256i mask_n(int n) {
  const __m256i idx = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(n), idx);
}
inline V vload(const float* p) { return _mm256_loadu_ps(p); }
inline void vstore(float* p, V a) { _mm256_storeu_ps(p, a); }
inline V vload_n(const float* p, int n) {
  return n >= 8 ? _mm256_loadu_ps(p) : (n <= 0 ? _mm256_setzero_ps() : _mm256_maskload_ps(p, mask_n(n)));
}
inline void vstore_n(float* p, V a, int n) {
  if (n >= 8)
    _mm256_storeu_ps(p, a);
  else if (n > 0)
    _mm256_maskstore_ps(p, mask_n(n), a);
}
inline V vset1(float x) { return _mm256_set1_ps(x); }
inline V vzero() { return _mm256_setzero_ps(); }
inline V vfma(V a, V b, V c) { return _mm256_fmadd_ps(a, b, c); }
inline V vfnma(V a, V b, V c) { return _mm256_fnmadd_ps(a, b, c); }
inline V vadd(V a, V b) { return _mm256_add_ps(a, b); }
inline V vsub(V a, V b) { return _mm256_sub_ps(a, b); }
inline V vmul(V a, V b) { return _mm256_mul_ps(a, b); }
inline V vdiv(V a, V b) { return _mm256_div_ps(a, b); }
inline V vrcp(V a) { return _mm256_div_ps(_mm256_set1_ps(1.0f), a); }
inline V vmin(V a, V b) { return _mm256_min_ps(a, b); }
inline V vmax(V a, V b) { return _mm256_max_ps(a, b); }
inline V vsqrt(V a) { return _mm256_sqrt_ps(a); }
inline float vsum(V a) {
  alignas(32) float t[8];
  _mm256_store_ps(t, a);
  for (int w = 4; w >= 1; w /= 2)
    for (int i = 0; i < w; ++i) t[i] += t[i + w];
  return t[0];
}
#else
inline constexpr int kVW = 1;
inline constexpr const char* kIsa = "scalar";
using V = float;
inline V vload(const float* p) { return *p; }
inline void vstore(float* p, V a) { *p = a; }
inline V vload_n(const float* p, int n) { return n >= 1 ? *p : 0.0f; }
inline void vstore_n(float* p, V a, int n) {
  if (n >= 1) *p = a;
}
inline V vset1(float x) { return x; }
inline V vzero() { return 0.0f; }
inline V vfma(V a, V b, V c) { return a * b + c; }
inline V vfnma(V a, V b, V c) { return c - a * b; }
inline V vadd(V a, V b) { return a + b; }
inline V vsub(V a, V b) { return a - b; }
inline V vmul(V a, V b) { return a * b; }
inline V vdiv(V a, V b) { return a / b; }
inline V vrcp(V a) { return 1.0f / a; }
inline V vmin(V a, V b) { return b < a ? b : a; }
inline V vmax(V a, V b) { return a < b ? b : a; }
inline V vsqrt(V a) { return std::sqrt(a); }
inline float vsum(V a) { return a; }
#endif

}  // namespace ir2l::kernels::simd
