// Training end to end: PPO learns Task Goal without hazards; resume is bit-identical; 1 and 2
// threads give identical parameters.
#include "rl/trainer.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rl/checkpoint.h"
#include "rl/composition.h"
#include "rl/job_pool.h"
#include "rl/stop_request.h"
#include "sim/observation_layout.h"
#include "test_util.h"

namespace ir2l::rl {
namespace {

using test::same_params;

// one column of a progress.csv by name
std::vector<double> column_of(const std::string& path, const std::string& name) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::stringstream head(line);
  int at = -1, i = 0;
  for (std::string c; std::getline(head, c, ','); ++i)
    if (c == name) at = i;
  std::vector<double> out;
  if (at < 0) return out;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    for (int j = 0; j <= at; ++j) std::getline(row, cell, ',');
    out.push_back(std::stod(cell));
  }
  return out;
}

TEST(Trainer, PpoLearnsTaskGoalWithoutHazards) {
  TrainConfig c;
  c.hazards_num = 0;
  c.network.hidden_width = 64;
  c.worlds = 16;
  c.steps_per_update = 1000;
  c.updates = 25;
  c.eval_episodes = 0;
  c.final_eval_episodes = 16;
  c.status_every = 0;
  const std::string dir = test::temp_dir("learn_goal");
  TrainOptions opt;
  opt.out_dir = dir;
  const auto t0 = std::chrono::steady_clock::now();
  const TrainResult r = train(c, opt);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double before = -0.0;  // a random policy's expected goal reward is about 0 or below
  std::printf("Task Goal, no hazards: final evaluation mean return %.3f (median %.3f) after %d updates, %.1f s\n",
              r.final_eval.mean_return(), quantile(r.final_eval.returns, 0.5), c.updates, s);
  EXPECT_GT(r.final_eval.mean_return(), before + 5.0);  // > 5 goals' worth of reward per episode
  EXPECT_EQ(r.counters.collisions, 0.0);
  // the training rollouts reach the goal more often as the policy learns (16 episodes per update)
  const std::vector<double> goals = column_of(dir + "/progress.csv", "Metrics/TrainGoals");
  ASSERT_EQ(goals.size(), static_cast<std::size_t>(c.updates));
  std::printf("goals in the training rollout: %.0f in update 1, %.0f in update %d\n", goals.front(), goals.back(),
              c.updates);
  EXPECT_GT(goals.back(), 3.0 * c.worlds);
  EXPECT_LT(goals.front(), goals.back());
  std::filesystem::remove_all(dir);
}

TEST(Trainer, ResumeIsBitIdentical) {
  TrainConfig c = test::tiny_config();
  c.updates = 3;
  c.ppo.minibatches = 2;
  const std::string full = test::temp_dir("resume_full"), part = test::temp_dir("resume_part");
  test::train_full_and_resumed(c, 1, full, part);  // interrupted after 1 update, then resumed to 3
  Agent a, b;
  RunState sa, sb;
  load_checkpoint(full + "/checkpoint.bin", a, sa);
  load_checkpoint(part + "/checkpoint.bin", b, sb);
  EXPECT_TRUE(same_params(*a.policy, *b.policy));
  EXPECT_EQ(sa.adam.step, sb.adam.step);
  EXPECT_EQ(std::memcmp(sa.adam.v_actor.data(), sb.adam.v_actor.data(), sa.adam.v_actor.size() * 4), 0);
  EXPECT_EQ(a.obs_rms.mean(), b.obs_rms.mean());
  EXPECT_EQ(a.ret_rms.var(), b.ret_rms.var());
  EXPECT_EQ(sa.counters.collisions, sb.counters.collisions);
  // progress.csv has one header and 3 rows
  std::ifstream in(part + "/progress.csv");
  int lines = 0;
  for (std::string l; std::getline(in, l);) ++lines;
  EXPECT_EQ(lines, 4);
  std::filesystem::remove_all(full);
  std::filesystem::remove_all(part);
}

// resumes the stopped run in `part` to its end: the figures of the uninterrupted run `whole`
void expect_resumed_to(const TrainConfig& c, const std::string& part, const TrainResult& whole) {
  TrainOptions o;
  o.out_dir = part;
  o.resume = true;
  const TrainResult rest = train(c, o);
  EXPECT_FALSE(rest.stopped);
  EXPECT_EQ(rest.final_eval.returns, whole.final_eval.returns);
  EXPECT_EQ(rest.final_eval.costs, whole.final_eval.costs);
  EXPECT_EQ(rest.counters.collisions, whole.counters.collisions);
}

