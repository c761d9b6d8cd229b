// Vectorised exp and tanh for the dense epilogue.
//
// tanh(x) = sign(x) * t(|x|), |x| clamped to 9 (tanh(9) rounds to 1 in float):
//   |x| <  0.55: odd Taylor series through x^17 (truncation error < 3e-9 absolute at 0.55);
//   |x| >= 0.55: t = 1 - 2 / (exp(2|x|) + 1), tanh >= 0.5 there so no cancellation; on AVX-512 the
//   reciprocal is rcp14 plus one Newton step (no divide: the divider's throughput dominated the epilogue).
// exp is Cephes' expf: 2^n * p(r), r = x - n ln2 (ln2 split in two), degree-6 polynomial (~1 ulp).
// Measured max relative error vs std::tanh over [-10, 10]: see tests/kernels/simd_tanh_test.cc and
// kernels/README.md (about 2e-7). In the scalar build it is std::tanh itself.
#pragma once

#include "kernels/simd.h"

namespace ir2l::kernels::simd {

// exp(x) for x in [-87, 88]
inline V vexp(V x) {
  const V n = vround(vmul(x, vset1(1.44269504088896341f)));
  V r = vfnma(n, vset1(0.693359375f), x);
  r = vfnma(n, vset1(-2.12194440e-4f), r);
  V p = vset1(1.9875691500e-4f);
  p = vfma(p, r, vset1(1.3981999507e-3f));
  p = vfma(p, r, vset1(8.3334519073e-3f));
  p = vfma(p, r, vset1(4.1665795894e-2f));
  p = vfma(p, r, vset1(1.6666665459e-1f));
  p = vfma(p, r, vset1(5.0000001201e-1f));
  p = vfma(vmul(p, r), r, vadd(r, vset1(1.0f)));
  return vscale2(p, n);
}

inline V vtanh(V x) {
#if defined(IR2L_KERNELS_SCALAR)
  return std::tanh(x);
#else
  const V ax = vmin(vabs(x), vset1(9.0f));
  // large branch
  const V e = vexp(vadd(ax, ax));
  const V big = vfnma(vset1(2.0f), vrcp(vadd(e, vset1(1.0f))), vset1(1.0f));  // 1 - 2/(e+1)
  // small branch: x + x^3 * q(x^2)
  const V z = vmul(ax, ax);
  V q = vset1(6404582.0f / 10854718875.0f);
  q = vfma(q, z, vset1(-929569.0f / 638512875.0f));
  q = vfma(q, z, vset1(21844.0f / 6081075.0f));
  q = vfma(q, z, vset1(-1382.0f / 155925.0f));
  q = vfma(q, z, vset1(62.0f / 2835.0f));
  q = vfma(q, z, vset1(-17.0f / 315.0f));
  q = vfma(q, z, vset1(2.0f / 15.0f));
  q = vfma(q, z, vset1(-1.0f / 3.0f));
  const V small = vfma(vmul(ax, z), q, ax);
  return vcopysign(vselect_lt(ax, vset1(0.55f), small, big), x);
#endif
}

// in place over a contiguous array (tail handled with a masked vector)
inline void tanh_inplace(float* p, int n) {
  int i = 0;
  for (; i + kVW <= n; i += kVW) vstore(p + i, vtanh(vload(p + i)));
  if (i < n) vstore_n(p + i, vtanh(vload_n(p + i, n - i)), n - i);
}

}  // namespace ir2l::kernels::simd
