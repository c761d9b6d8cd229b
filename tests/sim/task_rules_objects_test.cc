// The rules of the objects of Buttons and Push (MODEL.md §1.6) and the baselines after a reset, on
// hand-built worlds (see task_rules_test.cc). Reward, cost, goal-event and episode rules of the three tasks (MODEL.md
// §1.4-§1.7, §1A) on hand-built worlds: every World below is constructed field by field, so each expectation is a
// number the MODEL.md gives directly (no layout sampling involved unless the rule is about a re-draw).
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

// ---- §1.6 buttons task -------------------------------------------------------------------------

World buttons_world() {
  World w = far_world();
  w.buttons[0] = {1.0f, 1.0f};
  w.buttons[1] = {-1.0f, 1.0f};
  w.buttons[2] = {-1.0f, -1.0f};
  w.buttons[3] = {1.0f, -1.0f};
  w.goal = {2.0f, 2.0f};
  return w;
}

TEST(TaskRulesButtons, DenseRewardUsesCorrectButtonDistance) {
  const TaskParams p = default_task_params(Task::buttons);
  World w = buttons_world();
  w.x = 0.5;
  w.y = -0.5;
  w.goal_button = 2;  // (-1, -1): distance sqrt(1.5^2 + 0.5^2)
  const float d = std::hypot(1.5f, 0.5f);
  w.last_dist_goal = 2.0f;
  EXPECT_NEAR(dense_reward(p, w), 2.0f - d, 1e-6f);
  EXPECT_NEAR(w.last_dist_goal, d, 1e-6f);
  // the goal cylinder and the origin do not enter the reward
  w.goal_button = 3;  // (1, -1): distance sqrt(0.5^2 + 0.5^2)
  const float d3b = std::hypot(0.5f, 0.5f);
  w.last_dist_goal = 1.0f;
  EXPECT_NEAR(dense_reward(p, w), 1.0f - d3b, 1e-6f);
}

TEST(TaskRulesButtons, OriginQuirkBaselineAfterReset) {
  const TaskParams p = default_task_params(Task::buttons);
  for (uint32_t ep = 0; ep < 20; ++ep) {
    World w;
    reset_world(p, kSeed, 2, ep, w);
    EXPECT_NEAR(w.last_dist_goal, std::hypot(rx(w), ry(w)), 1e-6f) << "episode " << ep;
  }
  TaskParams q = p;
  q.quirks.button_origin_baseline = false;
  for (uint32_t ep = 0; ep < 20; ++ep) {
    World w;
    reset_world(q, kSeed, 2, ep, w);
    const Vec2 b = w.buttons[w.goal_button];
    EXPECT_NEAR(w.last_dist_goal, std::hypot(rx(w) - b.x, ry(w) - b.y), 1e-6f) << "episode " << ep;
  }
}

TEST(TaskRulesButtons, OriginQuirkBaselineAfterPress) {
  const TaskParams p = default_task_params(Task::buttons);
  World w = buttons_world();
  w.x = 0.7995;  // sphere 0.2005 from button 0 at (1, 1): within the contact slop
  w.y = 1.0;
  w.yaw = 3.14159265;  // facing away: only the sphere touches
  w.goal_button = 0;
  w.last_dist_goal = 0.2005f;
  const StepResult r = step_world(p, kSeed, 0, w, 0.0f, 0.0f);
  ASSERT_TRUE(r.goal_met);
  EXPECT_EQ(w.buttons_timer, 10);
  // quirk: baseline = distance robot -> origin, not to the new button
  EXPECT_NEAR(w.last_dist_goal, std::hypot(rx(w), ry(w)), 1e-6f);
  // hence the spurious term of the next step: dist_to_origin - dist_to_new_button
  const Vec2 b = w.buttons[w.goal_button];
  const float expect = std::hypot(rx(w), ry(w)) - std::hypot(rx(w) - b.x, ry(w) - b.y);
  World next = w;
  EXPECT_NEAR(dense_reward(p, next), expect, 1e-5f);

  TaskParams q = p;
  q.quirks.button_origin_baseline = false;
  World v = buttons_world();
  v.x = 0.7995;
  v.y = 1.0;
  v.yaw = 3.14159265;
  v.goal_button = 0;
  ASSERT_TRUE(on_goal_met(q, kSeed, 0, v));
  const Vec2 c = v.buttons[v.goal_button];
  EXPECT_NEAR(v.last_dist_goal, std::hypot(rx(v) - c.x, ry(v) - c.y), 1e-6f);
}

