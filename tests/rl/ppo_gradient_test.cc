// Finite-difference check of the whole PPO gradient as rl::PpoUpdater assembles it (docs/MODEL.md
// §7): tower forward/backward of actor and critic, the Gaussian head's log-prob and its log-std
// gradient, the clipped surrogate, the clipped value loss, the entropy bonus's log-std gradient,
// the chunk weights c/B, the minibatch gather through the shuffled permutation, several epochs.
//
// The analytic side is the production code's own gradient, read through PpoUpdater::on_gradient
// (before the norm clip and Adam) and summed over every gradient step of one update. With lr = 0 the
// parameters never move, so that sum is the gradient of Σ over steps of the minibatch losses L_k;
// with equal minibatches (drop_last drops nothing) Σ_k L_k over one epoch is K times the loss over
// the whole batch, whatever the permutation: the sum must equal epochs · K · ∇L.
//
// The numeric side is a double-precision re-implementation of L (tests/kernels/test_util.h's
// ref_tower for the towers, the loss written out below from docs/MODEL.md §7) differentiated by
// central differences at the production's float parameters, step 1e-6: truncation error ~h²·|L'''|
// ≈ 1e-12 and round-off ~1e-16·|L|/h ≈ 1e-10, so the difference measures the float gradient's own
// error. Its value is also checked against the loss the production update reports, so the
// re-implementation is the loss the production code computes.
//
// The instinct (docs/MODEL.md §5) is trained by the same update on its own raw output o = (a_I, m_raw)
// (A = 3) with inputs x_I = s ⊕ a_P: the composition a_F = m·a_P + (1 − m)·a_I enters its PPO gradient
// only through those inputs and the reward, so the instinct case builds x_I from a policy's sampled
// actions and checks the 3-dimensional head.
//
// Samples are drawn so that every branch of the clipped losses occurs (ratio below, inside and above
// [1 − ε, 1 + ε]; value change inside the clip and outside it, with either square larger), and none
// lies within 1e-3 of a kink, where a central difference would straddle it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <ostream>
#include <string>
#include <vector>

#include "common/philox.h"
#include "kernels/gaussian_head.h"
#include "rl/actor_critic.h"
#include "rl/agent.h"
#include "rl/composition.h"
#include "rl/ppo_update.h"
#include "rl/rollout.h"
#include "tests/kernels/test_util.h"

