#include "rl/agent_actor.h"

#include <cstring>
#include <stdexcept>

#include "rl/composition.h"
#include "sim/observation_layout.h"

namespace ir2l::rl {

void write_observation(const NormalizeConfig& norm, const RunningMeanStd& rms, const float* raw, int ld_raw, int N,
                       float* X, std::size_t ldx) {
  if (norm.obs) {
    rms.normalize(raw, ld_raw, N, X, static_cast<int>(ldx), norm.obs_clip);
    return;
  }
  for (int f = 0; f < sim::kObsDim; ++f)
    std::memcpy(X + static_cast<std::size_t>(f) * ldx, raw + static_cast<std::size_t>(f) * ld_raw,
                sizeof(float) * static_cast<std::size_t>(N));
}

AgentActor::AgentActor(const Agent& agent, const TrainConfig& cfg, int N)
    : agent_(agent),
      normalize_(cfg.normalize),
      clip_modulation_(cfg.instinct.clip_modulation),
      plain_(cfg.plain()),
      lagged_(cfg.eval_lagged_instinct()),
      N_(N) {
  if (!agent.policy) throw std::invalid_argument("AgentActor: the agent has no policy");
  if (N <= 0) throw std::invalid_argument("AgentActor: N must be > 0");
  const auto uN = static_cast<std::size_t>(N);
  X_.assign(static_cast<std::size_t>(sim::kObsDim + kActionDim) * uN, 0.0f);
  mean_p_.assign(kActionDim * uN, 0.0f);
  a_p_.assign(kActionDim * uN, 0.0f);
  o_.assign(kInstinctOutDim * uN, 0.0f);
  a_f_.assign(kActionDim * uN, 0.0f);
  m_.assign(uN, 1.0f);
  if (lagged_) a_prev_.assign(kActionDim * uN, 0.0f);
}

void AgentActor::act(const float* raw, int ld_raw, const kernels::NoiseKey* noise, const AgentActions& out) {
  const int N = N_;
  const auto uN = static_cast<std::size_t>(N);
  write_observation(normalize_, agent_.obs_rms, raw, ld_raw, N, X_.data(), uN);
  if (noise) {
    agent_.policy->actor_mean(X_.data(), N, N, mean_p_.data(), N, plain_);
    kernels::gaussian_sample(mean_p_.data(), N, agent_.policy->logstd(), kActionDim, N, *noise, a_p_.data(), N);
  } else {
    agent_.policy->actor_mean(X_.data(), N, N, a_p_.data(), N, plain_);
  }
  if (agent_.instinct) {
    // the current action, or the previous call's (lagged)
    const float* a_in = lagged_ ? a_prev_.data() : a_p_.data();
    std::memcpy(X_.data() + sim::kObsDim * uN, a_in, sizeof(float) * kActionDim * uN);
    agent_.instinct->actor_mean(X_.data(), N, N, o_.data(), N, plain_);
    compose_actions(a_p_.data(), o_.data(), N, N, clip_modulation_, a_f_.data(), m_.data());
  } else {
    std::memcpy(a_f_.data(), a_p_.data(), sizeof(float) * kActionDim * uN);
  }
  if (lagged_) std::memcpy(a_prev_.data(), a_p_.data(), sizeof(float) * kActionDim * uN);
  const auto ld = static_cast<std::size_t>(out.ld);
  for (std::size_t j = 0; j < kActionDim; ++j) {
    if (out.final_actions) std::memcpy(out.final_actions + j * ld, a_f_.data() + j * uN, sizeof(float) * uN);
    if (out.policy_actions) std::memcpy(out.policy_actions + j * ld, a_p_.data() + j * uN, sizeof(float) * uN);
    if (out.instinct_actions) {
      if (agent_.instinct)
        std::memcpy(out.instinct_actions + j * ld, o_.data() + j * uN, sizeof(float) * uN);
      else
        std::memset(out.instinct_actions + j * ld, 0, sizeof(float) * uN);
    }
  }
  if (out.modulation) std::memcpy(out.modulation, m_.data(), sizeof(float) * uN);
}

}  // namespace ir2l::rl