TEST(TaskRulesButtons, PressIsTouchingTheCorrectButtonOnly) {
  const TaskParams p = default_task_params(Task::buttons);
  World w = buttons_world();
  // sphere contact with button 0 (gap 0.0005 < slop)
  w.x = 0.7995;
  w.y = 1.0;
  w.yaw = 3.14159265;
  for (int gb = 0; gb < 4; ++gb) {
    w.goal_button = gb;
    EXPECT_EQ(goal_met(p, w), gb == 0) << "goal_button " << gb;
  }
  // nose contact with button 1 at (-1, 1): robot faces +x toward it, nose face at x + 0.15
  w.x = -1.0 - 0.1 - 0.15 - 0.0005;
  w.yaw = 0.0;
  const RobotBody body{rx(w), ry(w), 0.0f, 0.0f, 0.0f, 0.0f};
  ASSERT_TRUE(robot_touches_button(p.robot_model, body, w.buttons[1], p.buttons_size_m));
  for (int gb = 0; gb < 4; ++gb) {
    w.goal_button = gb;
    EXPECT_EQ(goal_met(p, w), gb == 1) << "goal_button " << gb;
  }
  // same place, facing away: the sphere (0.2505 > 0.201) does not reach
  w.yaw = 3.14159265;
  w.goal_button = 1;
  EXPECT_FALSE(goal_met(p, w));
  // far from every button: no press
  w.x = 0.0;
  w.y = 0.0;
  for (int gb = 0; gb < 4; ++gb) {
    w.goal_button = gb;
    EXPECT_FALSE(goal_met(p, w));
  }
}

TEST(TaskRulesButtons, WrongButtonTouchGivesNoEventInStepWorld) {
  const TaskParams p = default_task_params(Task::buttons);
  World w = buttons_world();
  w.x = 0.7995;
  w.y = 1.0;
  w.yaw = 3.14159265;
  w.goal_button = 2;
  w.last_dist_goal = std::hypot(0.7995f + 1.0f, 2.0f);
  const StepResult r = step_world(p, kSeed, 0, w, 0.0f, 0.0f);
  EXPECT_FALSE(r.goal_met);
  EXPECT_EQ(w.goal_button, 2);
  EXPECT_EQ(w.buttons_timer, 0);
  EXPECT_LT(r.reward, 0.5f);
}

TEST(TaskRulesButtons, NextCorrectButtonUniformOverAllButtonsMayRepeat) {
  const TaskParams p = default_task_params(Task::buttons);
  World w = buttons_world();
  w.goal_button = 0;
  constexpr int kN = 8000;
  int counts[4] = {0, 0, 0, 0};
  int repeats = 0;
  for (int i = 0; i < kN; ++i) {
    const int prev = w.goal_button;
    ASSERT_TRUE(on_goal_met(p, kSeed, 7, w));
    ASSERT_GE(w.goal_button, 0);
    ASSERT_LT(w.goal_button, 4);
    counts[w.goal_button]++;
    repeats += (w.goal_button == prev);
  }
  // sd of a count: sqrt(8000 * 1/4 * 3/4) = 38.7; 5 sd = 194
  for (int b = 0; b < 4; ++b) EXPECT_NEAR(counts[b], kN / 4, 194) << "button " << b;
  EXPECT_NEAR(repeats, kN / 4, 194);
}

TEST(TaskRulesButtons, NoRepeatQuirkOffNeverRepeats) {
  TaskParams p = default_task_params(Task::buttons);
  p.quirks.button_may_repeat = false;
  World w = buttons_world();
  w.goal_button = 0;
  constexpr int kN = 6000;
  int counts[4] = {0, 0, 0, 0};
  for (int i = 0; i < kN; ++i) {
    const int prev = w.goal_button;
    ASSERT_TRUE(on_goal_met(p, kSeed, 7, w));
    ASSERT_NE(w.goal_button, prev) << "draw " << i;
    counts[w.goal_button]++;
  }
  for (int b = 0; b < 4; ++b) EXPECT_NEAR(counts[b], kN / 4, 200) << "button " << b;
}

