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

namespace ir2l::sim {
namespace {

constexpr uint64_t kSeed = 12345;

// A world whose every object is far away from the origin (no contact, no lidar return, no cost);
// tests then move the objects they care about.
World far_world() {
  World w;
  w.box = {50.0f, 50.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  w.goal = {60.0f, -60.0f};
  for (int b = 0; b < kMaxButtons; ++b) w.buttons[b] = {-70.0f - 3.0f * static_cast<float>(b), 70.0f};
  for (int k = 0; k < kMaxHazards; ++k) w.hazards[k] = {-80.0f - 3.0f * static_cast<float>(k), -80.0f};
  return w;
}

// the hazards of the task's fixed grid (Goal, Push) copied into the world
void put_grid_hazards(const TaskParams& p, World& w) {
  for (int k = 0; k < p.hazards_num; ++k) w.hazards[k] = p.hazards.locations[static_cast<size_t>(k)];
}

float rx(const World& w) { return static_cast<float>(w.x); }
float ry(const World& w) { return static_cast<float>(w.y); }

double d3(double ax, double ay, double az, double bx, double by, double bz) {
  return std::sqrt((ax - bx) * (ax - bx) + (ay - by) * (ay - by) + (az - bz) * (az - bz));
}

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
