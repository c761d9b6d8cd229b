// The PPO loss of MODEL.md §7 on the GPU: per-sample terms and gradients in one kernel, the four sums
// as per-block doubles added here in block order (kernels/ppo_loss.cc's finish()).
#include "kernels/check.h"
#include "kernels/cuda/device_buffer.h"
#include "kernels/cuda/kernels.h"
#include "kernels/cuda/launch.h"

namespace ir2l::kernels::cuda {

PpoLoss ppo_loss(Blas& blas, const PpoConfig& c, const PpoInputs& in, float* dlogp, float* dvalue) {
  check_ppo_inputs("cuda::ppo_loss", c, in);
  const launch::PpoArgs a{c.clip,      c.value_coef, c.clipped_value, in.B,         in.logp_new,
                          in.logp_old, in.adv,       in.value,        in.value_old, in.ret};
  const int blocks = launch::ppo_blocks(in.B);
  DeviceBuffer<double> partials(static_cast<std::size_t>(blocks) * 4);
  launch::ppo_terms(a, dlogp, dvalue, partials.data(), blas.stream());
  blas.synchronize();
  const std::vector<double> part = partials.to_host();
  double sums[4] = {0, 0, 0, 0};
  for (int b = 0; b < blocks; ++b)
    for (int q = 0; q < 4; ++q) sums[q] += part[static_cast<std::size_t>(b) * 4 + static_cast<std::size_t>(q)];
  PpoLoss L;
  const double B = in.B;
  L.policy = -sums[0] / B;
  L.value = 0.5 * sums[1] / B;
  L.entropy = in.entropy;
  L.total = L.policy + c.value_coef * L.value - c.entropy_coef * L.entropy;
  L.clip_fraction = sums[2] / B;
  L.approx_kl = sums[3] / B;
  return L;
}

void ppo_add_entropy_grad(Blas& blas, const PpoConfig& c, float* dlogstd, int A) {
  require_ptr(dlogstd, "cuda::ppo_add_entropy_grad", "dlogstd");
  require_positive(A, "cuda::ppo_add_entropy_grad", "A");
  launch::add_scalar(dlogstd, A, -c.entropy_coef, blas.stream());
}

}  // namespace ir2l::kernels::cuda
