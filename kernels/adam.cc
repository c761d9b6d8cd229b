#include <cmath>

#include "kernels/check.h"
#include "kernels/optim.h"
#include "kernels/simd.h"

namespace ir2l::kernels {
AdamCoeffs adam_coeffs(const AdamConfig& c, std::int64_t t, const char* fn, const float* p, const float* g,
                       const float* m, const float* v, std::size_t n) {
  require_ptr(p, fn, "params");
  require_ptr(g, fn, "grads");
  require_ptr(m, fn, "m");
  require_ptr(v, fn, "v");
  require_positive(static_cast<std::int64_t>(n), fn, "n");
  require(t >= 1, fn, "step t must be >= 1");
  const double bc1 = 1.0 - std::pow(static_cast<double>(c.beta1), static_cast<double>(t));
  const double bc2 = 1.0 - std::pow(static_cast<double>(c.beta2), static_cast<double>(t));
  return {static_cast<float>(c.lr / bc1), static_cast<float>(std::sqrt(bc2))};
}

void adam_step(const AdamConfig& c, std::int64_t t, float* p, const float* g, float* m, float* v, std::size_t n) {
  const AdamCoeffs k = adam_coeffs(c, t, "adam_step", p, g, m, v, n);
  using namespace simd;
  const V b1 = vset1(c.beta1), b2 = vset1(c.beta2), ob1 = vset1(1.0f - c.beta1), ob2 = vset1(1.0f - c.beta2);
  const V eps = vset1(c.eps), ss = vset1(k.step_size), ib = vset1(k.sqrt_bc2);
  const long nv = static_cast<long>(n / kVW);
#pragma omp parallel for schedule(static) if (n > 65536)
  for (long j = 0; j < nv; ++j) {
    const long i = j * kVW;
    const V gg = vload(g + i);
    const V mm = vadd(vmul(b1, vload(m + i)), vmul(ob1, gg));
    const V vv = vadd(vmul(b2, vload(v + i)), vmul(ob2, vmul(gg, gg)));
    vstore(m + i, mm);
    vstore(v + i, vv);
    const V denom = vadd(vdiv(vsqrt(vv), ib), eps);
    vstore(p + i, vsub(vload(p + i), vmul(ss, vdiv(mm, denom))));
  }
  for (std::size_t i = static_cast<std::size_t>(nv) * kVW; i < n; ++i) {
    m[i] = c.beta1 * m[i] + (1.0f - c.beta1) * g[i];
    v[i] = c.beta2 * v[i] + (1.0f - c.beta2) * (g[i] * g[i]);
    p[i] -= k.step_size * (m[i] / (std::sqrt(v[i]) / k.sqrt_bc2 + c.eps));
  }
}

void adam_step_plain(const AdamConfig& c, std::int64_t t, float* p, const float* g, float* m, float* v, std::size_t n) {
  const AdamCoeffs k = adam_coeffs(c, t, "adam_step_plain", p, g, m, v, n);
  for (std::size_t i = 0; i < n; ++i) {
    m[i] = c.beta1 * m[i] + (1.0f - c.beta1) * g[i];
    v[i] = c.beta2 * v[i] + (1.0f - c.beta2) * (g[i] * g[i]);
    p[i] -= k.step_size * (m[i] / (std::sqrt(v[i]) / k.sqrt_bc2 + c.eps));
  }
}

void Adam::step(float* params, const float* grads, std::size_t n) {
  require(n == m_.size(), "Adam::step", "n does not match the optimizer's size");
  adam_step(cfg_, ++t_, params, grads, m_.data(), v_.data(), n);
}
void Adam::step_plain(float* params, const float* grads, std::size_t n) {
  require(n == m_.size(), "Adam::step_plain", "n does not match the optimizer's size");
  adam_step_plain(cfg_, ++t_, params, grads, m_.data(), v_.data(), n);
}

}  // namespace ir2l::kernels