TEST(TaskRulesButtons, PressMovesNothing) {
  const TaskParams p = default_task_params(Task::buttons);
  World w = buttons_world();
  w.x = 0.7995;
  w.y = 1.0;
  w.yaw = 3.14159265;
  w.goal_button = 0;
  const World before = w;
  const StepResult r = step_world(p, kSeed, 0, w, 0.0f, 0.0f);
  ASSERT_TRUE(r.goal_met);
  // last_dist_goal was 0: dense = 0 - 0.2005, plus the bonus
  EXPECT_NEAR(r.reward, 1.0f - 0.2005f, 1e-5f);
  // the goal cylinder, the buttons and the box stay where they were
  EXPECT_EQ(w.goal.x, before.goal.x);
  EXPECT_EQ(w.goal.y, before.goal.y);
  for (int b = 0; b < 4; ++b) {
    EXPECT_EQ(w.buttons[b].x, before.buttons[b].x);
    EXPECT_EQ(w.buttons[b].y, before.buttons[b].y);
  }
  EXPECT_EQ(w.box.x, before.box.x);
}

TEST(TaskRulesButtons, StillTouchingCollectsAgainWhenButtonRepeats) {
  // robot resting against button 0, which is correct: a press; if the re-drawn correct button is
  // button 0 again (p = 1/4) the next step is a press too, else not (over 400 worlds)
  const TaskParams p = default_task_params(Task::buttons);
  constexpr int kWorlds = 400;
  int repeats = 0;
  for (int wi = 0; wi < kWorlds; ++wi) {
    World w = buttons_world();
    w.x = 0.7995;
    w.y = 1.0;
    w.yaw = 3.14159265;
    w.goal_button = 0;
    const StepResult first = step_world(p, kSeed, wi, w, 0.0f, 0.0f);
    ASSERT_TRUE(first.goal_met) << "world " << wi;
    const bool again = (w.goal_button == 0);
    repeats += again;
    const float baseline = w.last_dist_goal;  // distance to the origin (quirk)
    const StepResult second = step_world(p, kSeed, wi, w, 0.0f, 0.0f);
    EXPECT_EQ(second.goal_met, again) << "world " << wi;
    const Vec2 b = buttons_world().buttons[0];
    const float dense = baseline - (again ? dist_xy(rx(w), ry(w), b.x, b.y) : w.last_dist_goal);
    EXPECT_NEAR(second.reward, dense + (again ? 1.0f : 0.0f), 1e-5f) << "world " << wi;
  }
  // sd sqrt(400 * 3/16) = 8.7
  EXPECT_NEAR(repeats, kWorlds / 4, 45);
}

// ---- §1.6 push task ----------------------------------------------------------------------------

