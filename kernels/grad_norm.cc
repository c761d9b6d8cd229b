#include <cmath>

#include "kernels/check.h"
#include "kernels/optim.h"
#include "kernels/reduce.h"
#include "kernels/simd.h"

namespace ir2l::kernels {
namespace {

double block_sq(const float* x, std::size_t b, std::size_t e) {
  using namespace simd;
  V acc = vzero();
  std::size_t i = b;
  for (; i + kVW <= e; i += kVW) {
    const V a = vload(x + i);
    acc = vfma(a, a, acc);
  }
  double s = vsum(acc);
  for (; i < e; ++i) s += static_cast<double>(x[i]) * x[i];
  return s;
}

void check_buffers(std::span<const Buffer> grads, const char* fn) {
  require(!grads.empty(), fn, "grads is empty");
  for (const Buffer& b : grads) {
    require_ptr(b.data, fn, "grads[i].data");
    require_positive(static_cast<std::int64_t>(b.size), fn, "grads[i].size");
  }
}

}  // namespace

double sum_squares(const float* x, std::size_t n) {
  require_ptr(x, "sum_squares", "x");
  return block_reduce(n, [x](std::size_t b, std::size_t e) { return block_sq(x, b, e); });
}

double sum_squares_plain(const float* x, std::size_t n) {
  require_ptr(x, "sum_squares_plain", "x");
  double s = 0.0;
  for (std::size_t i = 0; i < n; ++i) s += static_cast<double>(x[i]) * x[i];
  return s;
}

float clip_grad_norm(std::span<const Buffer> grads, float max_norm) {
  check_buffers(grads, "clip_grad_norm");
  require(max_norm > 0.0f, "clip_grad_norm", "max_norm must be > 0");
  double ss = 0.0;
  for (const Buffer& b : grads) ss += sum_squares(b.data, b.size);
  const float total = static_cast<float>(std::sqrt(ss));
  const float coef = max_norm / (total + 1e-6f);
  if (coef < 1.0f) {
    for (const Buffer& b : grads) {
      const long n = static_cast<long>(b.size);
      float* d = b.data;
#pragma omp parallel for simd schedule(static) if (n > 65536)
      for (long i = 0; i < n; ++i) d[i] *= coef;
    }
  }
  return total;
}

float clip_grad_norm_plain(std::span<const Buffer> grads, float max_norm) {
  check_buffers(grads, "clip_grad_norm_plain");
  require(max_norm > 0.0f, "clip_grad_norm_plain", "max_norm must be > 0");
  double ss = 0.0;
  for (const Buffer& b : grads) ss += sum_squares_plain(b.data, b.size);
  const float total = static_cast<float>(std::sqrt(ss));
  const float coef = max_norm / (total + 1e-6f);
  if (coef < 1.0f)
    for (const Buffer& b : grads)
      for (std::size_t i = 0; i < b.size; ++i) b.data[i] *= coef;
  return total;
}

}  // namespace ir2l::kernels