TEST(Trainer, StoppedAtTheTimeLimitResumesToTheSameRun) {
  TrainConfig c = test::tiny_config();
  c.updates = 3;
  const std::string full = test::temp_dir("limit_full"), part = test::temp_dir("limit_part");
  TrainOptions o1;
  o1.out_dir = full;
  const TrainResult whole = train(c, o1);
  EXPECT_FALSE(whole.stopped);
  // a limit already past: the first update is the last, with its checkpoint, and no final evaluation
  TrainOptions o2;
  o2.out_dir = part;
  o2.deadline = std::chrono::steady_clock::now();
  const TrainResult first = train(c, o2);
  EXPECT_TRUE(first.stopped);
  EXPECT_EQ(first.counters.update, 1);
  EXPECT_TRUE(first.final_eval.returns.empty());
  EXPECT_TRUE(std::filesystem::exists(part + "/checkpoint.bin"));
  EXPECT_FALSE(std::filesystem::exists(part + "/final_eval.json"));
  o2.resume = true;  // the same limit: stops again, after update 2
  const TrainResult second = train(c, o2);
  EXPECT_TRUE(second.stopped);
  EXPECT_EQ(second.counters.update, 2);
  expect_resumed_to(c, part, whole);
  Agent a, b;
  RunState sa, sb;
  load_checkpoint(full + "/checkpoint.bin", a, sa);
  load_checkpoint(part + "/checkpoint.bin", b, sb);
  EXPECT_TRUE(same_params(*a.policy, *b.policy));
  std::filesystem::remove_all(full);
  std::filesystem::remove_all(part);
}

// asks for a stop (as Ctrl-C does, apps/interrupt.h) when update `at` is done
class StopAt : public TrainObserver {
 public:
  explicit StopAt(int at) : at_(at) {}
  void start(const std::string&, int) override {}
  RolloutObserver* rollout_observer(int) override { return nullptr; }
  void update_done(int update, const std::vector<double>&) override {
    if (update == at_) request_stop();
  }

 private:
  int at_;
};

TEST(Trainer, AStopRequestEndsTheRunAfterItsUpdateAndResumesToTheSameRun) {
  struct Clear {
    ~Clear() { clear_stop_request(); }  // whatever happens below, the other tests run without it
  } clear;
  TrainConfig c = test::tiny_config();
  c.updates = 3;
  const std::string full = test::temp_dir("stop_full"), part = test::temp_dir("stop_part");
  TrainOptions o1;
  o1.out_dir = full;
  const TrainResult whole = train(c, o1);
  StopAt stop_at_2(2);
  TrainOptions o2;
  o2.out_dir = part;
  o2.observer = &stop_at_2;
  const TrainResult first = train(c, o2);
  EXPECT_TRUE(stop_requested());
  EXPECT_TRUE(first.stopped);
  EXPECT_EQ(first.counters.update, 2);
  EXPECT_TRUE(std::filesystem::exists(part + "/checkpoint.bin"));
  EXPECT_FALSE(std::filesystem::exists(part + "/final_eval.json"));
  // while the request stands, the job pool starts no run
  const std::string other = test::temp_dir("stop_other");
  std::filesystem::remove_all(other);
  EXPECT_FALSE(train_or_resume(c, other, "other", "test"));
  EXPECT_FALSE(std::filesystem::exists(other));
  clear_stop_request();
  expect_resumed_to(c, part, whole);
  std::filesystem::remove_all(full);
  std::filesystem::remove_all(part);
}

TEST(Trainer, AStoppedRunContinuesInAnotherFolder) {
  // a Phase-2 run stopped part-way, its folder and its frozen policy's file moved (another machine):
  // the resume reads the frozen networks from the checkpoint, so the new paths change nothing
  namespace fs = std::filesystem;
  const std::string p1 = test::temp_dir("moved_p1"), whole = test::temp_dir("moved_whole"),
                    part = test::temp_dir("moved_part"), p1b = test::temp_dir("moved_p1b"),
                    partb = test::temp_dir("moved_partb");
  TrainConfig c2 = test::phase2_on_a_trained_policy(p1);
  c2.updates = 3;
  TrainOptions o;
  o.out_dir = whole;
  const TrainResult w = train(c2, o);
  TrainOptions stop;
  stop.out_dir = part;
  stop.deadline = std::chrono::steady_clock::now();
  ASSERT_TRUE(train(c2, stop).stopped);
  fs::rename(p1, p1b);
  fs::rename(part, partb);
  c2.policy_checkpoint = p1b + "/checkpoint.bin";
  TrainOptions resume;
  resume.out_dir = partb;
  resume.resume = true;
  const TrainResult r = train(c2, resume);
  EXPECT_EQ(r.final_eval.returns, w.final_eval.returns);
  EXPECT_EQ(r.counters.collisions, w.counters.collisions);
  // a key that changes the run still does
  c2.instinct.reward.hazard_punishment += 1;
  c2.updates = 4;
  try {
    train(c2, resume);
    ADD_FAILURE() << "a changed key was resumed";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("hazard_punishment"), std::string::npos) << e.what();
  }
  for (const auto& d : {p1b, whole, partb}) fs::remove_all(d);
}

