// PPO-Lagrangian (rl/lagrangian.h): the multiplier's Adam step against a plain re-computation, its
// sign and clamps; the combined advantage; cost returns from the reward-return code; a short run is
// thread-independent, resumes bit for bit and writes its progress columns; bad keys are named.
#include "rl/lagrangian.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "kernels/returns.h"
#include "rl/checkpoint.h"
#include "rl/ppo_update.h"
#include "rl/progress_log.h"
#include "rl/rollout.h"
#include "rl/seeding.h"
#include "rl/trainer.h"
#include "test_util.h"

namespace ir2l::rl {
namespace {

using test::same_params;

bool same_floats(const AlignedVector<float>& a, const AlignedVector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// a short lagrangian run with collisions: hazards on, a limit below what a random policy collects
TrainConfig lagrangian_config() {
  TrainConfig c = test::tiny_config();
  c.algorithm = "ppo_lagrangian";
  c.task = "goal";
  c.worlds = 8;  // 8 x 200 steps: a fresh policy collides (0.75 per episode at seed 1)
  c.lagrangian.cost_limit = 0.5f;
  c.lagrangian.lambda_lr = 0.1f;
  return c;
}

TEST(Lagrange, AdamStepMatchesAPlainRecomputation) {
  LagrangianConfig c;
  c.cost_limit = 25;
  c.lambda_lr = 0.035f;
  LagrangeState s = lagrange_start(c);
  EXPECT_DOUBLE_EQ(s.lambda, static_cast<double>(0.001f));
  // Adam (PyTorch defaults) on L(l) = -l (J - d): dL/dl = d - J
  double l = static_cast<double>(0.001f), m = 0, v = 0;
  const double costs[] = {40, 31, 26, 10, 0, 0, 0, 0, 0, 60};
  for (int t = 1; t <= 10; ++t) {
    const double g = 25.0 - costs[t - 1];
    m = 0.9 * m + 0.1 * g;
    v = 0.999 * v + 0.001 * g * g;
    const double mh = m / (1 - std::pow(0.9, t)), vh = v / (1 - std::pow(0.999, t));
    l = std::max(0.0, l - static_cast<double>(0.035f) * mh / (std::sqrt(vh) + 1e-8));
    const double got = update_lagrange(s, c, costs[t - 1]);
    SCOPED_TRACE("step " + std::to_string(t));
    EXPECT_NEAR(got, l, 1e-12);
    EXPECT_EQ(s.step, t);
  }
  // the first step of Adam moves by about lr: up when the cost is over the limit
  LagrangeState up = lagrange_start(c), down = lagrange_start(c);
  EXPECT_NEAR(update_lagrange(up, c, 40) - 0.001, 0.035, 1e-6);
  EXPECT_EQ(update_lagrange(down, c, 10), 0.0);  // below the limit: clamped at 0
}

TEST(Lagrange, UpperClamp) {
  LagrangianConfig c;
  c.lambda_lr = 1;
  c.lambda_max = 0.5f;
  LagrangeState s = lagrange_start(c);
  for (int k = 0; k < 5; ++k) update_lagrange(s, c, 100);
  EXPECT_EQ(s.lambda, 0.5);
  c.lambda_max = -1;  // none
  for (int k = 0; k < 5; ++k) update_lagrange(s, c, 100);
  EXPECT_GT(s.lambda, 4.0);
}

TEST(Lagrange, CombinedAdvantage) {
  float adv[] = {1.0f, -2.0f, 0.5f};
  const float adv_c[] = {2.0f, 1.0f, -1.0f};
  combine_advantages(adv, adv_c, 3, 0.5);
  EXPECT_FLOAT_EQ(adv[0], (1.0f - 1.0f) / 1.5f);
  EXPECT_FLOAT_EQ(adv[1], (-2.0f - 0.5f) / 1.5f);
  EXPECT_FLOAT_EQ(adv[2], (0.5f + 0.5f) / 1.5f);
  float same[] = {1.0f, -2.0f};
  combine_advantages(same, adv_c, 2, 0.0);
  EXPECT_EQ(same[0], 1.0f);
  EXPECT_EQ(same[1], -2.0f);
}

// the rollout stores c = h; the update's cost returns are compute_returns on (c, masks, V_c)
TEST(Lagrange, CostReturnsAreTheRewardReturnsCodeOnCosts) {
  TrainConfig c = lagrangian_config();
  c.ppo.gamma = 0.9f;
  // enough episodes that a fresh policy collides whatever the build's vector width: the 8 of
  // lagrangian_config() never collide with AVX-512 bits, these 32 do 86 times
  c.worlds = 32;
  validate(c);
  Agent agent = build_agent(c);
  ASSERT_TRUE(agent.cost_critic.has_value());
  RunState st;
  st.adam.reset(*agent.policy);
  st.adam.reset_cost(*agent.cost_critic);
  RolloutBuffer buf;
  const RolloutStats roll = collect_rollout(c, resolve_task_params(c), agent, 0, buf);
  ASSERT_TRUE(buf.has_cost());
  double sum_c = 0;
  for (float x : buf.costs) sum_c += x;
  EXPECT_EQ(sum_c, roll.collisions);
  EXPECT_GT(sum_c, 0.0) << "the test needs collisions";
  // V_c is the cost critic's output on the stored inputs
  AlignedVector<float> vc(buf.ld());
  kernels::tower_infer_plain(*agent.cost_critic, buf.inputs.data(), static_cast<int>(buf.ld()),
                             static_cast<int>(buf.ld()), vc.data(), static_cast<int>(buf.ld()));
  for (std::size_t i = 0; i < vc.size(); ++i) EXPECT_NEAR(vc[i], buf.cost_values[i], 1e-5f);
  const AlignedVector<float> cost_values = buf.cost_values;
  PpoUpdater ppo;
  CostTerms cost{&*agent.cost_critic, 0.3};
  const UpdateStats u = ppo.update(c.ppo, *agent.policy, st.adam, buf, 7, &cost);
  AlignedVector<float> want(buf.samples());
  kernels::compute_returns({c.ppo.gamma, false, 0.95f}, buf.T, buf.N, buf.costs.data(), buf.masks.data(),
                           cost_values.data(), want.data());
  EXPECT_TRUE(same_floats(want, buf.cost_returns));
  double mean = 0;
  for (float x : want) mean += x;
  EXPECT_NEAR(u.cost_return_mean, mean / static_cast<double>(want.size()), 1e-9);
  EXPECT_GT(u.loss_vc, 0.0);
  // the cost critic and its moments moved
  EXPECT_NE(st.adam.m_cost[0], 0.0f);
}

// the plain twins (TrainConfig::implementation = "plain") on the same rollout: the cost critic's
// forward, value loss, backward and Adam step agree with the fast path within float rounding
TEST(Lagrange, PlainTwinUpdateOnTheSameRollout) {
  TrainConfig c = lagrangian_config();
  validate(c);
  Agent agent = build_agent(c);
  RolloutBuffer buf;
  collect_rollout(c, resolve_task_params(c), agent, 0, buf);
  RolloutBuffer buf_plain = buf;
  Agent fast = agent, plain = agent;
  RunState sf, sp;
  for (auto* p : {&sf, &sp}) {
    p->adam.reset(*agent.policy);
    p->adam.reset_cost(*agent.cost_critic);
  }
  CostTerms cf{&*fast.cost_critic, 0.4}, cp{&*plain.cost_critic, 0.4};
  const UpdateStats uf = PpoUpdater(false).update(c.ppo, *fast.policy, sf.adam, buf, 7, &cf);
  const UpdateStats up = PpoUpdater(true).update(c.ppo, *plain.policy, sp.adam, buf_plain, 7, &cp);
  EXPECT_NEAR(uf.loss_vc, up.loss_vc, 1e-5 * std::max(1.0, uf.loss_vc));
  EXPECT_NEAR(uf.loss_total, up.loss_total, 1e-5 * std::max(1.0, std::fabs(uf.loss_total)));
  double worst = 0, moved = 0;
  for (std::size_t i = 0; i < fast.cost_critic->params.size(); ++i) {
    const double f = fast.cost_critic->params[i];
    worst = std::max(worst, std::fabs(f - plain.cost_critic->params[i]) / std::max(1e-2, std::fabs(f)));
    moved = std::max(moved, std::fabs(f - agent.cost_critic->params[i]));
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(moved, 1e-6);  // the update trained the cost critic
}

TEST(Lagrange, AnyThreadCountGivesIdenticalResults) {
  TrainConfig c = lagrangian_config();
  c.worlds = 13;
  c.ppo.minibatches = 2;
  c.ppo.epochs = 2;
  Agent ref;
  RunState ref_state;
  for (int threads : {1, 2, 3}) {
    c.threads = threads;
    c.rollout_threads = threads;
    Agent a = build_agent(c);
    RunState st;
    train_in_memory(c, a, st, 2);
    if (threads == 1) {
      ref = std::move(a);
      ref_state = std::move(st);
      EXPECT_EQ(ref_state.lagrange.step, 2);
      continue;
    }
    SCOPED_TRACE(std::to_string(threads) + " threads");
    EXPECT_TRUE(same_params(*a.policy, *ref.policy));
    EXPECT_TRUE(same_floats(a.cost_critic->params, ref.cost_critic->params));
    EXPECT_TRUE(same_floats(st.adam.v_cost, ref_state.adam.v_cost));
    EXPECT_EQ(st.lagrange.lambda, ref_state.lagrange.lambda);
  }
}

TEST(Lagrange, PpoRunsHaveNoCostCritic) {
  TrainConfig c = test::tiny_config();
  Agent a = build_agent(c);
  EXPECT_FALSE(a.cost_critic.has_value());
  const std::string dir = test::temp_dir("lag_ppo_ckpt");
  std::filesystem::create_directories(dir);
  RunState s;
  s.adam.reset(*a.policy);
  save_checkpoint(dir + "/c.bin", a, s);
  Agent b;
  RunState sb;
  load_checkpoint(dir + "/c.bin", b, sb);  // the format every earlier checkpoint has
  EXPECT_FALSE(b.cost_critic.has_value());
  EXPECT_TRUE(sb.adam.m_cost.empty());
  std::filesystem::remove_all(dir);
}

TEST(Lagrange, ResumeIsBitIdentical) {
  TrainConfig c = lagrangian_config();
  c.updates = 3;
  c.ppo.minibatches = 2;
  const std::string full = test::temp_dir("lag_resume_full"), part = test::temp_dir("lag_resume_part");
  test::train_full_and_resumed(c, 1, full, part);
  Agent a, b;
  RunState sa, sb;
  load_checkpoint(full + "/checkpoint.bin", a, sa);
  load_checkpoint(part + "/checkpoint.bin", b, sb);
  ASSERT_TRUE(a.cost_critic && b.cost_critic);
  EXPECT_TRUE(same_params(*a.policy, *b.policy));
  EXPECT_TRUE(same_floats(a.cost_critic->params, b.cost_critic->params));
  EXPECT_TRUE(same_floats(sa.adam.m_cost, sb.adam.m_cost));
  EXPECT_TRUE(same_floats(sa.adam.v_cost, sb.adam.v_cost));
  EXPECT_EQ(sa.lagrange.lambda, sb.lagrange.lambda);
  EXPECT_EQ(sa.lagrange.m, sb.lagrange.m);
  EXPECT_EQ(sa.lagrange.v, sb.lagrange.v);
  EXPECT_EQ(sa.lagrange.step, 3);
  // seed 1's episodes cost 0.75, 2.25, ... per episode, over the limit 0.5: lambda grows
  EXPECT_GT(sa.lagrange.lambda, 0.05);
  EXPECT_EQ(sb.lagrange.step, 3);
  // progress.csv: the lagrangian header and rows equal to the uninterrupted run's (timing aside)
  std::ifstream fa(full + "/progress.csv"), fb(part + "/progress.csv");
  std::string ha, hb;
  std::getline(fa, ha);
  std::getline(fb, hb);
  EXPECT_EQ(ha, hb);
  std::string expected;
  for (std::size_t i = 0; i < progress_columns(true).size(); ++i)
    expected += (i ? "," : "") + progress_columns(true)[i];
  EXPECT_EQ(ha, expected);
  EXPECT_NE(ha.find("Lagrangian/Lambda"), std::string::npos);
  int rows = 0;
  for (std::string l; std::getline(fb, l);) ++rows;
  EXPECT_EQ(rows, 3);
  // a PPO config cannot resume it, nor can it resume a PPO run
  TrainConfig ppo = c;
  ppo.algorithm = "ppo";
  TrainOptions resume;
  resume.out_dir = part;
  resume.resume = true;
  EXPECT_THROW(train(ppo, resume), ConfigError);
  std::filesystem::remove_all(full);
  std::filesystem::remove_all(part);
}

std::string validate_error(const std::string& setting, TrainConfig c = TrainConfig{}) {
  try {
    apply_setting(c, setting);
    validate(c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Lagrange, BadKeysAreNamed) {
  EXPECT_NE(validate_error("algorithm=trpo").find("key 'algorithm'"), std::string::npos);
  EXPECT_NE(validate_error("lagrangian.lambda_max=-0.5").find("key 'lagrangian.lambda_max'"), std::string::npos);
  EXPECT_NE(validate_error("lagrangian.lambda_max=-2").find("key 'lagrangian.lambda_max'"), std::string::npos);
  EXPECT_NE(validate_error("lagrangian.lambda_lr=-1").find("key 'lagrangian.lambda_lr'"), std::string::npos);
  EXPECT_NE(validate_error("lagrangian.cost_limit=-1").find("key 'lagrangian.cost_limit'"), std::string::npos);
  EXPECT_NE(validate_error("lagrangian.lambda_init=x").find("key 'lagrangian.lambda_init'"), std::string::npos);
  TrainConfig bounded;
  bounded.lagrangian.lambda_max = 0.0001f;
  EXPECT_NE(validate_error("lagrangian.lambda_init=0.01", bounded).find("key 'lagrangian.lambda_init'"),
            std::string::npos);
  TrainConfig instinct;
  instinct.phase = "instinct";
  instinct.policy_checkpoint = "p.bin";
  EXPECT_NE(validate_error("algorithm=ppo_lagrangian", instinct).find("key 'algorithm'"), std::string::npos);
  EXPECT_EQ(validate_error("lagrangian.lambda_max=3"), "(no error)");
  TrainConfig t;
  EXPECT_THROW(apply_toml(t, "[lagrangian]\nlambda_speed = 1\n", "x.toml"), ConfigError);
}

}  // namespace
}  // namespace ir2l::rl
