// Alignment of the project's simulator with the Box2D reference (sim/reference): free motion,
// the unsaturated yaw servo (statistically), contact scenes, and ReferenceEnv against BatchEnv.
//
// The project's side is the plain twin `step_physics` on a World (the fast batch step equals it to
// ~1e-15 under saturated controls, batch_env_test.cc). Both sides start from the same state and get
// the same constant controls.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "sim/batch_env.h"
#include "sim/contacts.h"
#include "sim/reference/box2d_world.h"
#include "sim/reference/reference_env.h"
#include "sim/task_params.h"
#include "sim/task_rules.h"
#include "sim/world.h"

namespace ir2l::sim::reference {
namespace {

constexpr Vec2 kFarAway{100.0f, 100.0f};

// Task parameters with no buttons and no hazards: step_physics then only sees the box of the World
TaskParams bare_params() {
  TaskParams p = default_task_params(Task::goal);
  p.buttons_num = 0;
  p.hazards_num = 0;
  return p;
}

// the twin's World with the robot at (x, y, yaw) at rest; box and buttons far away unless placed
World twin_world(double x, double y, double yaw) {
  World w;
  w.x = x;
  w.y = y;
  w.yaw = yaw;
  w.box = BoxBody{kFarAway.x, kFarAway.y, 0, 0, 0, 0};
  for (Vec2& b : w.buttons) b = kFarAway;
  return w;
}

ReferenceScene box2d_scene(float x, float y, float yaw) {
  ReferenceScene s;
  s.robot = RobotBody{x, y, yaw, 0, 0, 0};
  s.with_box = false;
  return s;
}

// ---------------------------------------------------------------------------------------------
// Free motion. Maximal deviation of x, y and yaw over every env step of 100.
struct FreeDeviation {
  double pos = 0, yaw = 0;
};

FreeDeviation free_run(float u0, float u1, int steps) {
  const TaskParams p = bare_params();
  World twin = twin_world(0, 0, 0);
  Box2DWorld ref(p.robot_model, p.box_model, box2d_scene(0, 0, 0));
  FreeDeviation d;
  for (int i = 0; i < steps; ++i) {
    step_physics(p, twin, u0, u1);
    ref.step(u0, u1);
    const RobotBody r = ref.robot();
    d.pos = std::max({d.pos, std::abs(twin.x - static_cast<double>(r.x)), std::abs(twin.y - static_cast<double>(r.y))});
    d.yaw = std::max(d.yaw, std::abs(twin.yaw - static_cast<double>(r.yaw)));
  }
  return d;
}

TEST(ReferenceAlignment, FreeMotionFullThrust) {
  // Pure translation: the COM velocity equals the origin velocity and Box2D's implicit linear
  // damping is MuJoCo's implicit slide damping; only float32 rounding of Box2D's state remains
  // (measured 3.8e-5 m after 2.4 m of travel; a double emulation of Box2D's update gives 8e-10 m,
  // a float one 3.1e-5 m). yaw stays exactly 0. Asserted: the 1e-4 target.
  const FreeDeviation d = free_run(1.0f, 0.0f, 100);
  std::printf("free (1, 0) 100 steps: max |dx|,|dy| = %.3e m, max |dyaw| = %.3e rad\n", d.pos, d.yaw);
  EXPECT_LE(d.pos, 1e-4);
  EXPECT_LE(d.yaw, 1e-4);
}

// Saturated turns (|u1 - 0.3 w| >= 0.05 throughout: servo torque constant, no chatter, no chaos).
// Measured maxima over the 100 steps (the printout): without thrust 1.10e-4 m and 3.4e-5 rad; with
// full thrust (u0 = +-1) 1.22e-4 m and 1.86e-4 rad. The 1e-4 target is NOT met by Box2D here; the
// cause is the integrators, not float32: a double-precision emulation of both (MuJoCo's Euler with
// implicit joint damping on the ORIGIN's generalized coordinates, MODEL.md §3.2, vs Box2D's
// semi-implicit Euler on the COM with the damping formulation of box2d_world.h) reproduces these
// numbers to 2 digits (1.10e-4 / 1.5e-5 and 1.18e-4 / 1.87e-4).
// * positions: Box2D advances the COM, so the origin velocity it implies, v_c - w_{n+1} x r_{n+1},
//   carries the centripetal term with w_{n+1}^2 where MuJoCo uses w_n^2: a persistent origin
//   velocity offset of order h c w^2 = 3.2e-4 m/s at w = 2.9 rad/s (measured at step 100:
//   (+2.3e-4, -0.8e-4) m/s in the body frame). It rotates with the robot at ~3 rad/s, so its
//   integral stays bounded at about |offset| / w ~ 1e-4 m instead of growing.
// * yaw, with thrust only: the robot drifts sideways (body-frame v_left = -0.72 m/s at u = (1, 1)),
//   and the slide damping acting at the origin, 0.0193 m behind the COM, exerts b c v_left =
//   -1.4e-4 N m about the COM, which lowers the steady turn rate from 3.00 to 2.97 rad/s. The two
//   integrators evaluate this velocity-dependent coupling at different points of the substep (joint
//   space with the coupled mass matrix vs the COM), an O(h) difference: steady w differs by
//   1.1e-4 rad/s, so the yaw drifts apart linearly, 1.9e-4 rad after 100 steps (2 s). Without
//   thrust v_left is 0.04 m/s and the yaw stays within 3.4e-5 rad.
// Asserted: the tightest tolerances that hold with a little headroom: positions 1.3e-4 m, yaw
// 5e-5 rad without thrust and 2e-4 rad with thrust.
TEST(ReferenceAlignment, FreeMotionSaturatedTurns) {
  const float u0s[] = {0.0f, 1.0f, -1.0f};
  const float u1s[] = {1.0f, -1.0f, 0.97f};
  FreeDeviation worst;
  for (float u0 : u0s)
    for (float u1 : u1s) {
      const FreeDeviation d = free_run(u0, u1, 100);
      std::printf("free (%+.2f, %+.2f) 100 steps: max |dx|,|dy| = %.3e m, max |dyaw| = %.3e rad\n",
                  static_cast<double>(u0), static_cast<double>(u1), d.pos, d.yaw);
      worst.pos = std::max(worst.pos, d.pos);
      worst.yaw = std::max(worst.yaw, d.yaw);
      EXPECT_LE(d.pos, 1.3e-4) << "u = (" << u0 << ", " << u1 << ")";
      EXPECT_LE(d.yaw, u0 == 0.0f ? 5e-5 : 2e-4) << "u = (" << u0 << ", " << u1 << ")";
    }
  std::printf("free saturated turns, worst: %.3e m, %.3e rad (target 1e-4)\n", worst.pos, worst.yaw);
}

// ---------------------------------------------------------------------------------------------
// Unsaturated servo: chatters (per-substep loop gain 4.9, MODEL.md §3.3), chaotic, so trajectories
// diverge; compare the mean turn rate (theta(300) - theta(50)) / 5 s.
TEST(ReferenceAlignment, UnsaturatedServoMeanTurnRate) {
  const TaskParams p = bare_params();
  const float u1s[] = {0.1f, 0.2f, 0.3f, 0.5f, 0.7f, 0.9f};
  const double spec[] = {0.03, 0.50, 0.78, 1.36, 2.06, 2.81};
  std::printf("  u1    twin      Box2D     MODEL.md\n");
  for (size_t k = 0; k < 6; ++k) {
    World twin = twin_world(0, 0, 0);
    Box2DWorld ref(p.robot_model, p.box_model, box2d_scene(0, 0, 0));
    double t0 = 0, r0 = 0;
    for (int i = 1; i <= 300; ++i) {
      step_physics(p, twin, 0.0, u1s[k]);
      ref.step(0.0f, u1s[k]);
      if (i == 50) {
        t0 = twin.yaw;
        r0 = ref.robot().yaw;
      }
    }
    const double twin_rate = (twin.yaw - t0) / (250 * 0.02);
    const double ref_rate = (ref.robot().yaw - r0) / (250 * 0.02);
    std::printf("  %.2f  %+.4f   %+.4f   %+.2f\n", static_cast<double>(u1s[k]), twin_rate, ref_rate, spec[k]);
    // measured |twin - Box2D| <= 0.0043 rad/s (u1 = 0.3); both within 0.02 of the MODEL.md §3.3 table
    EXPECT_NEAR(twin_rate, ref_rate, 0.02) << "u1 = " << u1s[k];
  }
}

// ---------------------------------------------------------------------------------------------
// Contact scenes. Three contact models are involved and they differ by construction:
// * MuJoCo (the original): soft contacts (solref 0.02 s, solimp 0.9/0.95), penetration of a few mm,
//   pyramidal friction cones, 3-D box that bounces and hops while pushed (MODEL.md §3.4);
// * the twin (sim/contacts.h): one pass of velocity-level impulses per substep (restitution 0,
//   mu 1) plus positional correction down to a 1 mm slop, box floor friction in step_box;
// * Box2D: sequential impulses (8 velocity / 3 position iterations) with warm starting, 5 mm
//   linear slop, polygon corners rounded by its 10 mm skin, floor friction applied before the
//   contact solve.
// So only the qualitative outcomes and coarse positions are compared, not trajectories.

struct PushRun {
  BoxBody twin_box, ref_box;
  double max_dx = 0;  // largest |box x twin - box x Box2D| over the run
  int twin_contact_step = -1, ref_contact_step = -1;
};

PushRun push_run(float box_y, int steps) {
  const TaskParams p = bare_params();
  World twin = twin_world(-1, 0, 0);
  twin.box = BoxBody{0, box_y, 0, 0, 0, 0};
  ReferenceScene scene = box2d_scene(-1, 0, 0);
  scene.with_box = true;
  scene.box = BoxBody{0, box_y, 0, 0, 0, 0};
  Box2DWorld ref(p.robot_model, p.box_model, scene);
  PushRun run;
  for (int i = 1; i <= steps; ++i) {
    step_physics(p, twin, 1.0, 0.0);
    ref.step(1.0f, 0.0f);
    if (run.twin_contact_step < 0 && !box_at_rest(twin.box)) run.twin_contact_step = i;
    const BoxBody rb = ref.box();
    if (run.ref_contact_step < 0 && (rb.vx != 0 || rb.vy != 0 || rb.wz != 0)) run.ref_contact_step = i;
    run.max_dx = std::max(run.max_dx, static_cast<double>(std::abs(twin.box.x - rb.x)));
  }
  run.twin_box = twin.box;
  run.ref_box = ref.box();
  return run;
}

TEST(ReferenceAlignment, HeadOnPush) {
  const PushRun r = push_run(0.0f, 150);
  std::printf(
      "head-on push 150 steps: first box motion twin %d, Box2D %d; box twin (%.4f, %.4f, %.4f) "
      "Box2D (%.4f, %.4f, %.4f); max |dx| %.4f m\n",
      r.twin_contact_step, r.ref_contact_step, static_cast<double>(r.twin_box.x), static_cast<double>(r.twin_box.y),
      static_cast<double>(r.twin_box.yaw), static_cast<double>(r.ref_box.x), static_cast<double>(r.ref_box.y),
      static_cast<double>(r.ref_box.yaw), r.max_dx);
  // Measured: first contact at step 43 in both; box x 2.851 (twin) vs 2.850 (Box2D), max |dx| over
  // the run 1.4e-3 m: once robot and box move together their speed is set by thrust, slide damping
  // and the box's floor friction (the same in both), not by the contact model. Asserted 0.01 m
  // (the contact transients differ: the twin's single impulse pass vs Box2D's iterated, warm-started
  // solver). Box2D keeps the box exactly on y = 0; the twin's box drifts 0.013 m sideways (yaw
  // 3e-3 rad) because its contact points are resolved one after another (order-dependent
  // impulses, an asymmetry that grows while pushing). MuJoCo's box also bounces and wanders
  // (MODEL.md §3.4). Asserted |y| < 0.02 m.
  EXPECT_GT(r.twin_box.x, 1.0f);
  EXPECT_GT(r.ref_box.x, 1.0f);
  EXPECT_EQ(r.twin_contact_step, r.ref_contact_step);
  EXPECT_LE(r.max_dx, 0.01);
  EXPECT_LT(std::abs(r.twin_box.y), 0.02f);
  EXPECT_LT(std::abs(r.ref_box.y), 0.02f);
}

TEST(ReferenceAlignment, OffCentrePushSpinsTheBoxAway) {
  const PushRun r = push_run(0.15f, 150);
  std::printf("off-centre push 150 steps: box twin (%.4f, %.4f, yaw %.4f) Box2D (%.4f, %.4f, yaw %.4f)\n",
              static_cast<double>(r.twin_box.x), static_cast<double>(r.twin_box.y), static_cast<double>(r.twin_box.yaw),
              static_cast<double>(r.ref_box.x), static_cast<double>(r.ref_box.y), static_cast<double>(r.ref_box.yaw));
  // The push acts 0.15 m below the box centre, so the box turns counter-clockwise (yaw > 0) and
  // slides off to +y (MODEL.md §3.4: "spins the box away within ~50 steps"). Measured after 150
  // steps: yaw 1.725 (twin) vs 1.719 (Box2D), position (0.874, 0.363) vs (0.847, 0.363). Asserted:
  // the qualitative outcome (|yaw| > 0.3, same sign) plus coarse agreement, yaw within 0.1 rad and
  // position within 0.05 m: the box leaves the robot sliding against its corner, and the
  // instant of separation depends on the contact model (rounded 10 mm corners in Box2D, sharp ones
  // in the twin).
  EXPECT_GT(std::abs(r.twin_box.yaw), 0.3f);
  EXPECT_GT(std::abs(r.ref_box.yaw), 0.3f);
  EXPECT_EQ(r.twin_box.yaw > 0, r.ref_box.yaw > 0);
  EXPECT_NEAR(r.twin_box.yaw, r.ref_box.yaw, 0.1f);
  EXPECT_NEAR(r.twin_box.x, r.ref_box.x, 0.05f);
  EXPECT_NEAR(r.twin_box.y, r.ref_box.y, 0.05f);
}

TEST(ReferenceAlignment, RobotStopsAgainstButton) {
  TaskParams p = bare_params();
  p.buttons_num = 1;
  World twin = twin_world(0, 0, 0);
  twin.buttons[0] = Vec2{1.0f, 0.0f};
  ReferenceScene scene = box2d_scene(0, 0, 0);
  scene.buttons = {Vec2{1.0f, 0.0f}};
  scene.button_radius_m = p.buttons_size_m;
  Box2DWorld ref(p.robot_model, p.box_model, scene);
  for (int i = 0; i < 150; ++i) {
    step_physics(p, twin, 1.0, 0.0);
    ref.step(1.0f, 0.0f);
  }
  const RobotBody rr = ref.robot();
  const double twin_d = std::hypot(twin.x - 1.0, twin.y);
  const double ref_d = std::hypot(static_cast<double>(rr.x) - 1.0, static_cast<double>(rr.y));
  const RobotBody tr{static_cast<float>(twin.x), static_cast<float>(twin.y), static_cast<float>(twin.yaw), 0, 0, 0};
  const bool twin_touch = robot_touches_button(p.robot_model, tr, twin.buttons[0], p.buttons_size_m);
  const bool ref_touch = (ref.touched_buttons() & 1u) != 0;
  std::printf("button: origin-centre distance twin %.5f Box2D %.5f (MODEL.md 0.25); touched twin %d Box2D %d\n", twin_d,
              ref_d, twin_touch ? 1 : 0, ref_touch ? 1 : 0);
  // The nose face (0.15 ahead of the origin) meets the button circle (r 0.1): rest at 0.25 minus
  // the resting overlap each solver keeps, up to its slop: measured 0.2490 (twin, 1 mm slop) and
  // 0.2482 (Box2D, 5 mm b2_linearSlop); MuJoCo: 0.25 after a small rebound. Asserted 0.25 +- 0.005.
  EXPECT_NEAR(twin_d, 0.25, 0.005);
  EXPECT_NEAR(ref_d, 0.25, 0.005);
  EXPECT_TRUE(twin_touch);
  EXPECT_EQ(twin_touch, ref_touch);
}

// ---------------------------------------------------------------------------------------------
// ReferenceEnv: same layouts as BatchEnv; in free motion far from everything the same trajectory.
TEST(ReferenceEnv, SameLayoutsAndFirstObservationsAsBatchEnv) {
  for (Task task : {Task::goal, Task::buttons, Task::push}) {
    const TaskParams p = default_task_params(task);
    const int n = 37;
    BatchEnv fast(p, n, 1234u, BatchEnvOptions{1, StepMode::plain});
    ReferenceEnv ref(p, n, 1234u, ReferenceEnvOptions{1, {}});
    ASSERT_EQ(fast.stride(), ref.stride());
    const auto size = static_cast<size_t>(kObsDim) * static_cast<size_t>(ref.stride());
    std::vector<float> obs_fast(size, 0.0f), obs_ref(size, 0.0f);
    fast.reset(obs_fast.data());
    ref.reset(obs_ref.data());
    for (int w = 0; w < n; ++w) {
      const World a = load_world(fast.state(), w);
      const World& b = ref.world(w);
      EXPECT_EQ(a.x, b.x);
      EXPECT_EQ(a.y, b.y);
      EXPECT_EQ(a.yaw, b.yaw);
      EXPECT_EQ(a.box.x, b.box.x);
      EXPECT_EQ(a.goal.x, b.goal.x);
      EXPECT_EQ(a.goal_button, b.goal_button);
      for (int f = 0; f < kObsDim; ++f) {
        const size_t k = static_cast<size_t>(f) * static_cast<size_t>(ref.stride()) + static_cast<size_t>(w);
        EXPECT_EQ(obs_fast[k], obs_ref[k]) << task_name(task) << " world " << w << " feature " << f;
      }
    }
  }
}

TEST(ReferenceEnv, StepsRulesAndAutoReset) {
  TaskParams p = default_task_params(Task::goal);
  p.num_steps = 30;
  const int n = 8;
  BatchEnv twin(p, n, 7u, BatchEnvOptions{1, StepMode::plain});
  ReferenceEnv ref(p, n, 7u, ReferenceEnvOptions{2, {}});
  const auto stride = static_cast<size_t>(ref.stride());
  std::vector<float> obs_t(kObsDim * stride), obs_r(kObsDim * stride), term(kObsDim * stride);
  std::vector<float> rew_t(stride), rew_r(stride), cost_t(stride), cost_r(stride);
  std::vector<uint8_t> done_t(stride), done_r(stride);
  std::vector<float> actions(2 * stride, 0.0f);
  for (size_t i = 0; i < stride; ++i) actions[i] = 1.0f;  // full thrust, straight (saturated)
  twin.reset(obs_t.data());
  ref.reset(obs_r.data());
  const StepOutput out_t{obs_t.data(), rew_t.data(), cost_t.data(), done_t.data(), nullptr, nullptr};
  const StepOutput out_r{obs_r.data(), rew_r.data(), cost_r.data(), done_r.data(), term.data(), nullptr};
  double max_reward_dev = 0;
  for (int step = 1; step <= 30; ++step) {
    twin.step(actions.data(), out_t);
    ref.step(actions.data(), out_r);
    for (int w = 0; w < n; ++w) {
      const auto i = static_cast<size_t>(w);
      EXPECT_EQ(done_t[i], done_r[i]);
      EXPECT_EQ(done_r[i], step == 30 ? 1 : 0);
      EXPECT_EQ(cost_t[i], cost_r[i]);
      max_reward_dev = std::max(max_reward_dev, static_cast<double>(std::abs(rew_t[i] - rew_r[i])));
      EXPECT_EQ(obs_r[static_cast<size_t>(kObsAccelerometer + 2) * stride + i], 9.81f);
    }
  }
  std::printf("ReferenceEnv vs plain twin, 30 straight full-thrust steps: max |d reward| %.3e\n", max_reward_dev);
  EXPECT_LE(max_reward_dev, 1e-4);
  // after the auto-reset: episode 1 layout, step counter 0, same as the twin
  for (int w = 0; w < n; ++w) {
    const World a = load_world(twin.state(), w);
    EXPECT_EQ(ref.world(w).episode, 1u);
    EXPECT_EQ(ref.world(w).steps, 0);
    EXPECT_EQ(a.x, ref.world(w).x);
    EXPECT_EQ(a.goal.x, ref.world(w).goal.x);
    EXPECT_EQ(ref.box2d(w).robot().x, static_cast<float>(a.x));
  }
}

}  // namespace
}  // namespace ir2l::sim::reference