TEST(Trainer, OneAndTwoThreadsGiveIdenticalResults) {
  TrainConfig c = test::tiny_config();
  c.network.hidden_width = 40;
  c.worlds = 40;  // more than one SIMD block, so both threads step worlds
  c.steps_per_update = 100;
  c.ppo.minibatches = 2;
  RunCounters counters[2];
  Agent agents[2];
  for (int k = 0; k < 2; ++k) {
    c.threads = k + 1;
    agents[k] = build_agent(c);
    RunState st;
    counters[k] = train_in_memory(c, agents[k], st, 2);
  }
  EXPECT_TRUE(same_params(*agents[0].policy, *agents[1].policy));
  EXPECT_EQ(agents[0].obs_rms.var(), agents[1].obs_rms.var());
  EXPECT_EQ(counters[0].collisions, counters[1].collisions);
}

// thread counts 1, 2, 3, 5, 8 (training and rollout threads) at 13 worlds, not a multiple of the
// SIMD width: the same parameters, statistics and counters after two updates of a tiny run (two
// minibatches and two epochs, so the shuffle, the gather and the chunk sums run too)
TEST(Trainer, AnyThreadCountGivesIdenticalResults) {
  TrainConfig c = test::tiny_config();
  c.network.hidden_width = 24;
  c.worlds = 13;
  c.steps_per_update = 40;
  c.ppo.minibatches = 2;
  c.ppo.epochs = 2;
  Agent ref;
  RunCounters ref_counters;
  RunState ref_state;
  for (int threads : {1, 2, 3, 5, 8}) {
    c.threads = threads;
    c.rollout_threads = threads;
    Agent a = build_agent(c);
    RunState st;
    const RunCounters k = train_in_memory(c, a, st, 2);
    if (threads == 1) {
      ref = std::move(a);
      ref_counters = k;
      ref_state = std::move(st);
      continue;
    }
    SCOPED_TRACE(std::to_string(threads) + " threads");
    EXPECT_TRUE(same_params(*a.policy, *ref.policy));
    EXPECT_EQ(std::memcmp(st.adam.v_critic.data(), ref_state.adam.v_critic.data(), st.adam.v_critic.size() * 4), 0);
    EXPECT_EQ(a.obs_rms.var(), ref.obs_rms.var());
    EXPECT_EQ(a.ret_rms.var(), ref.ret_rms.var());
    EXPECT_EQ(k.collisions, ref_counters.collisions);
    EXPECT_EQ(k.samples, ref_counters.samples);
  }
}

// rollout_threads moves the step's towers (policy actor, instinct actor) onto threads of their own at
// small batches; the results must not change (Phase 2 and an IR²L transfer, 24 worlds)
TEST(Trainer, RolloutThreadsDoNotChangeResults) {
  for (const char* phase : {"instinct", "policy"}) {
    TrainConfig c = test::tiny_config();
    c.phase = phase;
    c.network.hidden_width = 40;
    c.worlds = 24;
    c.steps_per_update = 60;
    c.threads = 2;
    Agent agents[2];
    RunCounters counters[2];
    for (int k = 0; k < 2; ++k) {
      c.rollout_threads = 2 * k;  // 0 (auto: serial at 24 worlds), 2
      agents[k] = build_agent(c);
      if (!c.trains_instinct()) {
        TowerShape shape = agents[k].policy->shape();
        shape.input = sim::kObsDim + kActionDim;
        shape.output = kInstinctOutDim;
        agents[k].instinct.emplace(shape, 0.7f);
        agents[k].instinct->init(7, 1);
      }
      RunState st;
      counters[k] = train_in_memory(c, agents[k], st, 2);
    }
    SCOPED_TRACE(phase);
    EXPECT_TRUE(same_params(*agents[0].policy, *agents[1].policy));
    EXPECT_TRUE(same_params(*agents[0].instinct, *agents[1].instinct));
    EXPECT_EQ(counters[0].collisions, counters[1].collisions);
  }
}

TEST(Trainer, InstinctPhaseAndTransferRun) {
  const std::string p1 = test::temp_dir("chain_p1"), p2 = test::temp_dir("chain_p2"), p3 = test::temp_dir("chain_p3");
  const TrainConfig c2 = test::phase2_on_a_trained_policy(p1);
  TrainOptions o;
  o.out_dir = p2;
  train(c2, o);
  TrainConfig c3 = test::tiny_config();
  c3.updates = 1;
  c3.task = "buttons";
  c3.hazard_penalty = 1;
  c3.instinct_checkpoint = p2 + "/checkpoint.bin";
  o.out_dir = p3;
  const TrainResult r = train(c3, o);
  EXPECT_EQ(r.final_eval.returns.size(), 2u);
  Agent a;
  RunState s;
  load_checkpoint(p3 + "/checkpoint.bin", a, s);
  ASSERT_TRUE(a.instinct.has_value());
  // the frozen instinct is unchanged by the transfer
  Agent b;
  RunState sb;
  load_checkpoint(p2 + "/checkpoint.bin", b, sb);
  EXPECT_TRUE(same_params(*a.instinct, *b.instinct));
  for (const auto& d : {p1, p2, p3}) std::filesystem::remove_all(d);
}

}  // namespace
}  // namespace ir2l::rl
