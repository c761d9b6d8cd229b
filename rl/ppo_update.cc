#include "rl/ppo_update.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include "common/philox.h"
#include "kernels/gaussian_head.h"
#include "kernels/optim.h"
#include "kernels/ppo_loss.h"
#include "kernels/returns.h"
#include "rl/lagrangian.h"
#include "rl/pair_parallel.h"
#include "rl/seeding.h"

namespace ir2l::rl {
namespace {

void check_finite(double v, const char* what) {
  if (!std::isfinite(v)) throw DivergenceError(std::string(what) + " is " + (std::isnan(v) ? "NaN" : "inf"));
}

struct BatchMeans {
  double ret = 0, value = 0, adv_raw = 0;
};

// returns R of rewards r and values V, A = R − V and its mean, then A normalized over the batch
BatchMeans returns_and_advantages(const kernels::ReturnsConfig& rc, bool plain, const RolloutBuffer& buf,
                                  const float* rewards, const float* values, float* returns, float* adv) {
  const std::size_t n = buf.samples();
  (plain ? kernels::compute_returns_plain : kernels::compute_returns)(rc, buf.T, buf.N, rewards, buf.masks.data(),
                                                                      values, returns);
  kernels::compute_advantages(returns, values, n, adv);
  BatchMeans m;
  for (std::size_t i = 0; i < n; ++i) {
    m.ret += returns[i];
    m.value += values[i];
    m.adv_raw += adv[i];
  }
  m.ret /= static_cast<double>(n);
  m.value /= static_cast<double>(n);
  m.adv_raw /= static_cast<double>(n);
  if (plain)
    kernels::normalize_advantages_plain(adv, n);
  else
    kernels::normalize_advantages(adv, n);
  return m;
}

}  // namespace

void PpoUpdater::ensure(int chunk, int D, int A) {
  const auto c = static_cast<std::size_t>(chunk);
  X_.resize(static_cast<std::size_t>(D) * c);
  act_.resize(static_cast<std::size_t>(A) * c);
  dmean_.resize(static_cast<std::size_t>(A) * c);
  for (auto* v : {&logp_old_, &adv_, &ret_, &vold_, &logp_, &dlogp_, &dvalue_, &cret_, &cvold_, &dcost_}) v->resize(c);
}

UpdateStats PpoUpdater::update(const PpoHyper& hp, ActorCritic& net, AdamState& adam, RolloutBuffer& buf,
                               std::uint64_t seed, const CostTerms* cost) {
  const std::size_t n = buf.samples(), ld = buf.ld();
  const int A = buf.A, D = buf.D;
  UpdateStats st;

  // returns and normalized advantages over the whole batch
  kernels::ReturnsConfig rc{hp.gamma, hp.use_gae, hp.gae_lambda};
  const BatchMeans rm = returns_and_advantages(rc, plain_, buf, buf.rewards.data(), buf.values.data(),
                                               buf.returns.data(), buf.adv.data());
  st.return_mean = rm.ret;
  st.value_mean = rm.value;
  st.adv_raw_mean = rm.adv_raw;
  kernels::Mlp* const cost_critic = cost ? cost->critic : nullptr;
  if (cost_critic) {
    if (!buf.has_cost()) throw std::invalid_argument("PpoUpdater::update: a cost critic without the rollout's costs");
    // the same code on the costs: cost returns, A_c normalized, then the policy's combined advantage
    const BatchMeans cm = returns_and_advantages(rc, plain_, buf, buf.costs.data(), buf.cost_values.data(),
                                                 buf.cost_returns.data(), buf.cost_adv.data());
    st.cost_return_mean = cm.ret;
    st.cost_value_mean = cm.value;
    combine_advantages(buf.adv.data(), buf.cost_adv.data(), n, cost->lambda);
  }

  const kernels::PpoConfig pc{hp.clip, hp.value_coef, hp.entropy_coef, hp.clipped_value};
  const kernels::AdamConfig ac{hp.lr, 0.9f, 0.999f, hp.adam_eps};
  const std::size_t mb_size = n / static_cast<std::size_t>(hp.minibatches);  // BatchSampler, drop_last
  const bool shuffle = hp.minibatches > 1;
  const int chunk = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(hp.chunk), mb_size));
  if (shuffle)
    ensure(chunk, D, A);
  else {
    logp_.resize(static_cast<std::size_t>(chunk));
    dlogp_.resize(static_cast<std::size_t>(chunk));
    dvalue_.resize(static_cast<std::size_t>(chunk));
    dmean_.resize(static_cast<std::size_t>(A) * static_cast<std::size_t>(chunk));
    if (cost_critic) dcost_.resize(static_cast<std::size_t>(chunk));
  }
  perm_.resize(n);
  const int L_a = net.actor.num_layers(), L_c = net.critic.num_layers();
  double sum_w = 0;

  for (int epoch = 0; epoch < hp.epochs; ++epoch) {
    if (shuffle) {
      // Fisher–Yates from the counter RNG keyed by (update seed, epoch)
      std::iota(perm_.begin(), perm_.end(), 0u);
      CounterRng rng(seed, static_cast<std::uint32_t>(epoch), 0, kStreamMinibatch);
      for (std::size_t i = n - 1; i > 0; --i) {
        const std::uint64_t r = (static_cast<std::uint64_t>(rng.bits()) << 32) | rng.bits();
        std::swap(perm_[i], perm_[static_cast<std::size_t>(r % (i + 1))]);
      }
    }
    for (int mb = 0; mb < hp.minibatches; ++mb) {
      net.actor.zero_grads();
      net.critic.zero_grads();
      if (cost_critic) cost_critic->zero_grads();
      const std::size_t mb0 = static_cast<std::size_t>(mb) * mb_size;
      kernels::PpoLoss mb_loss;
      double mb_loss_vc = 0;
      const float entropy = kernels::gaussian_entropy(net.logstd(), A);
      for (std::size_t c0 = 0; c0 < mb_size; c0 += static_cast<std::size_t>(chunk)) {
        const int c = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(chunk), mb_size - c0));
        const auto uc = static_cast<std::size_t>(c);
        // the chunk's samples: a view into the rollout, or gathered through the permutation
        const float *X, *act, *lo, *adv, *ret, *vold, *cret = nullptr, *cvold = nullptr;
        int ldx, lda;
        if (!shuffle) {
          const std::size_t off = mb0 + c0;
          X = buf.inputs.data() + off;
          ldx = static_cast<int>(ld);
          act = buf.actions.data() + off;
          lda = static_cast<int>(n);
          lo = buf.logp.data() + off;
          adv = buf.adv.data() + off;
          ret = buf.returns.data() + off;
          vold = buf.values.data() + off;
          if (cost_critic) {
            cret = buf.cost_returns.data() + off;
            cvold = buf.cost_values.data() + off;
          }
        } else {
          for (std::size_t i = 0; i < uc; ++i) {
            const std::size_t s = perm_[mb0 + c0 + i];
            for (int f = 0; f < D; ++f)
              X_[static_cast<std::size_t>(f) * uc + i] = buf.inputs[static_cast<std::size_t>(f) * ld + s];
            for (int j = 0; j < A; ++j)
              act_[static_cast<std::size_t>(j) * uc + i] = buf.actions[static_cast<std::size_t>(j) * n + s];
            logp_old_[i] = buf.logp[s];
            adv_[i] = buf.adv[s];
            ret_[i] = buf.returns[s];
            vold_[i] = buf.values[s];
            if (cost_critic) {
              cret_[i] = buf.cost_returns[s];
              cvold_[i] = buf.cost_values[s];
            }
          }
          X = X_.data();
          ldx = c;
          act = act_.data();
          lda = c;
          lo = logp_old_.data();
          adv = adv_.data();
          ret = ret_.data();
          vold = vold_.data();
          cret = cret_.data();
          cvold = cvold_.data();
        }
        // forward both towers
        if (plain_) {
          kernels::tower_forward_train_plain(net.actor, X, ldx, c, actor_acts_);
          kernels::tower_forward_train_plain(net.critic, X, ldx, c, critic_acts_);
        } else {
          run_pair([&] { kernels::tower_forward_train(net.actor, X, ldx, c, actor_acts_); },
                   [&] { kernels::tower_forward_train(net.critic, X, ldx, c, critic_acts_); });
        }
        const float* mean = actor_acts_.out(L_a - 1);
        const int ldm = actor_acts_.ld();
        const float* value = critic_acts_.out(L_c - 1);
        (plain_ ? kernels::gaussian_log_prob_plain : kernels::gaussian_log_prob)(mean, ldm, net.logstd(), act, lda, A,
                                                                                 c, logp_.data());
        kernels::PpoInputs in{c, logp_.data(), lo, adv, value, vold, ret, entropy};
        const kernels::PpoLoss loss =
            (plain_ ? kernels::ppo_loss_plain : kernels::ppo_loss)(pc, in, dlogp_.data(), dvalue_.data());
        // weights c/B: the chunks' means add up to the minibatch mean
        const double w = static_cast<double>(c) / static_cast<double>(mb_size);
        const auto wf = static_cast<float>(w);
        for (std::size_t i = 0; i < uc; ++i) {
          dlogp_[i] *= wf;
          dvalue_[i] *= wf;
        }
        mb_loss.policy += w * loss.policy;
        mb_loss.value += w * loss.value;
        mb_loss.entropy += w * loss.entropy;
        mb_loss.total += w * loss.total;
        mb_loss.clip_fraction += w * loss.clip_fraction;
        mb_loss.approx_kl += w * loss.approx_kl;
        // the cost critic: the value part of the same loss on (V_c, V_c old, cost returns)
        if (cost_critic) {
          (plain_ ? kernels::tower_forward_train_plain : kernels::tower_forward_train)(*cost_critic, X, ldx, c,
                                                                                       cost_acts_);
          const float* vc = cost_acts_.out(cost_critic->num_layers() - 1);
          kernels::PpoInputs cin{c, logp_.data(), lo, adv, vc, cvold, cret, 0.0f};
          const kernels::PpoLoss cl =
              (plain_ ? kernels::ppo_loss_plain : kernels::ppo_loss)(pc, cin, nullptr, dcost_.data());
          for (std::size_t i = 0; i < uc; ++i) dcost_[i] *= wf;
          mb_loss_vc += w * cl.value;
          mb_loss.total += w * static_cast<double>(hp.value_coef) * cl.value;
          (plain_ ? kernels::tower_backward_plain : kernels::tower_backward)(*cost_critic, X, ldx, c, cost_acts_,
                                                                             dcost_.data(), c, /*accumulate=*/true);
        }
        // backward
        (plain_ ? kernels::gaussian_log_prob_backward_plain : kernels::gaussian_log_prob_backward)(
            mean, ldm, net.logstd(), act, lda, A, c, dlogp_.data(), dmean_.data(), c, net.actor.dextra(),
            /*accumulate=*/true);
        if (plain_) {
          kernels::tower_backward_plain(net.actor, X, ldx, c, actor_acts_, dmean_.data(), c, /*accumulate=*/true);
          kernels::tower_backward_plain(net.critic, X, ldx, c, critic_acts_, dvalue_.data(), c, /*accumulate=*/true);
        } else {
          run_pair(
              [&] {
                kernels::tower_backward(net.actor, X, ldx, c, actor_acts_, dmean_.data(), c, /*accumulate=*/true);
              },
              [&] {
                kernels::tower_backward(net.critic, X, ldx, c, critic_acts_, dvalue_.data(), c, /*accumulate=*/true);
              });
        }
      }
      check_finite(mb_loss.policy, "the policy loss");
      check_finite(mb_loss.value, "the value loss");
      check_finite(mb_loss.total, "the total loss");
      if (cost_critic) check_finite(mb_loss_vc, "the cost value loss");
      kernels::ppo_add_entropy_grad(pc, net.actor.dextra(), A);
      if (on_gradient) on_gradient(net);
      const kernels::Buffer grads[] = {
          {net.actor.grads.data(), net.actor.grads.size()},
          {net.critic.grads.data(), net.critic.grads.size()},
          {cost_critic ? cost_critic->grads.data() : nullptr, cost_critic ? cost_critic->grads.size() : 0}};
      const float gnorm = (plain_ ? kernels::clip_grad_norm_plain : kernels::clip_grad_norm)(
          std::span<const kernels::Buffer>(grads, cost_critic ? 3 : 2), hp.max_grad_norm);
      check_finite(gnorm, "the gradient norm");
      ++adam.step;
      const auto adam_step = plain_ ? kernels::adam_step_plain : kernels::adam_step;
      adam_step(ac, adam.step, net.actor.params.data(), net.actor.grads.data(), adam.m_actor.data(),
                adam.v_actor.data(), net.actor.params.size());
      adam_step(ac, adam.step, net.critic.params.data(), net.critic.grads.data(), adam.m_critic.data(),
                adam.v_critic.data(), net.critic.params.size());
      if (cost_critic) {
        adam_step(ac, adam.step, cost_critic->params.data(), cost_critic->grads.data(), adam.m_cost.data(),
                  adam.v_cost.data(), cost_critic->params.size());
        for (float x : cost_critic->params)
          if (!std::isfinite(x)) throw DivergenceError("a cost critic parameter is NaN or inf after the Adam step");
      }
      if (!net.all_finite()) throw DivergenceError("a parameter is NaN or inf after the Adam step");
      st.loss_pi += mb_loss.policy;
      st.loss_v += mb_loss.value;
      st.entropy += mb_loss.entropy;
      st.loss_total += mb_loss.total;
      st.clip_fraction += mb_loss.clip_fraction;
      st.approx_kl += mb_loss.approx_kl;
      st.grad_norm += gnorm;
      st.loss_vc += mb_loss_vc;
      st.gradient_steps += 1;
      sum_w += 1;
    }
  }
  for (double* v : {&st.loss_pi, &st.loss_v, &st.entropy, &st.loss_total, &st.clip_fraction, &st.approx_kl,
                    &st.grad_norm, &st.loss_vc})
    *v /= sum_w;
  return st;
}

}  // namespace ir2l::rl
