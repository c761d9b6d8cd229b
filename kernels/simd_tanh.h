// Vectorised tanh for the dense epilogue.
//
// tanh(x) ≈ x·P(x²)/Q(x²) with x clamped to ±7.90531 (beyond it the value stays within 3 ulp of ±1),
// P of degree 5 and Q of degree 3 in x²: a rational fit to the relative error of tanh on [0, 7.905]
// (iteratively reweighted least squares, max relative error 3e-8 in double; see
// scripts/fit_tanh.py), evaluated by Horner's rule, the division as rcp14 + one Newton step (no
// divider). 16 vector operations, no branch, exactly odd; the previous two-branch form (Taylor series
// below 0.55, 1 − 2/(exp(2|x|) + 1) above) took about 2.4× the cycles.
// Measured max relative error vs std::tanh over [-10, 10] and tiny values: see
// tests/kernels/simd_tanh_test.cc and kernels/README.md (about 2.8e-7). In the scalar build it is
// std::tanh itself.
#pragma once

#include "kernels/simd.h"

namespace ir2l::kernels::simd {

inline V vtanh(V x) {
#if defined(IR2L_KERNELS_SCALAR)
  return std::tanh(x);
#else
  const V c = vset1(7.90531110763549805f);
  const V xc = vmin(vmax(x, vsub(vzero(), c)), c);
  const V t = vmul(xc, xc);
  V p = vset1(2.461863212e-11f);
  p = vfma(p, t, vset1(-1.508507994e-08f));
  p = vfma(p, t, vset1(9.994105747e-06f));
  p = vfma(p, t, vset1(2.997850847e-03f));
  p = vfma(p, t, vset1(1.299019222e-01f));
  p = vfma(p, t, vset1(9.999999939e-01f));
  V q = vset1(2.388963651e-04f);
  q = vfma(q, t, vset1(2.407642487e-02f));
  q = vfma(q, t, vset1(4.632351421e-01f));
  q = vfma(q, t, vset1(1.0f));
  return vmul(vmul(xc, p), vrcp(q));
#endif
}

// in place over a contiguous array (tail handled with a masked vector)
inline void tanh_inplace(float* p, int n) {
  int i = 0;
  for (; i + kVW <= n; i += kVW) vstore(p + i, vtanh(vload(p + i)));
  if (i < n) vstore_n(p + i, vtanh(vload_n(p + i, n - i)), n - i);
}

}  // namespace ir2l::kernels::simd
