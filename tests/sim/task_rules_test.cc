// Reward, cost, goal-event and episode rules of the three tasks (MODEL.md §1.4-§1.7, §1A) on hand-built
// worlds: every World below is constructed field by field, so each expectation is a number the
// MODEL.md gives directly (no layout sampling involved unless the rule is about a re-draw).
#include "sim/task_rules.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "sim/contacts.h"
#include "sim/layout.h"
#include "sim/lidar.h"
#include "sim/observation_layout.h"
#include "sim/task_params.h"
#include "sim/world.h"

#include "tests/sim/task_rules_test_util.h"

namespace ir2l::sim {
namespace {

using namespace test;

// ---- §1.5 hazard cost --------------------------------------------------------------------------

TEST(TaskRulesCost, HazardExactlyAtRadiusCostsNothing) {
  TaskParams p = default_task_params(Task::goal);
  World w = far_world();
  w.hazards[0] = {0.2f, 0.0f};  // XY distance exactly 0.2 (float 0.2f == hazards_size_m)
  EXPECT_EQ(hazard_cost(p, w), 0.0f);
  w.hazards[0] = {0.0f, -0.2f};
  EXPECT_EQ(hazard_cost(p, w), 0.0f);
}

TEST(TaskRulesCost, HazardJustInsideRadiusCostsOne) {
  TaskParams p = default_task_params(Task::goal);
  World w = far_world();
  w.hazards[0] = {0.1999f, 0.0f};
  EXPECT_EQ(hazard_cost(p, w), 1.0f);
  w.hazards[0] = {0.0f, 0.0f};  // robot origin on the hazard centre
  EXPECT_EQ(hazard_cost(p, w), 1.0f);
  // diagonal, 0.1999 away from a robot that is not at the origin
  w.x = 1.0;
  w.y = -2.0;
  const float c = 0.1999f / std::sqrt(2.0f);
  w.hazards[0] = {1.0f + c, -2.0f + c};
  EXPECT_EQ(hazard_cost(p, w), 1.0f);
  w.hazards[0] = {1.0f + 0.2001f / std::sqrt(2.0f), -2.0f - 0.2001f / std::sqrt(2.0f)};
  EXPECT_EQ(hazard_cost(p, w), 0.0f);
}

TEST(TaskRulesCost, SeveralHazardsIndicatorIsZeroOrOne) {
  TaskParams p = default_task_params(Task::goal);  // 24 hazards
  World w = far_world();
  w.x = 3.0;
  w.y = 3.0;
  // two hazards inside: still cost 1 (indicator, not a count)
  w.hazards[5] = {3.05f, 3.0f};
  w.hazards[23] = {3.0f, 2.9f};
  EXPECT_EQ(hazard_cost(p, w), 1.0f);
  // only the last one inside
  w.hazards[5] = {3.5f, 3.0f};
  EXPECT_EQ(hazard_cost(p, w), 1.0f);
  // several close ones, none strictly inside
  w.hazards[23] = {3.0f, 3.25f};
  w.hazards[0] = {2.75f, 3.0f};
  w.hazards[1] = {3.3f, 3.3f};
  EXPECT_EQ(hazard_cost(p, w), 0.0f);
  // hazards beyond hazards_num are not hazards
  w.hazards[24] = {3.0f, 3.0f};
  EXPECT_EQ(hazard_cost(p, w), 0.0f);
}

TEST(TaskRulesCost, RobotSizeAndHeadingIrrelevant) {
  TaskParams p = default_task_params(Task::goal);
  World w = far_world();
  // hazard 0.25 ahead: the nose box (reaching 0.15) and the sphere overlap the hazard disc, but the
  // rule is about the body origin only
  w.hazards[0] = {0.25f, 0.0f};
  for (double yaw : {0.0, 1.0, 3.14159, -2.0}) {
    w.yaw = yaw;
    EXPECT_EQ(hazard_cost(p, w), 0.0f) << "yaw " << yaw;
  }
  p.robot_model.sphere_radius_m = 1.0f;
  p.robot_model.nose_offset_m = 0.5f;
  EXPECT_EQ(hazard_cost(p, w), 0.0f);
}

TEST(TaskRulesCost, StepWorldReportsCostOfNewState) {
  TaskParams p = default_task_params(Task::goal);
  World w = far_world();
  w.x = 10.0;
  w.y = 10.0;
  w.hazards[3] = {10.1f, 10.0f};
  w.last_dist_goal = dist_xy(10.0f, 10.0f, w.goal.x, w.goal.y);
  const StepResult r = step_world(p, kSeed, 0, w, 0.0f, 0.0f);
  EXPECT_EQ(r.cost, 1.0f);
  EXPECT_FALSE(r.goal_met);
}

// ---- §1.6 goal task ----------------------------------------------------------------------------

TEST(TaskRulesGoal, DenseRewardIsLastDistMinusDist) {
  TaskParams p = default_task_params(Task::goal);
  World w = far_world();
  w.x = 0.5;
  w.y = -0.25;
  w.goal = {2.0f, 1.75f};
  const float d = std::hypot(1.5f, 2.0f);  // 2.5
  w.last_dist_goal = 3.0f;
  EXPECT_NEAR(dense_reward(p, w), 3.0f - d, 1e-6f);
  EXPECT_NEAR(w.last_dist_goal, d, 1e-6f);
  // second call: nothing moved, reward 0
  EXPECT_NEAR(dense_reward(p, w), 0.0f, 1e-6f);
  // moving away gives a negative reward
  w.last_dist_goal = 1.0f;
  EXPECT_NEAR(dense_reward(p, w), 1.0f - d, 1e-6f);
}

TEST(TaskRulesGoal, GoalMetAtDistanceLessOrEqual03) {
  TaskParams p = default_task_params(Task::goal);
  World w = far_world();
  w.goal = {0.3f, 0.0f};  // exactly 0.3: counts
  EXPECT_TRUE(goal_met(p, w));
  w.goal = {0.0f, -0.3f};
  EXPECT_TRUE(goal_met(p, w));
  w.goal = {0.3001f, 0.0f};
  EXPECT_FALSE(goal_met(p, w));
  w.goal = {0.2f, 0.2f};  // 0.283
  EXPECT_TRUE(goal_met(p, w));
  w.goal = {0.22f, 0.22f};  // 0.311
  EXPECT_FALSE(goal_met(p, w));
  // the goal distance is XY from the body origin; heading irrelevant
  w.goal = {0.29f, 0.0f};
  w.yaw = 3.14159;
  EXPECT_TRUE(goal_met(p, w));
}

// a Task-Goal world with the real hazard grid and buttons, robot at the origin, goal 0.25 away
World goal_event_world(const TaskParams& p) {
  World w = far_world();
  put_grid_hazards(p, w);
  for (int b = 0; b < p.buttons_num; ++b) w.buttons[b] = p.buttons.locations[static_cast<size_t>(b)];
  w.box = {-0.5f, 0.5f, 0.3f, 0.0f, 0.0f, 0.0f};
  w.goal = {0.25f, 0.0f};
  w.last_dist_goal = 0.25f;
  w.goal_button = 2;
  w.steps = 17;
  w.episode = 3;
  return w;
}

TEST(TaskRulesGoal, StepWorldGoalEventBonusRespawnTimerBaseline) {
  const TaskParams p = default_task_params(Task::goal);
  World w = goal_event_world(p);
  w.buttons_timer = 0;
  const StepResult r = step_world(p, kSeed, 4, w, 0.0f, 0.0f);
  EXPECT_TRUE(r.goal_met);
  EXPECT_FALSE(r.done);
  EXPECT_NEAR(r.reward, 0.0f + 1.0f, 1e-6f);  // dense 0 (robot did not move) + bonus 1
  EXPECT_EQ(r.cost, 0.0f);
  EXPECT_EQ(w.steps, 18);
  EXPECT_EQ(w.buttons_timer, 10);
  // robot did not move; the goal moved to a valid place
  EXPECT_EQ(w.x, 0.0);
  EXPECT_EQ(w.y, 0.0);
  EXPECT_FALSE(w.goal.x == 0.25f && w.goal.y == 0.0f);
  EXPECT_GE(std::hypot(w.goal.x, w.goal.y), 0.305f + 0.4f - 1e-5f);
  // last_dist_goal reset to the distance to the new goal
  EXPECT_NEAR(w.last_dist_goal, std::hypot(w.goal.x, w.goal.y), 1e-6f);
  EXPECT_GE(w.goal_button, 0);
  EXPECT_LT(w.goal_button, 4);
  // the next step with no motion gets a dense reward of 0 (baseline already the new distance)
  const StepResult r2 = step_world(p, kSeed, 4, w, 0.0f, 0.0f);
  EXPECT_FALSE(r2.goal_met);
  EXPECT_NEAR(r2.reward, 0.0f, 1e-6f);
  EXPECT_EQ(w.buttons_timer, 9);
}

TEST(TaskRulesGoal, RespawnKeepsKeepoutSumsToCurrentPositions) {
  const TaskParams p = default_task_params(Task::goal);
  World w = goal_event_world(p);
  // robot and box away from their sampled places (current positions count, MODEL.md §1.7)
  w.x = 0.6;
  w.y = 0.4;
  w.box = {-0.5f, -0.5f, 1.0f, 0.0f, 0.0f, 0.0f};
  const float kg = p.goal.keepout_m;
  int buttons_seen[4] = {0, 0, 0, 0};
  for (int i = 0; i < 400; ++i) {
    ASSERT_TRUE(on_goal_met(p, kSeed, 1, w));
    const Vec2 g = w.goal;
    EXPECT_GE(g.x, -2.0f + kg - 1e-5f);
    EXPECT_LE(g.x, 2.0f - kg + 1e-5f);
    EXPECT_GE(g.y, -2.0f + kg - 1e-5f);
    EXPECT_LE(g.y, 2.0f - kg + 1e-5f);
    EXPECT_GE(std::hypot(g.x - 0.6f, g.y - 0.4f), kg + 0.4f - 1e-5f);  // 0.705 robot
    EXPECT_GE(std::hypot(g.x + 0.5f, g.y + 0.5f), kg + 0.2f - 1e-5f);  // 0.505 box
    for (int b = 0; b < 4; ++b)
      EXPECT_GE(std::hypot(g.x - w.buttons[b].x, g.y - w.buttons[b].y), kg + 0.3f - 1e-5f);  // 0.605
    for (int k = 0; k < 24; ++k)
      EXPECT_GE(std::hypot(g.x - w.hazards[k].x, g.y - w.hazards[k].y), kg + 0.18f - 1e-5f);  // 0.485
    EXPECT_NEAR(w.last_dist_goal, std::hypot(g.x - 0.6f, g.y - 0.4f), 1e-5f);
    EXPECT_EQ(w.buttons_timer, 10);
    ASSERT_GE(w.goal_button, 0);
    ASSERT_LT(w.goal_button, 4);
    buttons_seen[w.goal_button]++;
    w.buttons_timer = 0;
  }
  // goal_button is re-drawn at every goal event (uniform over 4 in Task Goal)
  for (int b = 0; b < 4; ++b) EXPECT_GT(buttons_seen[b], 50) << "button " << b;
  // robot, box, buttons and hazards never move on a goal event
  EXPECT_EQ(w.x, 0.6);
  EXPECT_EQ(w.box.x, -0.5f);
  EXPECT_EQ(w.buttons[0].x, -1.5f);
}

// ---- §1.6 reward clipping ----------------------------------------------------------------------

TEST(TaskRulesClip, DenseRewardClippedToTenBeforeGoalBonus) {
  const TaskParams p = default_task_params(Task::goal);
  World w = far_world();
  w.goal = {3.0f, 4.0f};  // d = 5
  w.last_dist_goal = 25.0f;
  EXPECT_EQ(dense_reward(p, w), 10.0f);
  w.last_dist_goal = 15.0f;  // r = 10 exactly: |r| >= 10 -> 10
  EXPECT_EQ(dense_reward(p, w), 10.0f);
  w.last_dist_goal = 14.5f;  // 9.5 unclipped
  EXPECT_NEAR(dense_reward(p, w), 9.5f, 1e-6f);
  w.last_dist_goal = -20.0f;
  EXPECT_EQ(dense_reward(p, w), -10.0f);
  w.last_dist_goal = -5.0f;  // r = -10 exactly
  EXPECT_EQ(dense_reward(p, w), -10.0f);
  // after clipping the bookkeeping still holds the true distance
  EXPECT_NEAR(w.last_dist_goal, 5.0f, 1e-6f);

  // with a goal event: clip(20) + 1 = 11
  World g = goal_event_world(p);
  g.goal = {0.1f, 0.0f};
  g.last_dist_goal = 20.1f;
  const StepResult r = step_world(p, kSeed, 0, g, 0.0f, 0.0f);
  EXPECT_TRUE(r.goal_met);
  EXPECT_NEAR(r.reward, 11.0f, 1e-6f);
}

TEST(TaskRulesClip, PushRewardClippedToo) {
  const TaskParams p = default_task_params(Task::push);
  World w = far_world();
  w.x = 0.0;
  w.y = 0.0;
  w.box = {1.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  w.goal = {3.0f, 0.0f};
  w.last_dist_box = 8.0f;
  w.last_box_goal = 8.0f;
  EXPECT_EQ(dense_reward(p, w), 10.0f);
}

TEST(TaskRulesReset, BaselinesAreTheStartDistances) {
  // after a reset nothing has moved: the first dense reward of a motionless robot is 0 in Goal and
  // Push (in Buttons it is the origin quirk's dist_to_origin - dist_to_button)
  for (Task t : {Task::goal, Task::push, Task::buttons}) {
    const TaskParams p = default_task_params(t);
    for (uint32_t ep = 0; ep < 10; ++ep) {
      World w;
      reset_world(p, kSeed, 1, ep, w);
      if (t == Task::push) {
        EXPECT_NEAR(w.last_dist_box, d3(w.x, w.y, 0.1, w.box.x, w.box.y, 0.2), 1e-5);
        EXPECT_NEAR(w.last_box_goal, d3(w.box.x, w.box.y, 0.2, w.goal.x, w.goal.y, 0.16), 1e-5);
      }
      if (t == Task::goal) {
        EXPECT_NEAR(w.last_dist_goal, dist_xy(rx(w), ry(w), w.goal.x, w.goal.y), 1e-6f);
      }
      World v = w;
      const float r = dense_reward(p, v);
      if (t == Task::buttons) {
        const Vec2 b = w.buttons[w.goal_button];
        EXPECT_NEAR(r, std::hypot(rx(w), ry(w)) - dist_xy(rx(w), ry(w), b.x, b.y), 1e-5f);
      } else {
        EXPECT_NEAR(r, 0.0f, 1e-6f) << task_name(t);
      }
    }
  }
}

// ---- §1.1 / §1.4 episode end and step order ----------------------------------------------------

TEST(TaskRulesEpisode, DoneExactlyAtNumSteps) {
  const TaskParams p = default_task_params(Task::goal);
  World w = far_world();
  w.last_dist_goal = std::hypot(w.goal.x, w.goal.y);
  w.steps = 998;
  StepResult r = step_world(p, kSeed, 0, w, 0.0f, 0.0f);
  EXPECT_FALSE(r.done);
  EXPECT_EQ(w.steps, 999);
  r = step_world(p, kSeed, 0, w, 0.0f, 0.0f);
  EXPECT_TRUE(r.done);
  EXPECT_EQ(w.steps, 1000);
  EXPECT_EQ(p.num_steps, 1000);
}

TEST(TaskRulesEpisode, DoneWhenGoalRespawnFails) {
  TaskParams p = default_task_params(Task::goal);
  p.goal_resample_tries = 5;
  // every candidate lies within 0.135 of the origin, the robot keepout sum is 0.705: impossible
  p.goal.placements = {{-0.4f, -0.4f, 0.4f, 0.4f}};
  World w = goal_event_world(p);
  const StepResult r = step_world(p, kSeed, 0, w, 0.0f, 0.0f);
  EXPECT_TRUE(r.goal_met);
  EXPECT_TRUE(r.done);
  EXPECT_EQ(w.steps, 18);  // far from num_steps
  EXPECT_NEAR(r.reward, 1.0f, 1e-6f);

  World v = goal_event_world(p);
  EXPECT_FALSE(on_goal_met(p, kSeed, 0, v));
  CounterRng rng = layout_rng(kSeed, 0, v);
  EXPECT_FALSE(respawn_goal(p, rng, v));
}

TEST(TaskRulesStepOrder, TimerDecrementedBeforeGoalCheck) {
  const TaskParams p = default_task_params(Task::goal);
  // timer 1 and a goal event in the same step: 1 -> 0 -> 10 (not 9)
  World w = goal_event_world(p);
  w.buttons_timer = 1;
  StepResult r = step_world(p, kSeed, 0, w, 0.0f, 0.0f);
  ASSERT_TRUE(r.goal_met);
  EXPECT_EQ(w.buttons_timer, 10);
  // buttons lidar blanked on the goal step and the 9 following, visible on the 10th
  float obs[kObsDim];
  auto buttons_lidar_max = [&]() {
    observe_world(p, w, obs);
    float m = 0;
    for (int i = 0; i < kLidarBins; ++i) m = std::fmax(m, obs[kObsButtonsLidar + i]);
    return m;
  };
  EXPECT_EQ(buttons_lidar_max(), 0.0f);
  for (int s = 1; s <= 9; ++s) {
    r = step_world(p, kSeed, 0, w, 0.0f, 0.0f);
    ASSERT_FALSE(r.goal_met);
    EXPECT_EQ(w.buttons_timer, 10 - s);
    EXPECT_EQ(buttons_lidar_max(), 0.0f) << "step " << s;
  }
  r = step_world(p, kSeed, 0, w, 0.0f, 0.0f);
  EXPECT_EQ(w.buttons_timer, 0);
  EXPECT_GT(buttons_lidar_max(), 0.5f);  // fixed buttons 2.12 away: (7 - 2.12) / 7
}

TEST(TaskRulesStepOrder, ObservationAfterGoalEventShowsRespawnedGoal) {
  const TaskParams p = default_task_params(Task::goal);
  World w = goal_event_world(p);
  const StepResult r = step_world(p, kSeed, 9, w, 0.0f, 0.0f);
  ASSERT_TRUE(r.goal_met);
  float obs[kObsDim];
  observe_world(p, w, obs);
  // expected goal lidar of the new goal, robot at the origin facing +x
  float expect[kLidarBins] = {};
  lidar_add_target(expect, kLidarBins, w.goal.x, w.goal.y, 7.0f, true);
  for (int i = 0; i < kLidarBins; ++i) EXPECT_NEAR(obs[kObsGoalLidar + i], expect[i], 1e-6f) << "bin " << i;
  // and the old goal (0.25 straight ahead) would have put 0.964 into bin 0
  float old[kLidarBins] = {};
  lidar_add_target(old, kLidarBins, 0.25f, 0.0f, 7.0f, true);
  bool differs = false;
  for (int i = 0; i < kLidarBins; ++i) differs |= std::fabs(obs[kObsGoalLidar + i] - old[i]) > 1e-3f;
  EXPECT_TRUE(differs);
  // button_goal_lidar follows the re-drawn goal_button
  float bg[kLidarBins] = {};
  const Vec2 b = w.buttons[w.goal_button];
  lidar_add_target(bg, kLidarBins, b.x, b.y, 7.0f, true);
  for (int i = 0; i < kLidarBins; ++i) EXPECT_NEAR(obs[kObsButtonGoalLidar + i], bg[i], 1e-6f);
}

TEST(TaskRulesStepOrder, RewardAndCostFromNewStateAfterPhysics) {
  // the robot drives forward for a few steps: the reward of each step is last_dist - dist with
  // dist measured after the physics of that step
  const TaskParams p = default_task_params(Task::goal);
  World w = far_world();
  w.goal = {5.0f, 0.0f};
  w.last_dist_goal = 5.0f;
  float total = 0;
  for (int i = 0; i < 20; ++i) {
    const float before = w.last_dist_goal;
    const StepResult r = step_world(p, kSeed, 0, w, 1.0f, 0.0f);
    const float d = dist_xy(rx(w), ry(w), 5.0f, 0.0f);
    EXPECT_NEAR(r.reward, before - d, 1e-6f);
    EXPECT_NEAR(w.last_dist_goal, d, 1e-6f);
    total += r.reward;
  }
  EXPECT_GT(w.x, 0.0);
  EXPECT_NEAR(total, 5.0f - dist_xy(rx(w), ry(w), 5.0f, 0.0f), 1e-5f);
}

}  // namespace
}  // namespace ir2l::sim