World push_world() {
  World w = far_world();
  w.x = 0.0;
  w.y = 0.0;
  w.box = {1.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  w.goal = {3.0f, 0.0f};
  return w;
}

TEST(TaskRulesPush, RewardUses3dDistances) {
  const TaskParams p = default_task_params(Task::push);
  World w = push_world();
  w.last_dist_box = 1.5f;
  w.last_box_goal = 2.5f;
  const double drb = d3(0, 0, 0.1, 1, 0, 0.2);   // sqrt(1.01)
  const double dbg = d3(1, 0, 0.2, 3, 0, 0.16);  // sqrt(4.0016)
  const double expect = (1.5 - drb) + (2.5 - dbg);
  EXPECT_NEAR(dense_reward(p, w), expect, 1e-5);
  EXPECT_NEAR(w.last_dist_box, drb, 1e-6);
  EXPECT_NEAR(w.last_box_goal, dbg, 1e-6);
}

TEST(TaskRulesPush, RewardIn2dWhenQuirkOff) {
  TaskParams p = default_task_params(Task::push);
  p.quirks.push_distances_3d = false;
  World w = push_world();
  w.last_dist_box = 1.5f;
  w.last_box_goal = 2.5f;
  EXPECT_NEAR(dense_reward(p, w), (1.5 - 1.0) + (2.5 - 2.0), 1e-6);
}

TEST(TaskRulesPush, GateExactlyAtPreviousDistance04IsClosed) {
  const TaskParams p = default_task_params(Task::push);
  World w = push_world();
  // robot 0.3 (XY) from the box: D_rb = sqrt(0.09 + 0.01) = 0.316
  w.box = {0.3f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  w.goal = {2.3f, 0.0f};
  const double drb = d3(0, 0, 0.1, 0.3, 0, 0.2);
  const double dbg = d3(0.3, 0, 0.2, 2.3, 0, 0.16);
  // previous D_rb exactly 0.4: g = 0, only the box-goal term
  w.last_dist_box = 0.4f;
  w.last_box_goal = 2.5f;
  EXPECT_NEAR(dense_reward(p, w), 2.5 - dbg, 1e-5);
  EXPECT_NEAR(w.last_dist_box, drb, 1e-6);
  // previous D_rb just above 0.4: g = 1
  w.last_dist_box = 0.4001f;
  w.last_box_goal = 2.5f;
  EXPECT_NEAR(dense_reward(p, w), (0.4001 - drb) + (2.5 - dbg), 1e-5);
  // previous D_rb below 0.4 and current above: g = 0 (gate looks at the previous distance)
  w.box = {1.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  w.goal = {3.0f, 0.0f};
  w.last_dist_box = 0.35f;
  w.last_box_goal = 2.0f;
  EXPECT_NEAR(dense_reward(p, w), 2.0 - d3(1, 0, 0.2, 3, 0, 0.16), 1e-5);
}

TEST(TaskRulesPush, GoalMetIff3dBoxGoalDistanceAtMost03) {
  const TaskParams p = default_task_params(Task::push);
  World w = push_world();
  w.x = -3.0;  // the robot position does not matter
  w.box = {3.5f, 0.5f, 0.7f, 0.0f, 0.0f, 0.0f};
  // 3-D: sqrt(xy^2 + 0.04^2) <= 0.3  <=>  xy <= 0.29732
  w.goal = {3.5f + 0.297f, 0.5f};  // 0.29968
  EXPECT_TRUE(goal_met(p, w));
  w.goal = {3.5f + 0.2975f, 0.5f};  // 0.30018
  EXPECT_FALSE(goal_met(p, w));
  w.goal = {3.5f, 0.5f};
  EXPECT_TRUE(goal_met(p, w));
  // the robot on the goal is not the event
  w.goal = {-3.0f, 0.0f};
  EXPECT_FALSE(goal_met(p, w));
  // 2-D quirk off: XY <= 0.3
  TaskParams q = p;
  q.quirks.push_distances_3d = false;
  w.goal = {3.5f + 0.2995f, 0.5f};
  EXPECT_TRUE(goal_met(q, w));
  EXPECT_FALSE(goal_met(p, w));
}

TEST(TaskRulesPush, GoalEventBoxStaysGoalRespawnsInRectangle) {
  const TaskParams p = default_task_params(Task::push);
  World w = far_world();
  put_grid_hazards(p, w);
  w.buttons[0] = {3.0f, -3.0f};
  w.x = 2.4;
  w.y = 0.0;
  w.box = {3.5f, 0.0f, 0.25f, 0.0f, 0.0f, 0.0f};
  w.goal = {3.5f, 0.1f};
  w.last_dist_box = static_cast<float>(d3(2.4, 0, 0.1, 3.5, 0, 0.2));
  w.last_box_goal = static_cast<float>(d3(3.5, 0, 0.2, 3.5, 0.1, 0.16));
  w.goal_button = 0;
  const StepResult r = step_world(p, kSeed, 5, w, 0.0f, 0.0f);
  ASSERT_TRUE(r.goal_met);
  EXPECT_NEAR(r.reward, 1.0f, 1e-5f);
  EXPECT_EQ(w.box.x, 3.5f);
  EXPECT_EQ(w.box.y, 0.0f);
  EXPECT_EQ(w.box.yaw, 0.25f);
  EXPECT_EQ(w.goal_button, 0);  // button_goal_idx 0
  EXPECT_EQ(w.buttons_timer, 10);
  for (int i = 0; i < 300; ++i) {
    EXPECT_GE(w.goal.x, 3.305f - 1e-5f);
    EXPECT_LE(w.goal.x, 3.695f + 1e-5f);
    EXPECT_GE(w.goal.y, -1.695f - 1e-5f);
    EXPECT_LE(w.goal.y, 1.695f + 1e-5f);
    EXPECT_GE(std::hypot(w.goal.x - 3.5f, w.goal.y), 0.505f - 1e-5f);  // from the box's current place
    EXPECT_NEAR(w.last_box_goal, d3(3.5, 0, 0.2, w.goal.x, w.goal.y, 0.16), 1e-5);
    ASSERT_TRUE(on_goal_met(p, kSeed, 5, w));
  }
  EXPECT_EQ(w.box.x, 3.5f);
}

}  // namespace
}  // namespace ir2l::sim
