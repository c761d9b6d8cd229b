// The PPO update of MODEL.md §7 on one rollout: returns (discounted, or GAE), advantages A = R − V_old
// normalized over the whole batch, then `epochs` passes over `minibatches` minibatches (one Adam
// step each; one optimizer over actor, critic and log-std; global grad-norm clip). A minibatch is
// pushed through the towers in chunks of `ppo.chunk` samples whose gradients are summed with
// weights c/B, so the chunk size changes memory, not the gradient. A NaN or inf in a loss, the
// gradient norm or a parameter throws DivergenceError before anything is kept.
#pragma once

#include <functional>
#include <stdexcept>

#include "kernels/tower.h"
#include "rl/agent.h"
#include "rl/rollout.h"
#include "rl/train_config.h"

namespace ir2l::rl {

struct DivergenceError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct UpdateStats {
  double loss_pi = 0, loss_v = 0, entropy = 0, loss_total = 0;
  double clip_fraction = 0, approx_kl = 0, grad_norm = 0;
  double return_mean = 0, value_mean = 0, adv_raw_mean = 0;
  double loss_vc = 0, cost_return_mean = 0, cost_value_mean = 0;  // PPO-Lagrangian only
  int gradient_steps = 0;
};

// PPO-Lagrangian's part of an update (rl/lagrangian.h): the cost critic V_c, trained with the reward
// critic's value loss (same form and coefficient, one more term of the total loss, in the same
// optimizer and gradient-norm clip), and lambda of the policy's advantage (A_r - lambda A_c)/(1 + lambda).
// The cost returns and advantages are those of the rewards (same code, on buf.costs and V_c).
struct CostTerms {
  kernels::Mlp* critic = nullptr;
  double lambda = 0;
};

class PpoUpdater {
 public:
  // plain: every kernel's plain twin (TrainConfig::implementation = "plain")
  explicit PpoUpdater(bool plain = false) : plain_(plain) {}
  // cost: PPO-Lagrangian (buf.has_cost(), adam's cost moments); null: PPO
  UpdateStats update(const PpoHyper& hp, ActorCritic& net, AdamState& adam, RolloutBuffer& buf, std::uint64_t seed,
                     const CostTerms* cost = nullptr);
  // optional: sees each minibatch's assembled gradient (net's grads, log-std included) before the
  // norm clip and the Adam step (the finite-difference test reads it)
  std::function<void(const ActorCritic& net)> on_gradient;

 private:
  void ensure(int chunk, int D, int A);
  kernels::TowerActivations actor_acts_, critic_acts_, cost_acts_;
  AlignedVector<float> X_, act_, logp_old_, adv_, ret_, vold_, logp_, dlogp_, dvalue_, dmean_;
  AlignedVector<float> cret_, cvold_, dcost_;
  std::vector<std::uint32_t> perm_;
  bool plain_ = false;
};

}  // namespace ir2l::rl
