// Everything a run learns or accumulates: the networks (task policy, optional instinct), the
// optimizer state of the trained one, the normalizer statistics and the counters. This is what a
// checkpoint holds (checkpoint.h); with the config and the update index it rebuilds a run exactly.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "common/aligned.h"
#include "rl/actor_critic.h"
#include "rl/lagrangian.h"
#include "rl/running_mean_std.h"
#include "sim/observation_layout.h"

namespace ir2l::rl {

// Adam moments for the trained ActorCritic (one optimizer over actor + critic + log-std, MODEL.md §7),
// and PPO-Lagrangian's cost critic when there is one (empty otherwise)
struct AdamState {
  std::int64_t step = 0;
  AlignedVector<float> m_actor, v_actor, m_critic, v_critic;
  AlignedVector<float> m_cost, v_cost;
  void reset(const ActorCritic& net);
  void reset_cost(const kernels::Mlp& cost_critic);
};

struct Agent {
  std::optional<ActorCritic> policy;
  std::optional<ActorCritic> instinct;
  std::optional<kernels::Mlp> cost_critic;  // PPO-Lagrangian only: V_c, the reward critic's shape
  RunningMeanStd obs_rms{sim::kObsDim};
  RunningMeanStd ret_rms{1};
};

struct RunCounters {
  int update = 0;         // completed updates
  double samples = 0;     // env steps trained on
  double collisions = 0;  // Σ h over all training samples (MODEL.md §8.5)
  double best_eval = -std::numeric_limits<double>::infinity();
  double wall_s = 0;  // training wall time so far
};

struct RunState {
  std::string config_text;  // resolved config of the run (TOML)
  RunCounters counters;
  AdamState adam;
  LagrangeState lagrange;  // PPO-Lagrangian only
};

}  // namespace ir2l::rl
