// Instinct composition and the log-prob bookkeeping of each phase (MODEL.md §5) against hand values.
#include "rl/composition.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "common/philox.h"
#include "kernels/gaussian_head.h"
#include "rl/checkpoint.h"
#include "rl/rollout.h"
#include "rl/seeding.h"
#include "rl/trainer.h"
#include "sim/observation_layout.h"
#include "test_util.h"

namespace ir2l::rl {
namespace {

TEST(Composition, ModulationMapsAndClips) {
  EXPECT_FLOAT_EQ(modulation(-1.0f, false), 0.0f);
  EXPECT_FLOAT_EQ(modulation(0.0f, false), 0.5f);
  EXPECT_FLOAT_EQ(modulation(1.0f, false), 1.0f);
  EXPECT_FLOAT_EQ(modulation(2.0f, false), 1.5f);  // CODE: unclipped
  EXPECT_FLOAT_EQ(modulation(2.0f, true), 1.0f);   // PAPER: clipped
  EXPECT_FLOAT_EQ(modulation(-3.0f, true), 0.0f);
}

TEST(Composition, FinalActionIsTheMixture) {
  // two samples, ld 2: a_P = [(0.4, -0.2), (1, 1)], o = [(-0.6, 0.8, 0.2), (0, 0, 3)]
  const float a_p[4] = {0.4f, 1.0f, -0.2f, 1.0f};
  const float o[6] = {-0.6f, 0.0f, 0.8f, 0.0f, 0.2f, 3.0f};
  float af[4], m[2];
  compose_actions(a_p, o, 2, 2, false, af, m);
  // m0 = 0.6: 0.6*0.4 + 0.4*(-0.6) = 0; 0.6*(-0.2) + 0.4*0.8 = 0.2
  EXPECT_FLOAT_EQ(m[0], 0.6f);
  EXPECT_NEAR(af[0], 0.0f, 1e-7);
  EXPECT_NEAR(af[2], 0.2f, 1e-7);
  // m1 = 2 (unclipped): 2*1 + (-1)*0 = 2
  EXPECT_FLOAT_EQ(m[1], 2.0f);
  EXPECT_FLOAT_EQ(af[1], 2.0f);
  compose_actions(a_p, o, 2, 2, true, af, m);
  EXPECT_FLOAT_EQ(m[1], 1.0f);
  EXPECT_FLOAT_EQ(af[1], 1.0f);
}

double hand_log_prob(const float* mean, const float* logstd, const float* a, int A) {
  double lp = 0;
  for (int j = 0; j < A; ++j) {
    const double s = std::exp(static_cast<double>(logstd[j]));
    const double d = static_cast<double>(a[j]) - mean[j];
    lp += -d * d / (2 * s * s) - logstd[j] - 0.5 * std::log(2 * M_PI);
  }
  return lp;
}

TEST(Composition, PhaseTwoStoresLaggedInputRawSampleAndItsLogProb) {
  TrainConfig cfg = test::tiny_config();
  cfg.steps_per_update = 3;
  cfg.worlds = 2;
  // a frozen policy: save a fresh policy's checkpoint first
  Agent policy_agent = build_agent(cfg);
  const std::string dir = test::temp_dir("phase2_bookkeeping");
  std::filesystem::create_directories(dir);
  RunState st;
  st.config_text = to_toml(cfg);
  st.adam.reset(*policy_agent.policy);
  save_checkpoint(dir + "/p.bin", policy_agent, st);
  cfg.phase = "instinct";
  cfg.policy_checkpoint = dir + "/p.bin";
  Agent agent = build_agent(cfg);
  ASSERT_TRUE(agent.instinct.has_value());
  RolloutBuffer buf;
  collect_rollout(cfg, resolve_task_params(cfg), agent, 0, buf);
  ASSERT_EQ(buf.D, 94);
  ASSERT_EQ(buf.A, 3);
  const std::size_t ld = buf.ld(), TN = buf.samples();
  const std::uint64_t noise = derive_seed(cfg.seed, SeedPurpose::noise, 0);
  for (int t = 0; t < buf.T; ++t) {
    for (int w = 0; w < buf.N; ++w) {
      const std::size_t col = static_cast<std::size_t>(t * buf.N + w);
      float x[94], mean_i[3], o[3];
      for (int f = 0; f < 94; ++f) x[f] = buf.inputs[static_cast<std::size_t>(f) * ld + col];
      // lagged action: zeros at t = 0, else the policy's sample of step t-1
      if (t == 0) {
        EXPECT_EQ(x[92], 0.0f);
        EXPECT_EQ(x[93], 0.0f);
      } else {
        const std::size_t prev = col - static_cast<std::size_t>(buf.N);
        float xp[92], mp[2], eps[2];
        for (int f = 0; f < 92; ++f) xp[f] = buf.inputs[static_cast<std::size_t>(f) * ld + prev];
        agent.policy->actor_mean(xp, 1, 1, mp, 1);
        kernels::gaussian_noise({noise, static_cast<std::uint32_t>(t - 1), kStreamPolicy, 0},
                                static_cast<std::uint32_t>(w), 2, eps);
        for (int j = 0; j < 2; ++j)
          EXPECT_NEAR(x[92 + j], mp[j] + std::exp(agent.policy->logstd()[j]) * eps[j], 1e-5) << "t " << t << " w " << w;
      }
      agent.instinct->actor_mean(x, 1, 1, mean_i, 1);
      for (int j = 0; j < 3; ++j) o[j] = buf.actions[static_cast<std::size_t>(j) * TN + col];
      // the stored action is the raw 3-dim sample o (before m's mapping); log-prob over all 3 dims
      EXPECT_NEAR(buf.logp[col], hand_log_prob(mean_i, agent.instinct->logstd(), o, 3), 1e-4);
    }
  }
}

TEST(Composition, TransferStoresThePolicysOwnSample) {
  TrainConfig cfg = test::tiny_config();
  cfg.steps_per_update = 2;
  cfg.worlds = 2;
  Agent agent = build_agent(cfg);
  RolloutBuffer buf;
  collect_rollout(cfg, resolve_task_params(cfg), agent, 0, buf);
  ASSERT_EQ(buf.D, 92);
  ASSERT_EQ(buf.A, 2);
  for (std::size_t col = 0; col < buf.samples(); ++col) {
    float x[92], mean[2], a[2];
    for (int f = 0; f < 92; ++f) x[f] = buf.inputs[static_cast<std::size_t>(f) * buf.ld() + col];
    agent.policy->actor_mean(x, 1, 1, mean, 1);
    for (int j = 0; j < 2; ++j) a[j] = buf.actions[static_cast<std::size_t>(j) * buf.samples() + col];
    EXPECT_NEAR(buf.logp[col], hand_log_prob(mean, agent.policy->logstd(), a, 2), 1e-4);
  }
}

// network.instinct_modulation_bias moves exactly one parameter of a fresh instinct, the bias of its
// m_raw output, by the given amount, and with it the initial mean modulation; 0 is MODEL.md §4's init
TEST(Composition, InstinctModulationBiasShiftsOnlyTheMRawBias) {
  TrainConfig cfg = test::tiny_config();
  cfg.phase = "instinct";
  const Agent plain = build_agent(cfg);
  cfg.network.instinct_modulation_bias = 1.1f;
  const Agent shifted = build_agent(cfg);
  ASSERT_TRUE(plain.instinct.has_value() && shifted.instinct.has_value());
  const kernels::Mlp& a = plain.instinct->actor;
  const kernels::Mlp& b = shifted.instinct->actor;
  ASSERT_EQ(a.params.size(), b.params.size());
  const std::size_t m_bias = a.layer(a.num_layers() - 1).b + (kInstinctOutDim - 1);
  for (std::size_t i = 0; i < a.params.size(); ++i) {
    if (i == m_bias)
      EXPECT_FLOAT_EQ(b.params[i] - a.params[i], 1.1f);
    else
      ASSERT_EQ(a.params[i], b.params[i]) << "parameter " << i;
  }
  EXPECT_EQ(0, std::memcmp(plain.instinct->critic.params.data(), shifted.instinct->critic.params.data(),
                           plain.instinct->critic.params.size() * sizeof(float)));
  // the mean modulation at a zero input: near 1/2 with MODEL.md §4's init, near (tanh(1.1) + 1)/2 = 0.9 shifted
  std::vector<float> x(sim::kObsDim + kActionDim, 0.0f), mean_a(kInstinctOutDim), mean_b(kInstinctOutDim);
  plain.instinct->actor_mean(x.data(), 1, 1, mean_a.data(), 1);
  shifted.instinct->actor_mean(x.data(), 1, 1, mean_b.data(), 1);
  const float m_a = modulation(mean_a[2], false), m_b = modulation(mean_b[2], false);
  std::printf("initial mean m at x = 0: %.3f (MODEL.md init), %.3f (bias +1.1)\n", static_cast<double>(m_a),
              static_cast<double>(m_b));
  EXPECT_NEAR(m_a, 0.5f, 0.15f);
  EXPECT_NEAR(m_b, 0.9f, 0.1f);
}

}  // namespace
}  // namespace ir2l::rl
