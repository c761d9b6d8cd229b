// The rollout's goal count (progress.csv's Metrics/TrainGoals) is the number of goal events the env
// reported over the rollout's samples, and counting them changes nothing the rollout computes.
#include <gtest/gtest.h>

#include <cstring>

#include "rl/rollout.h"
#include "rl/rollout_observer.h"
#include "rl/trainer.h"
#include "test_util.h"

namespace ir2l::rl {
namespace {

// counts the goal events of the agent's worlds at every step
class GoalCounter : public RolloutObserver {
 public:
  double goals = 0;
  long steps = 0;
  void begin(const sim::BatchEnv&, const float*) override {}
  void step(const RolloutStepView& v) override {
    ASSERT_NE(v.out->goal_met, nullptr);
    for (int w = 0; w < v.env->num_worlds(); ++w) goals += v.out->goal_met[w];
    ++steps;
  }
  void end() override {}
};

TEST(RolloutGoals, EveryGoalEventOfTheRolloutIsCounted) {
  TrainConfig cfg = test::tiny_config();
  for (const float goal_size : {0.3f, 1.5f, 100.0f}) {  // the task's, a wide goal, one met at every step
    sim::TaskParams task = resolve_task_params(cfg);
    task.goal_size_m = goal_size;
    Agent agent = build_agent(cfg);
    RolloutBuffer buf;
    GoalCounter seen;
    const RolloutStats st = collect_rollout(cfg, task, agent, 0, buf, &seen);
    EXPECT_EQ(seen.steps, cfg.steps_per_update);
    EXPECT_EQ(st.goals, seen.goals) << "goal size " << goal_size;
    const double samples = static_cast<double>(cfg.worlds) * cfg.steps_per_update;
    if (goal_size > 10) {
      EXPECT_EQ(st.goals, samples);
    }
    if (goal_size == 1.5f) {
      EXPECT_GT(st.goals, 0.0);
    }
    // the same rollout unobserved: the same buffers
    Agent again = build_agent(cfg);
    RolloutBuffer buf2;
    const RolloutStats st2 = collect_rollout(cfg, task, again, 0, buf2);
    EXPECT_EQ(st2.goals, st.goals);
    EXPECT_EQ(std::memcmp(buf.rewards.data(), buf2.rewards.data(), buf.rewards.size() * sizeof(float)), 0);
    EXPECT_EQ(std::memcmp(buf.inputs.data(), buf2.inputs.data(), buf.inputs.size() * sizeof(float)), 0);
  }
}

}  // namespace
}  // namespace ir2l::rl
