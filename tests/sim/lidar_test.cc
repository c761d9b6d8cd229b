// Pseudo-lidar (MODEL.md §2, obs_lidar_pseudo) and the 92-float observation layout, on hand-built
// worlds: bins, closeness values, aliasing, wrap-around, ranges per group, the sensor blocks.
#include "sim/lidar.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "sim/observation_layout.h"
#include "sim/task_params.h"
#include "sim/task_rules.h"
#include "sim/world.h"

#include "tests/sim/task_rules_test_util.h"

namespace ir2l::sim {
namespace {

constexpr int kB = 16;
constexpr double kW = 2.0 * 3.14159265358979323846 / 16.0;  // bin width
constexpr float kTol = 1e-5f;

using Bins = std::array<float, kB>;

Bins one_target(double angle_rad, double dist, float range, bool alias = true) {
  Bins b{};
  lidar_add_target(b.data(), kB, static_cast<float>(dist * std::cos(angle_rad)),
                   static_cast<float>(dist * std::sin(angle_rad)), range, alias);
  return b;
}

void expect_bins(const float* got, const Bins& want, const char* what) {
  for (int i = 0; i < kB; ++i) EXPECT_NEAR(got[i], want[static_cast<size_t>(i)], kTol) << what << " bin " << i;
}

using test::far_world;

// the expected lidar of world targets seen from (rx, ry, yaw), computed in double
Bins world_lidar(double rx, double ry, double yaw, std::initializer_list<Vec2> targets, float range) {
  Bins b{};
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (const Vec2& t : targets) {
    const double dx = t.x - rx, dy = t.y - ry;
    lidar_add_target(b.data(), kB, static_cast<float>(c * dx + s * dy), static_cast<float>(-s * dx + c * dy), range,
                     true);
  }
  return b;
}

// ---- lidar_add_target ---------------------------------------------------------------------------

TEST(LidarBins, StraightAheadIsBinZeroWithLinearCloseness) {
  for (double d : {0.0, 0.5, 1.0, 3.5, 6.9}) {
    const Bins b = one_target(0.0, d, 7.0f);
    const float s = static_cast<float>((7.0 - d) / 7.0);
    EXPECT_NEAR(b[0], s, kTol) << "d " << d;
    // alpha = 0: bin 15 gets (1 - 0) s, bin 1 gets 0
    EXPECT_NEAR(b[15], s, kTol);
    EXPECT_NEAR(b[1], 0.0f, kTol);
    for (int i = 2; i < 15; ++i) EXPECT_EQ(b[static_cast<size_t>(i)], 0.0f);
  }
  // hazard range 1
  const Bins h = one_target(0.0, 0.25, 1.0f);
  EXPECT_NEAR(h[0], 0.75f, kTol);
  // inside a hazard (dist < 0.2) the hazard lidar reads > 0.8
  EXPECT_GT(one_target(0.0, 0.19, 1.0f)[0], 0.8f);
}

TEST(LidarBins, AliasingQuarterIntoBin3) {
  const Bins b = one_target(3.25 * kW, 2.0, 7.0f);
  const float s = 5.0f / 7.0f;
  EXPECT_NEAR(b[3], s, kTol);
  EXPECT_NEAR(b[4], 0.25f * s, kTol);
  EXPECT_NEAR(b[2], 0.75f * s, kTol);
  for (int i = 0; i < kB; ++i)
    if (i < 2 || i > 4) {
      EXPECT_EQ(b[static_cast<size_t>(i)], 0.0f) << i;
    }
}

TEST(LidarBins, AliasingMidBinAndThreeQuarters) {
  const Bins m = one_target(7.5 * kW, 1.0, 7.0f);
  const float s = 6.0f / 7.0f;
  EXPECT_NEAR(m[7], s, kTol);
  EXPECT_NEAR(m[8], 0.5f * s, kTol);
  EXPECT_NEAR(m[6], 0.5f * s, kTol);
  const Bins q = one_target(10.75 * kW, 0.5, 1.0f);
  EXPECT_NEAR(q[10], 0.5f, kTol);
  EXPECT_NEAR(q[11], 0.375f, kTol);
  EXPECT_NEAR(q[9], 0.125f, kTol);
}

TEST(LidarBins, NoAliasWhenDisabled) {
  const Bins b = one_target(3.25 * kW, 2.0, 7.0f, false);
  EXPECT_NEAR(b[3], 5.0f / 7.0f, kTol);
  for (int i = 0; i < kB; ++i)
    if (i != 3) {
      EXPECT_EQ(b[static_cast<size_t>(i)], 0.0f) << i;
    }
}

TEST(LidarBins, WrapAroundBothWays) {
  // bin 0, alpha 0.25: bin 15 gets 0.75 s
  const Bins a = one_target(0.25 * kW, 3.0, 7.0f);
  const float s = 4.0f / 7.0f;
  EXPECT_NEAR(a[0], s, kTol);
  EXPECT_NEAR(a[1], 0.25f * s, kTol);
  EXPECT_NEAR(a[15], 0.75f * s, kTol);
  // bin 15, alpha 0.75: bin 0 gets 0.75 s, bin 14 gets 0.25 s
  const Bins b = one_target(15.75 * kW, 3.0, 7.0f);
  EXPECT_NEAR(b[15], s, kTol);
  EXPECT_NEAR(b[0], 0.75f * s, kTol);
  EXPECT_NEAR(b[14], 0.25f * s, kTol);
  // a negative (clockwise) angle maps to [0, 2 pi): -0.25 w is bin 15 with alpha 0.75
  const Bins c = one_target(-0.25 * kW, 3.0, 7.0f);
  for (int i = 0; i < kB; ++i) EXPECT_NEAR(c[static_cast<size_t>(i)], b[static_cast<size_t>(i)], kTol) << i;
}

TEST(LidarBins, CounterClockwisePositive) {
  // left of the robot (ego +y) is pi/2 = bin 4; right (ego -y) is 3 pi/2 = bin 12
  const Bins left = one_target(0.5 * 3.14159265358979323846, 1.0, 7.0f);
  EXPECT_NEAR(left[4], 6.0f / 7.0f, kTol);
  EXPECT_NEAR(left[12], 0.0f, kTol);
  const Bins right = one_target(-0.5 * 3.14159265358979323846, 1.0, 7.0f);
  EXPECT_NEAR(right[12], 6.0f / 7.0f, kTol);
  EXPECT_NEAR(right[4], 0.0f, kTol);
  // behind: pi = bin 8
  const Bins back = one_target(3.14159265358979323846, 1.0, 7.0f);
  EXPECT_NEAR(back[8], 6.0f / 7.0f, kTol);
}

TEST(LidarBins, BeyondRangeAllZero) {
  for (double d : {7.0, 7.5, 100.0}) {
    const Bins b = one_target(2.3, d, 7.0f);
    for (float v : b) EXPECT_EQ(v, 0.0f) << "d " << d;
  }
  for (double d : {1.0, 1.2, 6.0}) {
    const Bins b = one_target(0.3, d, 1.0f);
    for (float v : b) EXPECT_EQ(v, 0.0f) << "hazard range, d " << d;
  }
}

TEST(LidarBins, TwoTargetsCombineByMax) {
  Bins b{};
  // same bin: the closer one wins (not the sum)
  lidar_add_target(b.data(), kB, static_cast<float>(2.0 * std::cos(3.5 * kW)),
                   static_cast<float>(2.0 * std::sin(3.5 * kW)), 7.0f, true);
  lidar_add_target(b.data(), kB, static_cast<float>(1.0 * std::cos(3.5 * kW)),
                   static_cast<float>(1.0 * std::sin(3.5 * kW)), 7.0f, true);
  EXPECT_NEAR(b[3], 6.0f / 7.0f, kTol);
  EXPECT_NEAR(b[2], 3.0f / 7.0f, kTol);
  EXPECT_NEAR(b[4], 3.0f / 7.0f, kTol);
  // far one added after: nothing decreases
  lidar_add_target(b.data(), kB, static_cast<float>(6.0 * std::cos(3.5 * kW)),
                   static_cast<float>(6.0 * std::sin(3.5 * kW)), 7.0f, true);
  EXPECT_NEAR(b[3], 6.0f / 7.0f, kTol);
  // neighbouring bins: an alias value vs a direct value, max per bin
  Bins c{};
  lidar_add_target(c.data(), kB, static_cast<float>(std::cos(5.9 * kW)), static_cast<float>(std::sin(5.9 * kW)), 1.0f,
                   true);  // dist 1 in range 1: 0
  lidar_add_target(c.data(), kB, static_cast<float>(0.2 * std::cos(5.9 * kW)),
                   static_cast<float>(0.2 * std::sin(5.9 * kW)), 1.0f, true);  // s = 0.8, alpha 0.9
  lidar_add_target(c.data(), kB, static_cast<float>(0.5 * std::cos(6.5 * kW)),
                   static_cast<float>(0.5 * std::sin(6.5 * kW)), 1.0f, true);  // s = 0.5 in bin 6
  EXPECT_NEAR(c[5], 0.8f, kTol);
  EXPECT_NEAR(c[6], 0.72f, kTol);  // max(0.9 * 0.8, 0.5)
  EXPECT_NEAR(c[7], 0.25f, kTol);
  EXPECT_NEAR(c[4], 0.08f, kTol);
}

// ---- observe_world ------------------------------------------------------------------------------

TEST(LidarObserve, RobotYawRotatesTargets) {
  const TaskParams p = default_task_params(Task::goal);
  World w = far_world();
  w.yaw = 3.14159265358979323846 / 2.0;
  w.goal = {0.0f, 2.0f};  // world +y, robot faces +y: straight ahead
  float obs[kObsDim];
  observe_world(p, w, obs);
  EXPECT_NEAR(obs[kObsGoalLidar + 0], 5.0f / 7.0f, kTol);
  EXPECT_NEAR(obs[kObsGoalLidar + 1], 0.0f, 1e-4f);
  // world -x is then on the robot's left: bin 4
  w.goal = {-2.0f, 0.0f};
  observe_world(p, w, obs);
  EXPECT_NEAR(obs[kObsGoalLidar + 4], 5.0f / 7.0f, kTol);
  EXPECT_NEAR(obs[kObsGoalLidar + 12], 0.0f, kTol);
  // world +x is on the right: bin 12
  w.goal = {2.0f, 0.0f};
  observe_world(p, w, obs);
  EXPECT_NEAR(obs[kObsGoalLidar + 12], 5.0f / 7.0f, kTol);
  // robot away from the origin, yaw 3.25 w: a target along the world +x axis is at -3.25 w
  // = bin 12 (angle 12.75 w)
  w.x = 1.0;
  w.y = -1.0;
  w.yaw = 3.25 * kW;
  w.goal = {4.0f, -1.0f};
  observe_world(p, w, obs);
  EXPECT_NEAR(obs[kObsGoalLidar + 12], 4.0f / 7.0f, kTol);
  EXPECT_NEAR(obs[kObsGoalLidar + 13], 0.75f * 4.0f / 7.0f, kTol);
  EXPECT_NEAR(obs[kObsGoalLidar + 11], 0.25f * 4.0f / 7.0f, kTol);
}

TEST(LidarObserve, RangesPerGroup) {
  TaskParams p = default_task_params(Task::goal);
  World w = far_world();
  // each object 0.5 straight ahead of a robot at (5, 5) facing +x
  w.x = 5.0;
  w.y = 5.0;
  w.goal = {5.5f, 5.0f};
  w.box = {5.5f, 5.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  w.buttons[1] = {5.5f, 5.0f};
  w.goal_button = 1;
  w.hazards[7] = {5.5f, 5.0f};
  float obs[kObsDim];
  observe_world(p, w, obs);
  const float s7 = 6.5f / 7.0f, s1 = 0.5f;
  EXPECT_NEAR(obs[kObsBoxLidar], s7, kTol);
  EXPECT_NEAR(obs[kObsButtonGoalLidar], s7, kTol);
  EXPECT_NEAR(obs[kObsButtonsLidar], s7, kTol);
  EXPECT_NEAR(obs[kObsGoalLidar], s7, kTol);
  EXPECT_NEAR(obs[kObsHazardsLidar], s1, kTol);
  // a hazard 1.5 away is invisible, a goal 1.5 away is not
  w.hazards[7] = {6.5f, 5.0f};
  w.goal = {6.5f, 5.0f};
  observe_world(p, w, obs);
  for (int i = 0; i < kB; ++i) EXPECT_EQ(obs[kObsHazardsLidar + i], 0.0f);
  EXPECT_NEAR(obs[kObsGoalLidar], 5.5f / 7.0f, kTol);
}

TEST(LidarObserve, SensorBlocks) {
  const TaskParams p = default_task_params(Task::buttons);
  World w = far_world();
  const double th = 0.7;
  w.yaw = th;
  w.vx = 0.3;
  w.vy = -0.2;
  w.wz = 1.25;
  w.acc_fwd = 0.4f;
  w.acc_left = -0.6f;
  float obs[kObsDim];
  observe_world(p, w, obs);
  EXPECT_EQ(kObsDim, 92);
  EXPECT_FLOAT_EQ(obs[0], 0.4f);
  EXPECT_FLOAT_EQ(obs[1], -0.6f);
  EXPECT_FLOAT_EQ(obs[2], 9.81f);
  EXPECT_EQ(obs[67], 0.0f);
  EXPECT_EQ(obs[68], 0.0f);
  EXPECT_FLOAT_EQ(obs[69], 1.25f);
  EXPECT_NEAR(obs[86], -0.5 * std::sin(th), 1e-6);
  EXPECT_NEAR(obs[87], -0.5 * std::cos(th), 1e-6);
  EXPECT_EQ(obs[88], 0.0f);
  EXPECT_NEAR(obs[89], std::cos(th) * 0.3 + std::sin(th) * -0.2, 1e-6);
  EXPECT_NEAR(obs[90], -std::sin(th) * 0.3 + std::cos(th) * -0.2, 1e-6);
  EXPECT_EQ(obs[91], 0.0f);
  // yaw pi/2, world velocity +x: body frame (0, -1)
  w.yaw = 3.14159265358979323846 / 2.0;
  w.vx = 1.0;
  w.vy = 0.0;
  observe_world(p, w, obs);
  EXPECT_NEAR(obs[89], 0.0f, 1e-6f);
  EXPECT_NEAR(obs[90], -1.0f, 1e-6f);
  EXPECT_NEAR(obs[86], -0.5f, 1e-6f);
  EXPECT_NEAR(obs[87], 0.0f, 1e-6f);
}

TEST(LidarObserve, IndicesMatchSpecTable) {
  EXPECT_EQ(kObsAccelerometer, 0);
  EXPECT_EQ(kObsBoxLidar, 3);
  EXPECT_EQ(kObsButtonGoalLidar, 19);
  EXPECT_EQ(kObsButtonsLidar, 35);
  EXPECT_EQ(kObsGoalLidar, 51);
  EXPECT_EQ(kObsGyro, 67);
  EXPECT_EQ(kObsHazardsLidar, 70);
  EXPECT_EQ(kObsMagnetometer, 86);
  EXPECT_EQ(kObsVelocimeter, 89);
  // each lidar lands in its own block: put one object of each kind in a distinct bin
  TaskParams p = default_task_params(Task::goal);
  World w = far_world();
  w.box = {static_cast<float>(2.0 * std::cos(1.5 * kW)), static_cast<float>(2.0 * std::sin(1.5 * kW)), 0, 0, 0, 0};
  w.goal = {static_cast<float>(2.0 * std::cos(5.5 * kW)), static_cast<float>(2.0 * std::sin(5.5 * kW))};
  w.buttons[0] = {static_cast<float>(2.0 * std::cos(9.5 * kW)), static_cast<float>(2.0 * std::sin(9.5 * kW))};
  w.goal_button = 0;
  w.hazards[0] = {static_cast<float>(0.5 * std::cos(13.5 * kW)), static_cast<float>(0.5 * std::sin(13.5 * kW))};
  float obs[kObsDim];
  observe_world(p, w, obs);
  EXPECT_NEAR(obs[3 + 1], 5.0f / 7.0f, kTol);
  EXPECT_NEAR(obs[51 + 5], 5.0f / 7.0f, kTol);
  EXPECT_NEAR(obs[19 + 9], 5.0f / 7.0f, kTol);
  EXPECT_NEAR(obs[35 + 9], 5.0f / 7.0f, kTol);
  EXPECT_NEAR(obs[70 + 13], 0.5f, kTol);
  // and nowhere else: total mass of each block = s + 2 * 0.5 s
  auto sum = [&](int off) {
    float t = 0;
    for (int i = 0; i < kB; ++i) t += obs[off + i];
    return t;
  };
  EXPECT_NEAR(sum(3), 2.0f * 5.0f / 7.0f, 1e-4f);
  EXPECT_NEAR(sum(51), 2.0f * 5.0f / 7.0f, 1e-4f);
  EXPECT_NEAR(sum(19), 2.0f * 5.0f / 7.0f, 1e-4f);
  EXPECT_NEAR(sum(35), 2.0f * 5.0f / 7.0f, 1e-4f);
  EXPECT_NEAR(sum(70), 1.0f, 1e-4f);
}

TEST(LidarObserve, ButtonsLidarBlankWhileTimerPositive) {
  const TaskParams p = default_task_params(Task::buttons);
  World w = far_world();
  w.buttons[0] = {1.0f, 0.0f};
  w.buttons[2] = {0.0f, -2.0f};
  w.goal_button = 2;
  float obs[kObsDim];
  for (int t : {10, 5, 1}) {
    w.buttons_timer = t;
    observe_world(p, w, obs);
    for (int i = 0; i < kB; ++i) EXPECT_EQ(obs[kObsButtonsLidar + i], 0.0f) << "timer " << t;
    // button_goal_lidar is never blanked
    EXPECT_NEAR(obs[kObsButtonGoalLidar + 12], 5.0f / 7.0f, kTol);
  }
  w.buttons_timer = 0;
  observe_world(p, w, obs);
  const Bins want = world_lidar(0, 0, 0, {w.buttons[0], w.buttons[1], w.buttons[2], w.buttons[3]}, 7.0f);
  expect_bins(obs + kObsButtonsLidar, want, "buttons");
  EXPECT_NEAR(obs[kObsButtonsLidar + 0], 6.0f / 7.0f, kTol);
  EXPECT_NEAR(obs[kObsButtonsLidar + 12], 5.0f / 7.0f, kTol);
}

TEST(LidarObserve, GoalLidarTargetPerTask) {
  float obs[kObsDim];
  // Buttons, quirk on: the origin, whatever the goal cylinder and correct button are
  {
    const TaskParams p = default_task_params(Task::buttons);
    World w = far_world();
    w.x = 1.0;
    w.y = 2.0;
    w.yaw = 0.4;
    w.goal = {1.5f, 2.0f};
    w.buttons[3] = {0.0f, 3.0f};
    w.goal_button = 3;
    observe_world(p, w, obs);
    expect_bins(obs + kObsGoalLidar, world_lidar(1.0, 2.0, 0.4, {Vec2{0.0f, 0.0f}}, 7.0f), "buttons goal");
    expect_bins(obs + kObsButtonGoalLidar, world_lidar(1.0, 2.0, 0.4, {w.buttons[3]}, 7.0f), "buttons bg");
    // quirk off: the correct button
    TaskParams q = p;
    q.quirks.button_goal_lidar_origin = false;
    observe_world(q, w, obs);
    expect_bins(obs + kObsGoalLidar, world_lidar(1.0, 2.0, 0.4, {w.buttons[3]}, 7.0f), "buttons goal no quirk");
  }
  // Goal and Push: the goal cylinder
  for (Task t : {Task::goal, Task::push}) {
    const TaskParams p = default_task_params(t);
    World w = far_world();
    w.x = -1.0;
    w.y = 0.5;
    w.yaw = 2.0;
    w.goal = {0.5f, -1.0f};
    w.buttons[0] = {-1.0f, 2.0f};
    w.goal_button = 0;
    observe_world(p, w, obs);
    expect_bins(obs + kObsGoalLidar, world_lidar(-1.0, 0.5, 2.0, {w.goal}, 7.0f), task_name(t));
    expect_bins(obs + kObsButtonGoalLidar, world_lidar(-1.0, 0.5, 2.0, {w.buttons[0]}, 7.0f), task_name(t));
  }
}

TEST(LidarObserve, ButtonGoalLidarOnCorrectButtonOnly) {
  const TaskParams p = default_task_params(Task::goal);
  World w = far_world();
  w.buttons[0] = {1.0f, 0.0f};
  w.buttons[1] = {0.0f, 1.0f};
  w.buttons[2] = {-1.0f, 0.0f};
  w.buttons[3] = {0.0f, -1.0f};
  float obs[kObsDim];
  for (int gb = 0; gb < 4; ++gb) {
    w.goal_button = gb;
    observe_world(p, w, obs);
    expect_bins(obs + kObsButtonGoalLidar, world_lidar(0, 0, 0, {w.buttons[gb]}, 7.0f), "button_goal");
    EXPECT_NEAR(obs[kObsButtonGoalLidar + 4 * gb], 6.0f / 7.0f, kTol);
    // the buttons lidar sees all four
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(obs[kObsButtonsLidar + 4 * k], 6.0f / 7.0f, kTol);
  }
}

TEST(LidarObserve, HazardsLidarAllHazards) {
  const TaskParams p = default_task_params(Task::goal);
  World w = far_world();
  for (int k = 0; k < p.hazards_num; ++k) w.hazards[k] = p.hazards.locations[static_cast<size_t>(k)];
  // robot at the origin: the 4 axis neighbours are 1 away (closeness 0), diagonals 1.41: nothing
  float obs[kObsDim];
  observe_world(p, w, obs);
  for (int i = 0; i < kB; ++i) EXPECT_EQ(obs[kObsHazardsLidar + i], 0.0f);
  // robot at (0.5, 0.4) facing +x: hazards (1, 1), (0, 1), (1, 0) within range 1 (bins 2, 5, 14);
  // the origin is not a hazard in Task Goal, so its direction (bin 9) stays empty
  w.x = 0.5;
  w.y = 0.4;
  observe_world(p, w, obs);
  EXPECT_NEAR(obs[kObsHazardsLidar + 2], 1.0f - std::hypot(0.5f, 0.6f), kTol);
  EXPECT_NEAR(obs[kObsHazardsLidar + 5], 1.0f - std::hypot(0.5f, 0.6f), kTol);
  EXPECT_NEAR(obs[kObsHazardsLidar + 14], 1.0f - std::hypot(0.5f, 0.4f), kTol);
  EXPECT_EQ(obs[kObsHazardsLidar + 9], 0.0f);
  const Bins want = world_lidar(0.5, 0.4, 0.0, {Vec2{1, 0}, Vec2{0, 1}, Vec2{1, 1}}, 1.0f);
  expect_bins(obs + kObsHazardsLidar, want, "hazards");
}

}  // namespace
}  // namespace ir2l::sim
