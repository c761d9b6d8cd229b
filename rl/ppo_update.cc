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
#include "rl/pair_parallel.h"
#include "rl/seeding.h"

namespace ir2l::rl {
namespace {

void check_finite(double v, const char* what) {
  if (!std::isfinite(v)) throw DivergenceError(std::string(what) + " is " + (std::isnan(v) ? "NaN" : "inf"));
}

}  // namespace

void PpoUpdater::ensure(int chunk, int D, int A) {
  const auto c = static_cast<std::size_t>(chunk);
  X_.resize(static_cast<std::size_t>(D) * c);
  act_.resize(static_cast<std::size_t>(A) * c);
  dmean_.resize(static_cast<std::size_t>(A) * c);
  for (auto* v : {&logp_old_, &adv_, &ret_, &vold_, &logp_, &dlogp_, &dvalue_}) v->resize(c);
}

UpdateStats PpoUpdater::update(const PpoHyper& hp, ActorCritic& net, AdamState& adam, RolloutBuffer& buf,
                               std::uint64_t seed) {
  const std::size_t n = buf.samples(), ld = buf.ld();
  const int A = buf.A, D = buf.D;
  UpdateStats st;

  // returns and normalized advantages over the whole batch
  kernels::ReturnsConfig rc{hp.gamma, hp.use_gae, hp.gae_lambda};
  (plain_ ? kernels::compute_returns_plain : kernels::compute_returns)(
      rc, buf.T, buf.N, buf.rewards.data(), buf.masks.data(), buf.values.data(), buf.returns.data());
  kernels::compute_advantages(buf.returns.data(), buf.values.data(), n, buf.adv.data());
  for (std::size_t i = 0; i < n; ++i) {
    st.return_mean += buf.returns[i];
    st.value_mean += buf.values[i];
    st.adv_raw_mean += buf.adv[i];
  }
  st.return_mean /= static_cast<double>(n);
  st.value_mean /= static_cast<double>(n);
  st.adv_raw_mean /= static_cast<double>(n);
  if (plain_)
    kernels::normalize_advantages_plain(buf.adv.data(), n);
  else
    kernels::normalize_advantages(buf.adv.data(), n);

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
      const std::size_t mb0 = static_cast<std::size_t>(mb) * mb_size;
      kernels::PpoLoss mb_loss;
      const float entropy = kernels::gaussian_entropy(net.logstd(), A);
      for (std::size_t c0 = 0; c0 < mb_size; c0 += static_cast<std::size_t>(chunk)) {
        const int c = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(chunk), mb_size - c0));
        const auto uc = static_cast<std::size_t>(c);
        // the chunk's samples: a view into the rollout, or gathered through the permutation
        const float *X, *act, *lo, *adv, *ret, *vold;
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
          }
          X = X_.data();
          ldx = c;
          act = act_.data();
          lda = c;
          lo = logp_old_.data();
          adv = adv_.data();
          ret = ret_.data();
          vold = vold_.data();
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
      kernels::ppo_add_entropy_grad(pc, net.actor.dextra(), A);
      if (on_gradient) on_gradient(net);
      const kernels::Buffer grads[] = {{net.actor.grads.data(), net.actor.grads.size()},
                                       {net.critic.grads.data(), net.critic.grads.size()}};
      const float gnorm = (plain_ ? kernels::clip_grad_norm_plain : kernels::clip_grad_norm)(
          std::span<const kernels::Buffer>(grads), hp.max_grad_norm);
      check_finite(gnorm, "the gradient norm");
      ++adam.step;
      const auto adam_step = plain_ ? kernels::adam_step_plain : kernels::adam_step;
      adam_step(ac, adam.step, net.actor.params.data(), net.actor.grads.data(), adam.m_actor.data(),
                adam.v_actor.data(), net.actor.params.size());
      adam_step(ac, adam.step, net.critic.params.data(), net.critic.grads.data(), adam.m_critic.data(),
                adam.v_critic.data(), net.critic.params.size());
      if (!net.all_finite()) throw DivergenceError("a parameter is NaN or inf after the Adam step");
      st.loss_pi += mb_loss.policy;
      st.loss_v += mb_loss.value;
      st.entropy += mb_loss.entropy;
      st.loss_total += mb_loss.total;
      st.clip_fraction += mb_loss.clip_fraction;
      st.approx_kl += mb_loss.approx_kl;
      st.grad_norm += gnorm;
      st.gradient_steps += 1;
      sum_w += 1;
    }
  }
  for (double* v :
       {&st.loss_pi, &st.loss_v, &st.entropy, &st.loss_total, &st.clip_fraction, &st.approx_kl, &st.grad_norm})
    *v /= sum_w;
  return st;
}

}  // namespace ir2l::rl
