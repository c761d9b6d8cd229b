#include "rl/lagrangian.h"

#include <algorithm>
#include <cmath>

namespace ir2l::rl {

LagrangeState lagrange_start(const LagrangianConfig& c) {
  LagrangeState s;
  s.lambda = std::max(0.0, static_cast<double>(c.lambda_init));
  return s;
}

double update_lagrange(LagrangeState& s, const LagrangianConfig& c, double mean_episode_cost) {
  constexpr double b1 = 0.9, b2 = 0.999, eps = 1e-8;
  const double g = -(mean_episode_cost - static_cast<double>(c.cost_limit));  // d/dlambda of the loss
  s.step += 1;
  s.m = b1 * s.m + (1 - b1) * g;
  s.v = b2 * s.v + (1 - b2) * g * g;
  const double t = static_cast<double>(s.step);
  const double m_hat = s.m / (1 - std::pow(b1, t)), v_hat = s.v / (1 - std::pow(b2, t));
  s.lambda -= static_cast<double>(c.lambda_lr) * m_hat / (std::sqrt(v_hat) + eps);
  s.lambda = std::max(0.0, s.lambda);
  if (c.lambda_max >= 0) s.lambda = std::min(s.lambda, static_cast<double>(c.lambda_max));
  return s.lambda;
}

void combine_advantages(float* adv, const float* adv_c, std::size_t n, double lambda) {
  const auto l = static_cast<float>(lambda), scale = 1.0f / (1.0f + l);
  for (std::size_t i = 0; i < n; ++i) adv[i] = (adv[i] - l * adv_c[i]) * scale;
}

}  // namespace ir2l::rl
