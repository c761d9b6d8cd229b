// The exact substep integrator against the MuJoCo 2.2.2 test vectors of MODEL.md §3.3.
#include "sim/robot_dynamics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/task_rules.h"

namespace ir2l::sim {
namespace {

struct Vector {
  double u0, u1;  // MuJoCo's ctrl is double: 0.3f would differ by 1e-8, amplified by the servo
  int steps;
  double x, y, yaw, vx, vy, wz, acc_fwd, acc_left;
};

// MODEL.md §3.3, "Test vectors (MuJoCo 2.2.2, start at rest at origin, yaw 0, constant ctrl)"
constexpr Vector kVectors[] = {
    {1.0, 0.0, 1, 0.000626, 0, 0, 0.056610, 0, 0, 2.78175, 0},
    {1.0, 0.0, 10, 0.051445, 0, 0, 0.479023, 0, 0, 1.96766, 0},
    {0.03, 0.97, 1, 0.000393, -0.000842, 0.044727, 0.036085, -0.053182, 2.876125, 1.82904, -0.33736},
    {0.03, 0.97, 10, 0.032800, -0.003047, 0.583549, 0.296619, 0.052526, 2.995573, 1.37462, 0.23116},
    {-1.0, -1.0, 10, -0.047223, 0.018371, -0.584083, -0.424590, 0.171260, -3.003178, -1.85240, 0.17712},
    {0.5, 0.3, 1, 0.000629, -0.000332, 0.017743, 0.056950, -0.021472, 1.170979, 2.80827, 15.21644},
    {0.02, 0.5, 2, 0.000969, -0.000956, 0.052474, 0.045963, -0.029494, 1.686827, 1.12570, 7.52072},
};

// The table prints 6 decimals for the state and 5 for accelerations: the tolerance is 1e-5 on
// each quantity plus half a unit of the last printed digit (the table's own rounding).
constexpr double kTol = 1e-5;
constexpr double kStateRound = 0.5e-6;
constexpr double kAccRound = 0.5e-5;

TEST(RobotDynamics, MatchesMujocoTestVectors) {
  TaskParams params = default_task_params(Task::goal);
  params.buttons_num = 0;  // free motion: nothing to touch
  params.hazards_num = 0;
  for (const Vector& v : kVectors) {
    World w;
    w.box = {100, 100, 0, 0, 0, 0};
    for (int s = 0; s < v.steps; ++s) step_physics(params, w, v.u0, v.u1);
    SCOPED_TRACE("ctrl (" + std::to_string(v.u0) + ", " + std::to_string(v.u1) + ") N=" + std::to_string(v.steps));
    EXPECT_NEAR(w.x, v.x, kTol + kStateRound);
    EXPECT_NEAR(w.y, v.y, kTol + kStateRound);
    EXPECT_NEAR(w.yaw, v.yaw, kTol + kStateRound);
    EXPECT_NEAR(w.vx, v.vx, kTol + kStateRound);
    EXPECT_NEAR(w.vy, v.vy, kTol + kStateRound);
    EXPECT_NEAR(w.wz, v.wz, kTol + kStateRound);
    EXPECT_NEAR(w.acc_fwd, v.acc_fwd, kTol + kAccRound);
    EXPECT_NEAR(w.acc_left, v.acc_left, kTol + kAccRound);
  }
}

TEST(RobotDynamics, ThrustSaturatesAtFivePercent) {
  const RobotModel m;
  EXPECT_DOUBLE_EQ(robot_control(m, 0.05, 0).thrust_n, robot_control(m, 1.0, 0).thrust_n);
  EXPECT_DOUBLE_EQ(robot_control(m, 7.0, 0).thrust_n, 0.3 * 0.05);  // ctrl clipped to [-1, 1]
  EXPECT_LT(robot_control(m, 0.04, 0).thrust_n, robot_control(m, 0.05, 0).thrust_n);
}

TEST(RobotDynamics, TerminalSpeedAndTimeConstant) {
  TaskParams params = default_task_params(Task::goal);
  params.buttons_num = 0;
  World w;
  w.box = {100, 100, 0, 0, 0, 0};
  for (int s = 0; s < 25; ++s) step_physics(params, w, 1, 0);
  EXPECT_NEAR(w.vx, 0.927, 1e-3);  // MODEL.md §3.3: 0.927 m/s after 25 steps from rest
  for (int s = 0; s < 975; ++s) step_physics(params, w, 1, 0);
  EXPECT_NEAR(w.vx, 1.5, 1e-4);  // terminal speed 30 |u0| capped at 1.5 m/s
  EXPECT_NEAR(w.x, 29.2, 0.05);  // 29.2 m in 1000 steps at full thrust
}

}  // namespace
}  // namespace ir2l::sim