namespace ir2l::rl {
namespace {

using kernels::test::ref_tower;

struct Case {
  const char* name;
  bool instinct;  // train an instinct (A = 3, inputs s ⊕ a_P) instead of a policy (A = 2)
  int minibatches, epochs, chunk;
  bool plain;  // the kernels' plain twins
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

// the fixed data of the loss: the rollout's samples as the update reads them
struct Samples {
  int n = 0, D = 0, A = 0;
  std::vector<double> X, act, lpo, adv, ret, vold;  // X[D][n], act[A][n]
};

struct Regimes {
  int ratio_low = 0, ratio_inside = 0, ratio_high = 0;
  int value_inside = 0, value_first = 0, value_second = 0;
  double kink_margin = 1e9;  // smallest distance of a sample to a kink
};

struct RefLoss {
  double policy = 0, value = 0, entropy = 0, total = 0;
};

// L = −mean(min(ρA, clip(ρ)A)) + c_V·½·mean(max((V−R)², (V_o + clip(V−V_o) − R)²)) − c_H·H
RefLoss ref_loss(const ActorCritic& net, const std::vector<double>& pa, const std::vector<double>& pc, const Samples& s,
                 const PpoHyper& hp, Regimes* reg = nullptr) {
  const std::vector<double> mean = ref_tower(net.actor, pa, s.X, s.n);
  const std::vector<double> value = ref_tower(net.critic, pc, s.X, s.n);
  const double* logstd = pa.data() + net.actor.extra_offset();
  const double eps = hp.clip, half_log_2pi = 0.5 * std::log(2.0 * std::numbers::pi);
  double surr = 0, vl = 0, H = 0;
  for (int j = 0; j < s.A; ++j) H += 0.5 + half_log_2pi + logstd[j];
  for (int i = 0; i < s.n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    double logp = 0;
    for (int j = 0; j < s.A; ++j) {
      const std::size_t k = static_cast<std::size_t>(j) * static_cast<std::size_t>(s.n) + ui;
      const double d = s.act[k] - mean[k], var = std::exp(2.0 * logstd[j]);
      logp += -d * d / (2.0 * var) - logstd[j] - half_log_2pi;
    }
    const double ratio = std::exp(logp - s.lpo[ui]), A = s.adv[ui];
    const double rc = std::clamp(ratio, 1.0 - eps, 1.0 + eps);
    surr += std::min(ratio * A, rc * A);
    const double V = value[ui], Vo = s.vold[ui], R = s.ret[ui];
    const double e1 = V - R, dv = V - Vo, e2 = Vo + std::clamp(dv, -eps, eps) - R;
    vl += hp.clipped_value ? std::max(e1 * e1, e2 * e2) : e1 * e1;
    if (reg != nullptr) {
      (ratio < 1.0 - eps ? reg->ratio_low : ratio > 1.0 + eps ? reg->ratio_high : reg->ratio_inside) += 1;
      double margin = std::min(std::abs(ratio - (1.0 - eps)), std::abs(ratio - (1.0 + eps)));
      margin = std::min(margin, std::min(std::abs(dv - eps), std::abs(dv + eps)));
      if (std::abs(dv) <= eps) {
        ++reg->value_inside;
      } else {
        (e1 * e1 >= e2 * e2 ? reg->value_first : reg->value_second) += 1;
        margin = std::min(margin, std::abs(e1 * e1 - e2 * e2));
      }
      reg->kink_margin = std::min(reg->kink_margin, margin);
    }
  }
  RefLoss L;
  L.policy = -surr / s.n;
  L.value = 0.5 * vl / s.n;
  L.entropy = H;
  L.total = L.policy + hp.value_coef * L.value - hp.entropy_coef * H;
  return L;
}

std::vector<double> as_double(const AlignedVector<float>& v) { return std::vector<double>(v.begin(), v.end()); }

class PpoGradient : public ::testing::TestWithParam<Case> {};

TEST_P(PpoGradient, MatchesCentralDifferencesOfTheLoss) {
  const Case& cs = GetParam();
  constexpr int kObs = 5, T = 4, W = 7;  // 28 samples, ld (T + 1)·W = 35
  const int A = cs.instinct ? kInstinctOutDim : kActionDim;
  const int D = cs.instinct ? kObs + kActionDim : kObs;
  ActorCritic net(TowerShape{D, A, 2, 6}, 0.6f);
  net.init(11, cs.instinct ? 1 : 0);
  const float logstd0[3] = {-0.45f, -0.2f, 0.15f};  // distinct entries, so a mixed-up index shows
  for (int j = 0; j < A; ++j) net.actor.extra()[j] = logstd0[j];

  RolloutBuffer buf;
  buf.resize(T, W, D, A);
  const std::size_t n = buf.samples(), ld = buf.ld();
  CounterRng rng(2027, cs.instinct ? 1u : 0u, 0, kStreamActions);
  for (int f = 0; f < kObs; ++f)
    for (std::size_t i = 0; i < ld; ++i) buf.inputs[static_cast<std::size_t>(f) * ld + i] = rng.uniform(-1.5f, 1.5f);
  if (cs.instinct) {  // x_I = s ⊕ a_P with a_P sampled from a policy on s
    ActorCritic policy(TowerShape{kObs, kActionDim, 2, 6}, 0.5f);
    policy.init(12, 0);
    std::vector<float> s(static_cast<std::size_t>(kObs) * ld), mean(kActionDim * ld);
    std::copy_n(buf.inputs.data(), s.size(), s.begin());
    policy.actor_mean(s.data(), static_cast<int>(ld), static_cast<int>(ld), mean.data(), static_cast<int>(ld), true);
    kernels::gaussian_sample(mean.data(), static_cast<int>(ld), policy.logstd(), kActionDim, static_cast<int>(ld),
                             kernels::NoiseKey{5, 0, kStreamPolicy, 0}, buf.inputs.data() + kObs * ld,
                             static_cast<int>(ld));
  }
  // actions around the current mean; logp_old and V_old off the current ones by up to ±0.5, so
  // that clipping happens both ways
  Samples smp;
  smp.n = static_cast<int>(n);
  smp.D = D;
  smp.A = A;
  smp.X.resize(static_cast<std::size_t>(D) * n);
  for (int f = 0; f < D; ++f)
    for (std::size_t i = 0; i < n; ++i)
      smp.X[static_cast<std::size_t>(f) * n + i] = buf.inputs[static_cast<std::size_t>(f) * ld + i];
  std::vector<double> Xall(buf.inputs.begin(), buf.inputs.end());
  const std::vector<double> pa0 = as_double(net.actor.params), pc0 = as_double(net.critic.params);
  const std::vector<double> mean0 = ref_tower(net.actor, pa0, smp.X, smp.n);
  const std::vector<double> v0 = ref_tower(net.critic, pc0, Xall, static_cast<int>(ld));
  for (int j = 0; j < A; ++j)
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * n + i;
      buf.actions[k] = static_cast<float>(mean0[k]) + std::exp(logstd0[j]) * rng.uniform(-1.5f, 1.5f);
    }
  for (std::size_t i = 0; i < n; ++i) {
    double logp = 0;
    for (int j = 0; j < A; ++j) {
      const std::size_t k = static_cast<std::size_t>(j) * n + i;
      const double d = buf.actions[k] - mean0[k];
      logp += -d * d / (2.0 * std::exp(2.0 * logstd0[j])) - logstd0[j] - 0.5 * std::log(2.0 * std::numbers::pi);
    }
    buf.logp[i] = static_cast<float>(logp) + rng.uniform(-0.5f, 0.5f);
    buf.rewards[i] = rng.uniform(-1.0f, 1.0f);
  }
  for (std::size_t i = 0; i < ld; ++i) {
    buf.values[i] = static_cast<float>(v0[i]) + rng.uniform(-0.5f, 0.5f);
    if (i >= static_cast<std::size_t>(W) && rng.uniform() < 0.15f) buf.masks[i] = 0.0f;  // some episode ends
  }

