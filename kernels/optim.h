// Global gradient-norm clipping and Adam over flat parameter buffers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "common/aligned.h"

namespace ir2l::kernels {

struct Buffer {
  float* data = nullptr;
  std::size_t size = 0;
};

// Σ x² in double, fixed block order (reduce.h)
double sum_squares(const float* x, std::size_t n);
double sum_squares_plain(const float* x, std::size_t n);

// PyTorch clip_grad_norm_: total = sqrt(Σ over all buffers of Σ g²); if max_norm / (total + 1e-6) < 1
// every gradient is scaled by that factor. Returns the norm before clipping.
float clip_grad_norm(std::span<const Buffer> grads, float max_norm = 0.5f);
float clip_grad_norm_plain(std::span<const Buffer> grads, float max_norm = 0.5f);

struct AdamConfig {
  float lr = 1e-3f;
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float eps = 1e-5f;
};

// PyTorch torch.optim.Adam (no weight decay, no amsgrad), step counted from 1:
//   m = β1·m + (1−β1)·g;  v = β2·v + (1−β2)·g²
//   p −= (lr / (1−β1^t)) · m / (sqrt(v) / sqrt(1−β2^t) + eps)   (PyTorch >= 1.2 form)
// bias corrections computed in double (as Python does), element math in float.
void adam_step(const AdamConfig& c, std::int64_t t, float* p, const float* g, float* m, float* v, std::size_t n);
void adam_step_plain(const AdamConfig& c, std::int64_t t, float* p, const float* g, float* m, float* v, std::size_t n);
// the step's scalars, lr / (1−β1^t) and sqrt(1−β2^t), after checking the arguments (throws
// std::invalid_argument naming `fn`); shared by the CPU kernels and the CUDA twin
struct AdamCoeffs {
  float step_size, sqrt_bc2;
};
AdamCoeffs adam_coeffs(const AdamConfig& c, std::int64_t t, const char* fn, const float* p, const float* g,
                       const float* m, const float* v, std::size_t n);

// state for one flat parameter buffer
class Adam {
 public:
  Adam(std::size_t n, AdamConfig c = {}) : cfg_(c), m_(n, 0.0f), v_(n, 0.0f) {}
  void step(float* params, const float* grads, std::size_t n);
  void step_plain(float* params, const float* grads, std::size_t n);
  std::int64_t steps() const { return t_; }
  const AdamConfig& config() const { return cfg_; }

 private:
  AdamConfig cfg_;
  std::int64_t t_ = 0;
  AlignedVector<float> m_, v_;
};

}  // namespace ir2l::kernels
