// PPO loss of MODEL.md §7 with its gradients, over one minibatch of B samples (flat arrays [B]).
//   ρ = exp(logp_new − logp_old)
//   L_π = −mean(min(ρA, clip(ρ, 1−ε, 1+ε)A))
//   L_V = ½·mean(max((V−R)², (V_old + clip(V−V_old, −ε, ε) − R)²))   (clipped; else ½·mean((V−R)²))
//   L   = L_π + c_V·L_V − c_H·H,  H = mean entropy (passed in: state-independent log-std ⇒ the same
//         for every sample; its gradient −c_H per log-std entry is the caller's, see ppo_logstd_grad)
// Gradients follow PyTorch 1.3 autograd: min/max pass the gradient to the first argument on ties,
// clamp passes it where lo <= x <= hi.
#pragma once

#include <cstddef>

namespace ir2l::kernels {

struct PpoConfig {
  float clip = 0.2f;
  float value_coef = 0.5f;
  float entropy_coef = 0.01f;
  bool clipped_value = true;
};

struct PpoInputs {
  int B = 0;
  const float* logp_new = nullptr;
  const float* logp_old = nullptr;
  const float* adv = nullptr;  // already normalized
  const float* value = nullptr;
  const float* value_old = nullptr;
  const float* ret = nullptr;
  float entropy = 0.0f;  // mean entropy per sample
};

struct PpoLoss {
  double policy = 0, value = 0, entropy = 0, total = 0;
  double clip_fraction = 0;  // share of samples with |ρ − 1| > ε
  double approx_kl = 0;      // mean(logp_old − logp_new)
};

// writes dL/dlogp_new[B] and dL/dV[B] (either may be null to skip)
PpoLoss ppo_loss(const PpoConfig& c, const PpoInputs& in, float* dlogp, float* dvalue);
PpoLoss ppo_loss_plain(const PpoConfig& c, const PpoInputs& in, float* dlogp, float* dvalue);
// the argument checks of both (and of the CUDA twin): throws std::invalid_argument naming `fn`
void check_ppo_inputs(const char* fn, const PpoConfig& c, const PpoInputs& in);

// the entropy bonus's gradient w.r.t. each log-std entry: −c_H (dH/dlogstd_j = 1); added to dlogstd
void ppo_add_entropy_grad(const PpoConfig& c, float* dlogstd, int A);

// A = R − V_old, then (A − mean)/(std_unbiased + eps) over the whole batch (fixed block order)
void compute_advantages(const float* ret, const float* value_old, std::size_t n, float* adv);
void normalize_advantages(float* adv, std::size_t n, float eps = 1e-5f);
void normalize_advantages_plain(float* adv, std::size_t n, float eps = 1e-5f);

}  // namespace ir2l::kernels