  PpoHyper hp;
  hp.epochs = cs.epochs;
  hp.minibatches = cs.minibatches;
  hp.chunk = cs.chunk;
  hp.entropy_coef = 0.05f;
  hp.lr = 0.0f;              // the parameters stay where the finite differences are taken
  hp.max_grad_norm = 1e30f;  // no clipping (it scales the step, not the gradient read here)
  hp.use_gae = true;
  ASSERT_EQ(n % static_cast<std::size_t>(hp.minibatches), 0u);

  AdamState adam;
  adam.reset(net);
  PpoUpdater updater(cs.plain);
  std::vector<double> ga(net.actor.params.size(), 0.0), gc(net.critic.params.size(), 0.0);
  int steps = 0;
  updater.on_gradient = [&](const ActorCritic& g) {
    for (std::size_t i = 0; i < ga.size(); ++i) ga[i] += g.actor.grads[i];
    for (std::size_t i = 0; i < gc.size(); ++i) gc[i] += g.critic.grads[i];
    ++steps;
  };
  const AlignedVector<float> params_before = net.actor.params;
  const UpdateStats st = updater.update(hp, net, adam, buf, 99);
  ASSERT_EQ(steps, hp.epochs * hp.minibatches);
  ASSERT_EQ(st.gradient_steps, steps);
  ASSERT_EQ(std::memcmp(params_before.data(), net.actor.params.data(), params_before.size() * sizeof(float)), 0)
      << "lr = 0 must leave the parameters unchanged";

  // the loss's fixed data, as the update left it: normalized advantages, returns, old values
  smp.act.assign(buf.actions.begin(), buf.actions.end());
  smp.lpo.assign(buf.logp.begin(), buf.logp.end());
  smp.adv.assign(buf.adv.begin(), buf.adv.end());
  smp.ret.assign(buf.returns.begin(), buf.returns.end());
  smp.vold.assign(buf.values.begin(), buf.values.begin() + static_cast<long>(n));

