// PPO-Lagrangian's pieces (OmniSafe's PPOLag, docs/TRAINING.md "PPO-Lagrangian"): the multiplier
// lambda >= 0 of the constraint J_c <= d, trained by Adam (betas 0.9, 0.999, eps 1e-8: PyTorch's
// defaults) on the loss -lambda (J_c - d), i.e. gradient -(J_c - d), then clamped to [0, lambda_max];
// and the policy's advantage (A_r - lambda A_c) / (1 + lambda) of the normalized reward and cost
// advantages. J_c is the mean episode cost of the update's rollout (Σ h over each finished episode).
#pragma once

#include <cstddef>
#include <cstdint>

#include "rl/train_config.h"

namespace ir2l::rl {

struct LagrangeState {
  double lambda = 0;
  double m = 0, v = 0;  // Adam moments of the one parameter
  std::int64_t step = 0;
};

LagrangeState lagrange_start(const LagrangianConfig& c);

// one Adam step on -lambda (mean_episode_cost - cost_limit), then the clamp; returns the new lambda
double update_lagrange(LagrangeState& s, const LagrangianConfig& c, double mean_episode_cost);

// adv[i] = (adv[i] - lambda adv_c[i]) / (1 + lambda)
void combine_advantages(float* adv, const float* adv_c, std::size_t n, double lambda);

}  // namespace ir2l::rl
