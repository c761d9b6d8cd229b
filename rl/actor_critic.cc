#include "rl/actor_critic.h"

#include <cmath>

#include "kernels/tower.h"

namespace ir2l::rl {
namespace {

std::vector<int> sizes(const TowerShape& s, int out) {
  std::vector<int> v{s.input};
  for (int l = 0; l < s.hidden_layers; ++l) v.push_back(s.hidden_width);
  v.push_back(out);
  return v;
}

bool finite(const AlignedVector<float>& p) {
  for (float x : p)
    if (!std::isfinite(x)) return false;
  return true;
}

}  // namespace

kernels::Mlp value_tower(const TowerShape& shape) {
  return kernels::Mlp(sizes(shape, 1), kernels::Activation::kTanh, kernels::Activation::kIdentity);
}

ActorCritic::ActorCritic(const TowerShape& shape, float sigma0)
    : actor(sizes(shape, shape.output), kernels::Activation::kTanh, kernels::Activation::kTanh, shape.output),
      critic(sizes(shape, 1), kernels::Activation::kTanh, kernels::Activation::kIdentity),
      shape_(shape) {
  for (int j = 0; j < shape.output; ++j) actor.extra()[j] = std::log(sigma0);
}

void ActorCritic::init(std::uint64_t seed, std::uint32_t net_id) {
  const float logstd0 = actor.extra()[0];
  actor.init(seed, net_id * 2);
  critic.init(seed, net_id * 2 + 1);
  for (int j = 0; j < shape_.output; ++j) actor.extra()[j] = logstd0;
}

void ActorCritic::actor_mean(const float* X, int ldx, int N, float* mean, int ldm, bool plain) const {
  if (plain)
    kernels::tower_infer_plain(actor, X, ldx, N, mean, ldm);
  else
    kernels::tower_infer(actor, X, ldx, N, mean, ldm);
}

void ActorCritic::value(const float* X, int ldx, int N, float* v, bool plain) const {
  if (plain)
    kernels::tower_infer_plain(critic, X, ldx, N, v, N);
  else
    kernels::tower_infer(critic, X, ldx, N, v, N);
}

bool ActorCritic::all_finite() const { return finite(actor.params) && finite(critic.params); }

}  // namespace ir2l::rl