  Regimes reg;
  const RefLoss L0 = ref_loss(net, pa0, pc0, smp, hp, &reg);
  std::printf("[ measured ] %s: ratio low/inside/high %d/%d/%d, value inside/first/second %d/%d/%d, kink margin %.2e\n",
              cs.name, reg.ratio_low, reg.ratio_inside, reg.ratio_high, reg.value_inside, reg.value_first,
              reg.value_second, reg.kink_margin);
  EXPECT_GE(reg.ratio_low, 2);
  EXPECT_GE(reg.ratio_inside, 2);
  EXPECT_GE(reg.ratio_high, 2);
  EXPECT_GE(reg.value_inside, 2);
  EXPECT_GE(reg.value_first, 2);
  EXPECT_GE(reg.value_second, 2);
  ASSERT_GT(reg.kink_margin, 1e-3);
  // the re-implementation is the production loss (the update's means over its gradient steps; the
  // float forward pass makes them differ by float round-off, ~1e-7 relative)
  EXPECT_NEAR(st.loss_pi, L0.policy, 2e-6 * (1 + std::abs(L0.policy)));
  EXPECT_NEAR(st.loss_v, L0.value, 2e-6 * (1 + std::abs(L0.value)));
  EXPECT_NEAR(st.entropy, L0.entropy, 2e-6 * (1 + std::abs(L0.entropy)));
  EXPECT_NEAR(st.loss_total, L0.total, 2e-6 * (1 + std::abs(L0.total)));

  // central differences of epochs·K·L, parameter by parameter (the padding of the flat buffers
  // included: its gradient is 0 on both sides)
  const double scale = static_cast<double>(hp.epochs * hp.minibatches), h = 1e-6;
  struct Tower {
    const char* name;
    const std::vector<double>& grad;
    bool actor;
  };
  for (const Tower& tw : {Tower{"actor", ga, true}, Tower{"critic", gc, false}}) {
    std::vector<double> pa = pa0, pc = pc0;
    std::vector<double>& p = tw.actor ? pa : pc;
    std::vector<double> fd(p.size());
    double gmax = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double x = p[i];
      p[i] = x + h;
      const double up = ref_loss(net, pa, pc, smp, hp).total;
      p[i] = x - h;
      const double down = ref_loss(net, pa, pc, smp, hp).total;
      p[i] = x;
      fd[i] = scale * (up - down) / (2 * h);
      gmax = std::max(gmax, std::abs(fd[i]));
    }
    ASSERT_GT(gmax, 1e-2) << tw.name;
    // Tolerance: the float gradient's error. Each sample's terms carry ~1e-7 relative round-off
    // through two hidden layers and the head, summed over 28 samples, K minibatches and the epochs:
    // measured worst 3.3e-7 of the largest entry (fast and plain twins, all six cases), so 5e-6 of
    // it leaves a margin of 15. A wrong term is far larger: a flipped entropy gradient moves each
    // log-std entry by 2·c_H·epochs·K = 0.1 to 0.8, i.e. 4e-2 of the largest entry or more.
    double worst = 0;
    std::size_t worst_i = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double err = std::abs(tw.grad[i] - fd[i]);
      if (err > worst) {
        worst = err;
        worst_i = i;
      }
      EXPECT_NEAR(tw.grad[i], fd[i], 5e-6 * gmax + 2e-5 * std::abs(fd[i]))
          << cs.name << " " << tw.name << " parameter " << i
          << (tw.actor && i >= net.actor.extra_offset() ? " (log-std)" : "");
    }
    std::printf("[ measured ] %s %s: max |grad| %.3e, worst |grad - fd| %.2e (%.1e of max) at %zu\n", cs.name, tw.name,
                gmax, worst, worst / gmax, worst_i);
  }
  // the log-std entries, each on its own (the entropy term's share of them is 2·c_H·epochs·K)
  for (int j = 0; j < A; ++j) {
    const std::size_t i = net.actor.extra_offset() + static_cast<std::size_t>(j);
    std::vector<double> pa = pa0;
    pa[i] += h;
    const double up = ref_loss(net, pa, pc0, smp, hp).total;
    pa[i] -= 2 * h;
    const double down = ref_loss(net, pa, pc0, smp, hp).total;
    EXPECT_NEAR(ga[i], scale * (up - down) / (2 * h), 1e-4) << cs.name << " log-std " << j;
  }
}

INSTANTIATE_TEST_SUITE_P(PolicyAndInstinct, PpoGradient,
                         ::testing::Values(Case{"policy_one_minibatch_chunked", false, 1, 2, 6, false},
                                           Case{"policy_shuffled_chunked", false, 2, 2, 5, false},
                                           Case{"policy_shuffled_chunked_plain", false, 2, 2, 5, true},
                                           Case{"instinct_one_minibatch_chunked", true, 1, 1, 9, false},
                                           Case{"instinct_shuffled_chunked", true, 4, 2, 3, false},
                                           Case{"instinct_shuffled_chunked_plain", true, 4, 2, 3, true}),
                         [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace ir2l::rl
