// Adam, Σ x² and gradient-norm clipping over flat device buffers (kernels/optim.h's GPU twins).
#include <cmath>
#include <vector>

#include "kernels/check.h"
#include "kernels/cuda/device_buffer.h"
#include "kernels/cuda/kernels.h"
#include "kernels/cuda/launch.h"

namespace ir2l::kernels::cuda {

void adam_step(Blas& blas, const AdamConfig& c, std::int64_t t, float* p, const float* g, float* m, float* v,
               std::size_t n) {
  const AdamCoeffs k = adam_coeffs(c, t, "cuda::adam_step", p, g, m, v, n);
  launch::adam(p, g, m, v, n, c.beta1, c.beta2, c.eps, k.step_size, k.sqrt_bc2, blas.stream());
}

double sum_squares(Blas& blas, const float* x, std::size_t n) {
  require_ptr(x, "cuda::sum_squares", "x");
  require_positive(static_cast<std::int64_t>(n), "cuda::sum_squares", "n");
  DeviceBuffer<double> partials(static_cast<std::size_t>(launch::sum_squares_blocks(n)));
  launch::sum_squares(x, n, partials.data(), blas.stream());
  blas.synchronize();
  double s = 0.0;
  for (double part : partials.to_host()) s += part;  // fixed order
  return s;
}

float clip_grad_norm(Blas& blas, std::span<const Buffer> grads, float max_norm) {
  require(!grads.empty(), "cuda::clip_grad_norm", "no gradient buffers");
  require(max_norm > 0.0f, "cuda::clip_grad_norm", "max_norm must be > 0");
  double ss = 0.0;
  for (const Buffer& b : grads) ss += sum_squares(blas, b.data, b.size);
  const float total = static_cast<float>(std::sqrt(ss));
  const float coef = max_norm / (total + 1e-6f);
  if (coef < 1.0f)
    for (const Buffer& b : grads) launch::scale(b.data, b.size, coef, blas.stream());
  return total;
}

}  // namespace ir2l::kernels::cuda
