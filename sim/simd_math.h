// Branch-free polynomial math for the batch step's lane loops: written as plain scalar functions
// that GCC inlines and vectorizes across worlds (AVX-512: 16 floats / 8 doubles per instruction).
// The plain twin uses <cmath>; tests bound the difference (sim/simd_math_test.cc).
#pragma once

#include <cstdint>

namespace ir2l::sim {

// atan2 in (-pi, pi]: octant reduction to [0, 1] and Abramowitz & Stegun 4.4.49
// (|error| <= 2e-8 rad on the reduced argument; float rounding dominates: ~2 ulp).
inline float atan2_poly(float y, float x) {
  const float ax = x < 0 ? -x : x;
  const float ay = y < 0 ? -y : y;
  const float mx = ax > ay ? ax : ay;
  const float mn = ax > ay ? ay : ax;
  const float a = mx > 0 ? mn / mx : 0.0f;
  const float s = a * a;
  float r = -0.0040540580f;
  r = r * s + 0.0218612288f;
  r = r * s - 0.0559098861f;
  r = r * s + 0.0964200441f;
  r = r * s - 0.1390853351f;
  r = r * s + 0.1994653599f;
  r = r * s - 0.3332985605f;
  r = r * s + 0.9999993329f;
  r = r * a;
  r = ay > ax ? 1.57079632679489662f - r : r;
  r = x < 0 ? 3.14159265358979324f - r : r;
  return y < 0 ? -r : r;
}

// sin and cos in double for any argument: Cody-Waite reduction by pi/2, then Taylor polynomials
// to degree 16/17 on |r| <= pi/4 (truncation < 1e-17).
inline void sincos_poly(double a, double& s_out, double& c_out) {
  const double n = __builtin_round(a * 0.63661977236758134308);  // 2/pi
  const double r = (a - n * 1.5707963267341256) - n * 6.077100506506192e-11;
  const double r2 = r * r;
  double s = 1.0 / 355687428096000.0;  // 1/17!
  s = s * r2 - 1.0 / 1307674368000.0;
  s = s * r2 + 1.0 / 6227020800.0;
  s = s * r2 - 1.0 / 39916800.0;
  s = s * r2 + 1.0 / 362880.0;
  s = s * r2 - 1.0 / 5040.0;
  s = s * r2 + 1.0 / 120.0;
  s = s * r2 - 1.0 / 6.0;
  s = r + r * r2 * s;
  double c = 1.0 / 20922789888000.0;  // 1/16!
  c = c * r2 - 1.0 / 87178291200.0;
  c = c * r2 + 1.0 / 479001600.0;
  c = c * r2 - 1.0 / 3628800.0;
  c = c * r2 + 1.0 / 40320.0;
  c = c * r2 - 1.0 / 720.0;
  c = c * r2 + 1.0 / 24.0;
  c = c * r2 - 0.5;
  c = 1.0 + r2 * c;
  const auto q = static_cast<int64_t>(n) & 3;
  const double sq = q == 0 ? s : (q == 1 ? c : (q == 2 ? -s : -c));
  const double cq = q == 0 ? c : (q == 1 ? -s : (q == 2 ? -c : s));
  s_out = sq;
  c_out = cq;
}

}  // namespace ir2l::sim
