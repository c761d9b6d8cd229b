// Deterministic evaluation (rl/evaluate.h) against a plain loop over the same worlds: the instinct's
// action input "current" (the default, the authors' EvalActorCritic) and "lagged" (the previous
// step's policy mean, 0 at the first step, as the training rollout composes), the goal events per
// episode, and the same figures for any thread count.
#include "rl/evaluate.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "common/aligned.h"
#include "common/philox.h"
#include "rl/agent_actor.h"
#include "rl/composition.h"
#include "rl/trainer.h"
#include "sim/batch_env.h"
#include "sim/observation_layout.h"
#include "test_util.h"

namespace ir2l::rl {
namespace {

constexpr std::uint64_t kEvalSeed = 77;

// a policy + instinct agent with fresh random towers and observation statistics that are not the
// identity (so that the normalization takes part)
Agent agent_with_instinct(const TrainConfig& cfg, const sim::TaskParams& task) {
  Agent a = build_agent(cfg);
  a.instinct.emplace(
      TowerShape{sim::kObsDim + kActionDim, kInstinctOutDim, cfg.network.hidden_layers, cfg.network.hidden_width},
      0.7f);
  a.instinct->init(12345, 1);
  sim::BatchEnv env(task, 16, 999, {1, sim::StepMode::fast});
  AlignedVector<float> obs(sim::kObsDim * static_cast<std::size_t>(env.stride()));
  env.reset(obs.data());
  a.obs_rms.update(obs.data(), env.stride(), 16);
  return a;
}

// What evaluate() should compute, one world at a time: x = normalized s, a_P = policy mean,
// o = instinct mean on s ⊕ (a_P, or the previous step's a_P with 0 at the first step),
// a_F = m·a_P + (1 − m)·a_I; sums of r, h, m over each world's first episode; goal events counted
// from the goal's re-spawns (Goal, Push: the goal moves), independently of the env's goal flag.
EvalResult hand_rolled(const TrainConfig& cfg, const sim::TaskParams& task, const Agent& agent, int N, bool lagged) {
  sim::BatchEnv env(task, N, kEvalSeed, {1, sim::StepMode::fast});
  const auto stride = static_cast<std::size_t>(env.stride());
  const auto uN = static_cast<std::size_t>(N);
  AlignedVector<float> raw(sim::kObsDim * stride), X(sim::kObsDim * stride), act(2 * stride), reward(stride),
      cost(stride);
  std::vector<std::uint8_t> done(stride);
  std::vector<float> prev(2 * uN, 0.0f);
  EvalResult r;
  r.returns.assign(uN, 0);
  r.costs.assign(uN, 0);
  r.lengths.assign(uN, 0);
  r.modulation.assign(uN, 0);
  r.goals.assign(uN, 0);
  std::vector<std::uint8_t> finished(uN, 0);
  env.reset(raw.data());
  int left = N;
  while (left > 0) {
    agent.obs_rms.normalize(raw.data(), static_cast<int>(stride), N, X.data(), static_cast<int>(stride),
                            cfg.normalize.obs_clip);
    std::vector<float> m(uN);
    for (std::size_t w = 0; w < uN; ++w) {
      float x[sim::kObsDim + kActionDim], a_p[2], o[3];
      for (std::size_t f = 0; f < sim::kObsDim; ++f) x[f] = X[f * stride + w];
      agent.policy->actor_mean(x, 1, 1, a_p, 1);
      x[sim::kObsDim] = lagged ? prev[w] : a_p[0];
      x[sim::kObsDim + 1] = lagged ? prev[uN + w] : a_p[1];
      agent.instinct->actor_mean(x, 1, 1, o, 1);
      m[w] = modulation(o[2], cfg.instinct.clip_modulation);
      act[w] = m[w] * a_p[0] + (1.0f - m[w]) * o[0];
      act[stride + w] = m[w] * a_p[1] + (1.0f - m[w]) * o[1];
      prev[w] = a_p[0];
      prev[uN + w] = a_p[1];
    }
    const float* goal_x = env.state().goal_x.data();
    const float* goal_y = env.state().goal_y.data();
    const std::vector<float> gx(goal_x, goal_x + N), gy(goal_y, goal_y + N);
    env.step(act.data(), {raw.data(), reward.data(), cost.data(), done.data(), nullptr, nullptr});
    for (std::size_t w = 0; w < uN; ++w) {
      if (finished[w]) continue;
      r.returns[w] += reward[w];
      r.costs[w] += cost[w];
      r.lengths[w] += 1;
      r.modulation[w] += m[w];
      if (done[w]) {
        finished[w] = 1;
        --left;
      } else if (goal_x[w] != gx[w] || goal_y[w] != gy[w]) {
        r.goals[w] += 1;
      }
    }
  }
  for (std::size_t w = 0; w < uN; ++w) r.modulation[w] /= r.lengths[w];
  return r;
}

void expect_same(const EvalResult& a, const EvalResult& b, const char* what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(a.returns, b.returns);
  EXPECT_EQ(a.costs, b.costs);
  EXPECT_EQ(a.lengths, b.lengths);
  EXPECT_EQ(a.modulation, b.modulation);
  EXPECT_EQ(a.goals, b.goals);
}

struct EvalCase {
  TrainConfig cfg;
  sim::TaskParams task;
  Agent agent;
};

// Task Goal with a goal 1.2 m wide, so that a random agent meets it within 200 steps
EvalCase wide_goal(sim::Task t) {
  EvalCase s;
  s.cfg = test::tiny_config();
  s.cfg.task = sim::task_name(t);
  s.task = resolve_task_params(s.cfg);
  s.task.goal_size_m = 1.2f;
  s.agent = agent_with_instinct(s.cfg, s.task);
  return s;
}

TEST(Evaluate, CurrentIsTheDefaultAndTheHandRolledLoop) {
  EvalCase s = wide_goal(sim::Task::goal);
  ASSERT_EQ(s.cfg.eval_instinct_input, "current");
  const EvalResult def = evaluate(s.cfg, s.task, s.agent, 6, kEvalSeed);
  expect_same(def, hand_rolled(s.cfg, s.task, s.agent, 6, false), "default vs hand");
  s.cfg.eval_instinct_input = "current";
  expect_same(evaluate(s.cfg, s.task, s.agent, 6, kEvalSeed), def, "current vs default");
  double goals = 0;
  for (double g : def.goals) goals += g;
  EXPECT_GT(goals, 0) << "the test needs goal events";
}

TEST(Evaluate, LaggedIsTheHandRolledLoopWithThePreviousAction) {
  for (sim::Task t : {sim::Task::goal, sim::Task::push}) {
    EvalCase s = wide_goal(t);
    s.cfg.eval_instinct_input = "lagged";
    ASSERT_TRUE(s.cfg.eval_lagged_instinct());
    const EvalResult lag = evaluate(s.cfg, s.task, s.agent, 6, kEvalSeed);
    expect_same(lag, hand_rolled(s.cfg, s.task, s.agent, 6, true), sim::task_name(t));
    s.cfg.eval_instinct_input = "current";
    EXPECT_NE(evaluate(s.cfg, s.task, s.agent, 6, kEvalSeed).modulation, lag.modulation) << "the input matters";
  }
}

TEST(Evaluate, GoalEventsAreCountedPerEpisode) {
  EvalCase s = wide_goal(sim::Task::goal);
  const EvalResult r = evaluate(s.cfg, s.task, s.agent, 6, kEvalSeed);
  ASSERT_EQ(r.goals.size(), 6u);
  double sum = 0;
  int hit = 0;
  for (double g : r.goals) {
    sum += g;
    hit += g > 0;
  }
  EXPECT_DOUBLE_EQ(r.mean_goals(), sum / 6);
  EXPECT_DOUBLE_EQ(r.goal_fraction(), hit / 6.0);
  // the default goal (0.3 m) is met less often than a 1.2 m one
  s.task.goal_size_m = 0.3f;
  EXPECT_LT(evaluate(s.cfg, s.task, s.agent, 6, kEvalSeed).mean_goals(), r.mean_goals());
}

// more worlds than kSerialWorlds, so that threads step and infer
TEST(Evaluate, SameFiguresForAnyThreadCount) {
  for (const char* input : {"current", "lagged"}) {
    EvalCase s = wide_goal(sim::Task::buttons);
    s.cfg.eval_instinct_input = input;
    s.cfg.threads = 1;
    const EvalResult one = evaluate(s.cfg, s.task, s.agent, kSerialWorlds + 16, kEvalSeed);
    s.cfg.threads = 2;
    expect_same(evaluate(s.cfg, s.task, s.agent, kSerialWorlds + 16, kEvalSeed), one, input);
  }
}

TEST(Evaluate, InstinctInputIsAConfigKey) {
  TrainConfig c;
  apply_setting(c, "eval_instinct_input=lagged");
  EXPECT_TRUE(c.eval_lagged_instinct());
  EXPECT_THROW(apply_setting(c, "eval_instinct_input=previous"), ConfigError);
}

}  // namespace
}  // namespace ir2l::rl
