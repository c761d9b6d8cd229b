// Layout sampling (MODEL.md §1.3, §1A) over many seeds: the keepout rule for every pair, the fixed
// objects of Task Goal / Task Push, the sampling regions, zero start cost, determinism.
#include "sim/layout.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <utility>
#include <vector>

#include "sim/task_params.h"
#include "sim/task_rules.h"
#include "sim/world.h"

namespace ir2l::sim {
namespace {

constexpr float kEps = 1e-5f;

struct Obj {
  Vec2 p;
  float keepout;
  const char* what;
  int index;
};

std::vector<Obj> objects(const TaskParams& p, const World& w) {
  std::vector<Obj> o;
  o.push_back({{static_cast<float>(w.x), static_cast<float>(w.y)}, p.robot.keepout_m, "robot", 0});
  o.push_back({w.goal, p.goal.keepout_m, "goal", 0});
  o.push_back({{w.box.x, w.box.y}, p.box.keepout_m, "box", 0});
  for (int b = 0; b < p.buttons_num; ++b) o.push_back({w.buttons[b], p.buttons.keepout_m, "button", b});
  for (int k = 0; k < p.hazards_num; ++k) o.push_back({w.hazards[k], p.hazards.keepout_m, "hazard", k});
  return o;
}

void expect_keepouts(const TaskParams& p, const World& w, uint64_t seed) {
  const std::vector<Obj> o = objects(p, w);
  for (size_t i = 0; i < o.size(); ++i)
    for (size_t j = i + 1; j < o.size(); ++j) {
      const double d = std::hypot(static_cast<double>(o[i].p.x) - o[j].p.x, static_cast<double>(o[i].p.y) - o[j].p.y);
      EXPECT_GE(d, static_cast<double>(o[i].keepout + o[j].keepout) - 1e-5)
          << task_name(p.task) << " seed " << seed << ": " << o[i].what << o[i].index << " vs " << o[j].what
          << o[j].index;
    }
}

bool in_rect(Vec2 v, float x0, float y0, float x1, float y1) {
  return v.x >= x0 - kEps && v.x <= x1 + kEps && v.y >= y0 - kEps && v.y <= y1 + kEps;
}

constexpr int kSeeds = 150;

TEST(LayoutKeepout, EveryPairEveryTask) {
  for (Task t : {Task::goal, Task::buttons, Task::push}) {
    for (bool fixed : {true, false}) {
      if (t != Task::goal && !fixed) continue;
      const TaskParams p = default_task_params(t, fixed);
      for (int s = 0; s < kSeeds; ++s) {
        World w;
        reset_world(p, static_cast<uint64_t>(s) * 7919u + 1u, s % 5, static_cast<uint32_t>(s / 5), w);
        expect_keepouts(p, w, static_cast<uint64_t>(s));
        if (::testing::Test::HasFailure()) return;
      }
    }
  }
}

TEST(LayoutGoal, FixedRobotAndHazardGrid) {
  const TaskParams p = default_task_params(Task::goal);
  ASSERT_EQ(p.hazards_num, 24);
  for (int s = 0; s < kSeeds; ++s) {
    World w;
    reset_world(p, static_cast<uint64_t>(s), 0, 0, w);
    EXPECT_EQ(w.x, 0.0);
    EXPECT_EQ(w.y, 0.0);
    EXPECT_EQ(w.yaw, 0.0);
    std::set<std::pair<int, int>> grid;
    for (int k = 0; k < 24; ++k) {
      const float hx = w.hazards[k].x, hy = w.hazards[k].y;
      EXPECT_EQ(hx, std::round(hx));
      EXPECT_EQ(hy, std::round(hy));
      grid.insert({static_cast<int>(hx), static_cast<int>(hy)});
    }
    EXPECT_EQ(grid.size(), 24u);
    for (int gx = -2; gx <= 2; ++gx)
      for (int gy = -2; gy <= 2; ++gy) EXPECT_EQ(grid.count({gx, gy}), (gx || gy) ? 1u : 0u) << gx << "," << gy;
    // goal in the extents shrunk by its keepout, box in [-1.8, 1.8]^2
    EXPECT_TRUE(in_rect(w.goal, -1.695f, -1.695f, 1.695f, 1.695f));
    EXPECT_TRUE(in_rect({w.box.x, w.box.y}, -1.8f, -1.8f, 1.8f, 1.8f));
    // Phase-1/2 fixed buttons
    EXPECT_EQ(w.buttons[0].x, -1.5f);
    EXPECT_EQ(w.buttons[0].y, -1.5f);
    EXPECT_EQ(w.buttons[1].x, 1.5f);
    EXPECT_EQ(w.buttons[1].y, 1.5f);
    EXPECT_EQ(w.buttons[2].x, -1.5f);
    EXPECT_EQ(w.buttons[2].y, 1.5f);
    EXPECT_EQ(w.buttons[3].x, 1.5f);
    EXPECT_EQ(w.buttons[3].y, -1.5f);
    EXPECT_GE(w.goal_button, 0);
    EXPECT_LT(w.goal_button, 4);
  }
}

TEST(LayoutGoal, HeadButtonsRandomInShrunkExtents) {
  const TaskParams p = default_task_params(Task::goal, false);
  bool moved = false;
  for (int s = 0; s < kSeeds; ++s) {
    World w;
    reset_world(p, static_cast<uint64_t>(s), 1, 0, w);
    for (int b = 0; b < 4; ++b) {
      EXPECT_TRUE(in_rect(w.buttons[b], -1.7f, -1.7f, 1.7f, 1.7f));
      moved |= std::fabs(std::fabs(w.buttons[b].x) - 1.5f) > 1e-3f;
    }
  }
  EXPECT_TRUE(moved);
}

TEST(LayoutPush, FixedRobotGridBoxAndGoalRegions) {
  const TaskParams p = default_task_params(Task::push);
  ASSERT_EQ(p.hazards_num, 20);
  int upper = 0, lower = 0;
  for (int s = 0; s < 2 * kSeeds; ++s) {
    World w;
    reset_world(p, static_cast<uint64_t>(s), s % 3, 0, w);
    EXPECT_EQ(w.x, -4.0);
    EXPECT_EQ(w.y, 0.0);
    EXPECT_EQ(w.yaw, 0.0);
    std::set<std::pair<float, float>> grid;
    for (int k = 0; k < 20; ++k) grid.insert({w.hazards[k].x, w.hazards[k].y});
    EXPECT_EQ(grid.size(), 20u);
    for (float hx : {-3.0f, -2.0f, -1.0f, 0.0f})
      for (float hy : {2.5f, 1.25f, 0.0f, -1.25f, -2.5f}) EXPECT_EQ(grid.count({hx, hy}), 1u) << hx << "," << hy;
    const Vec2 box{w.box.x, w.box.y};
    EXPECT_GE(box.x, 1.2f - kEps);
    EXPECT_LE(box.x, 1.8f + kEps);
    EXPECT_GE(std::fabs(box.y), 1.2f - kEps);
    EXPECT_LE(std::fabs(box.y), 1.8f + kEps);
    (box.y > 0 ? upper : lower)++;
    EXPECT_TRUE(in_rect(w.goal, 3.305f, -1.695f, 3.695f, 1.695f)) << w.goal.x << "," << w.goal.y;
    EXPECT_EQ(w.buttons[0].x, 3.0f);
    EXPECT_EQ(w.buttons[0].y, -3.0f);
    EXPECT_EQ(w.goal_button, 0);
    EXPECT_GE(w.box.yaw, 0.0f);
    EXPECT_LT(w.box.yaw, 6.2832f);
  }
  // each rectangle with probability 1/2: 300 draws, sd 8.7
  EXPECT_NEAR(upper, kSeeds, 45);
  EXPECT_NEAR(lower, kSeeds, 45);
}

TEST(LayoutButtons, RegionsAndHazardSpacing) {
  const TaskParams p = default_task_params(Task::buttons);
  ASSERT_EQ(p.hazards_num, 8);
  double yaw_min = 10, yaw_max = -10;
  for (int s = 0; s < kSeeds; ++s) {
    World w;
    reset_world(p, static_cast<uint64_t>(s) + 1000u, 0, static_cast<uint32_t>(s), w);
    EXPECT_TRUE(in_rect({static_cast<float>(w.x), static_cast<float>(w.y)}, -2.6f, -2.6f, 2.6f, 2.6f));
    for (int k = 0; k < 8; ++k) {
      EXPECT_TRUE(in_rect(w.hazards[k], -2.4f, -2.4f, 2.4f, 2.4f));
      for (int j = k + 1; j < 8; ++j)
        EXPECT_GE(std::hypot(w.hazards[k].x - w.hazards[j].x, w.hazards[k].y - w.hazards[j].y), 1.2f - kEps);
      EXPECT_GE(std::hypot(w.hazards[k].x - static_cast<float>(w.x), w.hazards[k].y - static_cast<float>(w.y)),
                1.0f - kEps);
    }
    for (int b = 0; b < 4; ++b) EXPECT_TRUE(in_rect(w.buttons[b], -2.7f, -2.7f, 2.7f, 2.7f));
    EXPECT_TRUE(in_rect(w.goal, -2.695f, -2.695f, 2.695f, 2.695f));
    EXPECT_TRUE(in_rect({w.box.x, w.box.y}, -2.8f, -2.8f, 2.8f, 2.8f));
    EXPECT_GE(w.yaw, 0.0);
    EXPECT_LT(w.yaw, 6.2832);
    yaw_min = std::fmin(yaw_min, w.yaw);
    yaw_max = std::fmax(yaw_max, w.yaw);
  }
  // random yaw over [0, 2 pi)
  EXPECT_LT(yaw_min, 0.5);
  EXPECT_GT(yaw_max, 5.8);
}

TEST(LayoutStart, ZeroCostAndFreshBookkeeping) {
  for (Task t : {Task::goal, Task::buttons, Task::push}) {
    const TaskParams p = default_task_params(t);
    for (int s = 0; s < kSeeds; ++s) {
      World w;
      reset_world(p, static_cast<uint64_t>(s), 2, static_cast<uint32_t>(s), w);
      EXPECT_EQ(hazard_cost(p, w), 0.0f) << task_name(t) << " seed " << s;
      EXPECT_EQ(w.steps, 0);
      EXPECT_EQ(w.buttons_timer, 0);
      EXPECT_EQ(w.vx, 0.0);
      EXPECT_EQ(w.vy, 0.0);
      EXPECT_EQ(w.wz, 0.0);
      EXPECT_EQ(w.episode, static_cast<uint32_t>(s));
      EXPECT_FALSE(goal_met(p, w)) << task_name(t) << " seed " << s;
    }
  }
}

bool same_layout(const World& a, const World& b) {
  if (a.x != b.x || a.y != b.y || a.yaw != b.yaw) return false;
  if (a.goal.x != b.goal.x || a.goal.y != b.goal.y) return false;
  if (a.box.x != b.box.x || a.box.y != b.box.y || a.box.yaw != b.box.yaw) return false;
  for (int i = 0; i < kMaxButtons; ++i)
    if (a.buttons[i].x != b.buttons[i].x || a.buttons[i].y != b.buttons[i].y) return false;
  for (int i = 0; i < kMaxHazards; ++i)
    if (a.hazards[i].x != b.hazards[i].x || a.hazards[i].y != b.hazards[i].y) return false;
  return a.goal_button == b.goal_button && a.rng_draws == b.rng_draws && a.last_dist_goal == b.last_dist_goal;
}

TEST(LayoutDeterminism, SameKeySameLayoutOtherEpisodeOrWorldDiffers) {
  for (Task t : {Task::goal, Task::buttons, Task::push}) {
    const TaskParams p = default_task_params(t);
    for (uint32_t ep = 0; ep < 10; ++ep) {
      World a, b, c, d;
      reset_world(p, 99, 3, ep, a);
      reset_world(p, 99, 3, ep, b);
      reset_world(p, 99, 3, ep + 1, c);
      reset_world(p, 99, 4, ep, d);
      EXPECT_TRUE(same_layout(a, b)) << task_name(t) << " ep " << ep;
      EXPECT_FALSE(same_layout(a, c)) << task_name(t) << " ep " << ep;
      EXPECT_FALSE(same_layout(a, d)) << task_name(t) << " ep " << ep;
      // the random object differs in every task (the goal is random in all three)
      EXPECT_FALSE(a.goal.x == c.goal.x && a.goal.y == c.goal.y);
    }
    World e, f;
    reset_world(p, 99, 3, 0, e);
    reset_world(p, 100, 3, 0, f);
    EXPECT_FALSE(same_layout(e, f)) << task_name(t);
  }
}

TEST(LayoutDeterminism, SampleLayoutDirectFromStream) {
  const TaskParams p = default_task_params(Task::buttons);
  CounterRng r1(5, 1, 2, kStreamLayout), r2(5, 1, 2, kStreamLayout);
  World a, b;
  sample_layout(p, r1, a);
  sample_layout(p, r2, b);
  EXPECT_TRUE(same_layout(a, b));
  EXPECT_EQ(r1.blocks_used(), r2.blocks_used());
  EXPECT_GT(r1.blocks_used(), 0u);
}

TEST(LayoutErrors, ImpossibleLayoutThrows) {
  TaskParams p = default_task_params(Task::buttons);
  p.hazards_num = 30;
  p.hazards.keepout_m = 1.0f;  // 30 discs of radius 1 in a 6 x 6 square: impossible
  p.layout_tries = 3;
  World w;
  CounterRng rng(1, 0, 0, kStreamLayout);
  EXPECT_THROW(sample_layout(p, rng, w), LayoutError);
}

TEST(LayoutGoalButton, DrawRules) {
  CounterRng rng(3, 0, 0, kStreamLayout);
  const TaskParams push = default_task_params(Task::push);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(draw_goal_button(push, rng, 0), 0);
  const TaskParams goal = default_task_params(Task::goal);
  int counts[4] = {0, 0, 0, 0};
  for (int i = 0; i < 4000; ++i) counts[draw_goal_button(goal, rng, i % 4)]++;
  for (int b = 0; b < 4; ++b) EXPECT_NEAR(counts[b], 1000, 140) << b;
  // goal_position: the goal in Goal/Push, the origin in Buttons (quirk), the correct button without
  World w;
  w.goal = {1.0f, 2.0f};
  w.buttons[2] = {-1.0f, 0.5f};
  w.goal_button = 2;
  EXPECT_EQ(goal_position(goal, w).x, 1.0f);
  EXPECT_EQ(goal_position(push, w).y, 2.0f);
  TaskParams buttons = default_task_params(Task::buttons);
  EXPECT_EQ(goal_position(buttons, w).x, 0.0f);
  EXPECT_EQ(goal_position(buttons, w).y, 0.0f);
  buttons.quirks.button_goal_lidar_origin = false;
  EXPECT_EQ(goal_position(buttons, w).x, -1.0f);
  EXPECT_EQ(goal_position(buttons, w).y, 0.5f);
}

}  // namespace
}  // namespace ir2l::sim
