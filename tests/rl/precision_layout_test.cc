// The `precision` and `rollout_layout` keys: a BF16 run is deterministic for any thread count, differs
// from FP32, is recorded in its checkpoint and refuses checkpoints of the other precision; the wide
// rollout collects the same number of samples as single-episode workers.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "kernels/bf16.h"
#include "kernels/simd.h"
#include "rl/checkpoint.h"
#include "rl/rollout.h"
#include "rl/trainer.h"
#include "test_util.h"
#include "tests/csv_table.h"

namespace ir2l::rl {
namespace {

using test::same_params;

TrainConfig small_bf16() {
  TrainConfig c = test::tiny_config();
  c.network.hidden_width = 40;
  c.worlds = 13;  // not a multiple of the SIMD width
  c.steps_per_update = 100;
  c.episode_steps = 100;
  c.ppo.minibatches = 2;
  c.precision = "bf16";
  return c;
}

TEST(Precision, Bf16TrainingIsIdenticalForAnyThreadCountAndDiffersFromFp32) {
  TrainConfig c = small_bf16();
  Agent ref;
  RunCounters ref_counters;
  for (int threads : {1, 2, 3, 5, 8}) {
    c.threads = threads;
    Agent a = build_agent(c);
    EXPECT_EQ(a.policy->precision(), kernels::Precision::kBf16);
    RunState st;
    const RunCounters k = train_in_memory(c, a, st, 2);
    if (threads == 1) {
      ref = std::move(a);
      ref_counters = k;
      continue;
    }
    EXPECT_TRUE(same_params(*a.policy, *ref.policy)) << threads << " threads";
    EXPECT_EQ(k.collisions, ref_counters.collisions) << threads << " threads";
  }
  c.threads = 1;
  c.precision = "fp32";
  Agent f = build_agent(c);
  RunState st;
  train_in_memory(c, f, st, 2);
  EXPECT_FALSE(same_params(*f.policy, *ref.policy));
}

TEST(Precision, CheckpointRecordsItAndOtherPrecisionsAreRefused) {
  TrainConfig c = small_bf16();
  c.updates = 1;
  const std::string dir = test::temp_dir("precision_ckpt");
  TrainOptions o;
  o.out_dir = dir;
  train(c, o);
  Agent a;
  RunState s;
  load_checkpoint(dir + "/checkpoint.bin", a, s);
  EXPECT_EQ(a.policy->precision(), kernels::Precision::kBf16);
  EXPECT_EQ(stored_precision(s.config_text, "stored"), kernels::Precision::kBf16);
  // run.json names the precision, the BF16 unit and the build's vector ISA (FP32 bits depend on it)
  const nlohmann::json run = nlohmann::json::parse(ir2l::testing::slurp(dir + "/run.json"));
  EXPECT_EQ(run.at("precision"), "bf16");
  EXPECT_EQ(run.at("bf16_path"), kernels::bf16_path_name(kernels::bf16_active_path()));
  EXPECT_EQ(run.at("simd"), kernels::simd::kIsa);
  // Phase 2 in FP32 from a BF16 policy: refused, naming the key
  TrainConfig c2 = c;
  c2.phase = "instinct";
  c2.precision = "fp32";
  c2.policy_checkpoint = dir + "/checkpoint.bin";
  try {
    build_agent(c2);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'precision'"), std::string::npos) << e.what();
  }
  // resuming in another precision: refused, naming the key
  TrainConfig c3 = c;
  c3.precision = "fp32";
  c3.updates = 2;
  o.resume = true;
  try {
    train(c3, o);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'precision'"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(Precision, UnknownPrecisionIsRejected) {
  TrainConfig c = test::tiny_config();
  EXPECT_THROW(apply_setting(c, "precision=fp16"), ConfigError);
  EXPECT_NO_THROW(apply_setting(c, "precision=bf16"));
  EXPECT_EQ(tower_precision(c), kernels::Precision::kBf16);
  EXPECT_EQ(stored_precision("seed = 3\n", "old"), kernels::Precision::kFp32);  // written before the key
}

TEST(RolloutLayout, WideCollectsOneEpisodePerWorker) {
  TrainConfig c = test::tiny_config();
  c.worlds = 3;
  c.episode_steps = 50;
  c.steps_per_update = 200;  // 4 episodes per worker in the paper layout
  c.rollout_layout = "wide";
  validate(c);
  const sim::TaskParams task = resolve_task_params(c);
  const RolloutShape s = rollout_shape(c, task.num_steps);
  EXPECT_EQ(s.worlds, 12);
  EXPECT_EQ(s.steps, 50);
  Agent a = build_agent(c);
  RolloutBuffer buf;
  const RolloutStats st = collect_rollout(c, task, a, 0, buf);
  EXPECT_EQ(buf.N, 12);
  EXPECT_EQ(buf.T, 50);
  EXPECT_EQ(buf.samples(), 600u);
  EXPECT_EQ(st.episodes, 12);  // every worker finished its one episode
  for (int w = 0; w < 12; ++w) EXPECT_EQ(buf.masks[static_cast<std::size_t>(50) * 12 + w], 0.0f);
  // the paper layout: the same number of samples and episodes
  c.rollout_layout = "paper";
  RolloutBuffer pbuf;
  Agent b = build_agent(c);
  const RolloutStats pst = collect_rollout(c, task, b, 0, pbuf);
  EXPECT_EQ(pbuf.samples(), buf.samples());
  EXPECT_EQ(pst.episodes, st.episodes);
}

TEST(RolloutLayout, WideNeedsWholeEpisodes) {
  TrainConfig c = test::tiny_config();
  c.episode_steps = 60;
  c.steps_per_update = 100;
  c.rollout_layout = "wide";
  try {
    validate(c);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'rollout_layout'"), std::string::npos) << e.what();
  }
}

TEST(RolloutLayout, WideTrainingRunsAndIsThreadIndependent) {
  TrainConfig c = test::tiny_config();
  c.worlds = 2;
  c.episode_steps = 50;
  c.steps_per_update = 150;
  c.rollout_layout = "wide";
  Agent agents[2];
  for (int k = 0; k < 2; ++k) {
    c.threads = 1 + 2 * k;
    agents[k] = build_agent(c);
    RunState st;
    train_in_memory(c, agents[k], st, 2);
  }
  EXPECT_TRUE(same_params(*agents[0].policy, *agents[1].policy));
}

}  // namespace
}  // namespace ir2l::rl
