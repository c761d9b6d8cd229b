// An actor-critic pair as MODEL.md §4: separate actor and critic towers (no shared weights), hidden
// layers Tanh, the actor's head Linear -> Tanh = Gaussian mean, a state-independent learnable
// log-std (the actor Mlp's `extra` parameters, initialised to log sigma0), the critic's head
// Linear -> 1. PyTorch-default init (kernels::Mlp::init). The task policy (in 92, out 2) and the
// instinct (in 94, out 3) are both an ActorCritic.
#pragma once

#include <cstdint>
#include <vector>

#include "kernels/mlp.h"

namespace ir2l::rl {

struct TowerShape {
  int input = 92;
  int output = 2;
  int hidden_layers = 3;
  int hidden_width = 512;
  bool operator==(const TowerShape&) const = default;
};

// a value tower of `shape` (hidden Tanh layers, Linear -> 1): the critic's form, also PPO-Lagrangian's
// cost critic (Agent::cost_critic)
kernels::Mlp value_tower(const TowerShape& shape);

class ActorCritic {
 public:
  ActorCritic(const TowerShape& shape, float sigma0);

  // weights from CounterRng(seed, net_id*2 + {0 actor, 1 critic}, layer, kStreamInit); log-std = log sigma0
  void init(std::uint64_t seed, std::uint32_t net_id);

  const TowerShape& shape() const { return shape_; }
  int action_dim() const { return shape_.output; }
  const float* logstd() const { return actor.extra(); }

  // mean[A][N] (ldm) of inputs X[in][N] (ldx); plain: the kernels' plain twin (tower_infer_plain)
  void actor_mean(const float* X, int ldx, int N, float* mean, int ldm, bool plain = false) const;
  // value[N] of inputs X[in][N]
  void value(const float* X, int ldx, int N, float* value, bool plain = false) const;

  bool all_finite() const;

  // the arithmetic of both towers' products (kernels/bf16.h); parameters stay FP32
  void set_precision(kernels::Precision p) { actor.precision = critic.precision = p; }
  kernels::Precision precision() const { return actor.precision; }

  kernels::Mlp actor, critic;

 private:
  TowerShape shape_;
};

}  // namespace ir2l::rl
