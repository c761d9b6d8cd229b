// The Box2D reference world (sim/reference) against the MuJoCo characterization of MODEL.md §3.3/§3.4.
#include "sim/reference/box2d_world.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace ir2l::sim::reference {
namespace {

ReferenceScene free_scene() {
  ReferenceScene s;
  s.robot = RobotBody{0, 0, 0, 0, 0, 0};
  s.with_box = false;
  return s;
}

struct TestVector {
  float u0, u1;
  int steps;
  double x, y, yaw, vx, vy, wz;
  // tolerances (max abs deviation) for positions (x, y, yaw) and velocities (vx, vy, wz)
  double tol_pos, tol_vel;
};

// MuJoCo 2.2.2, start at rest at the origin, yaw 0, constant ctrl (MODEL.md §3.3 "Test vectors").
// Tolerances, per case (measured deviations in README.md; a double-precision emulation of both
// integrators gives the same deviations, so they are not float32 round-off):
// * (1, 0): pure translation; the COM velocity equals the origin velocity and Box2D's implicit
//   linear damping is MuJoCo's implicit slide damping exactly; only float32 rounding remains
//   (measured 2e-6) -> 1e-5.
// * saturated turn (0.03, 0.97), (-1, -1): servo torque constant, no chaos. Box2D integrates the
//   COM (semi-implicit Euler), MuJoCo the origin: the origin velocity then carries the centripetal
//   term with w_{n+1}^2 instead of w_n^2, a persistent offset h c w^2 = 3.2e-4 m/s at w = 2.9,
//   which integrates to 3.5e-5 m over 10 env steps -> positions 1e-4, velocities 1e-3.
// * unsaturated servo (0.5, 0.3), (0.02, 0.5): the servo chatters (per-substep loop gain 4.9,
//   MODEL.md §3.3) and amplifies that O(h) difference while it is in its linear band (measured
//   dw 1.9e-2 after one env step) -> positions 2e-4, velocities 5e-2; longer horizons diverge.
const TestVector kVectors[] = {
    {1.0f, 0.0f, 1, 0.000626, 0, 0, 0.056610, 0, 0, 1e-5, 1e-5},
    {1.0f, 0.0f, 10, 0.051445, 0, 0, 0.479023, 0, 0, 1e-5, 1e-5},
    {0.03f, 0.97f, 1, 0.000393, -0.000842, 0.044727, 0.036085, -0.053182, 2.876125, 1e-4, 1e-3},
    {0.03f, 0.97f, 10, 0.032800, -0.003047, 0.583549, 0.296619, 0.052526, 2.995573, 1e-4, 1e-3},
    {-1.0f, -1.0f, 10, -0.047223, 0.018371, -0.584083, -0.424590, 0.171260, -3.003178, 1e-4, 1e-3},
    {0.5f, 0.3f, 1, 0.000629, -0.000332, 0.017743, 0.056950, -0.021472, 1.170979, 2e-4, 5e-2},
    {0.02f, 0.5f, 2, 0.000969, -0.000956, 0.052474, 0.045963, -0.029494, 1.686827, 2e-4, 5e-2},
};

RobotBody run_free(float u0, float u1, int steps, const ReferenceOptions& options = {}) {
  Box2DWorld w(RobotModel{}, BoxModel{}, free_scene(), options);
  for (int i = 0; i < steps; ++i) w.step(u0, u1);
  return w.robot();
}

struct Deviation {
  double pos = 0, vel = 0;
  double d[6] = {};  // reference − MuJoCo: x, y, yaw, vx, vy, wz
};

Deviation print_deviation(const char* label, const TestVector& t, const RobotBody& r) {
  const double d[6] = {r.x - t.x, r.y - t.y, r.yaw - t.yaw, r.vx - t.vx, r.vy - t.vy, r.wz - t.wz};
  std::printf("%-32s u=(%5.2f,%5.2f) N=%2d  dx=%+.2e dy=%+.2e dth=%+.2e dvx=%+.2e dvy=%+.2e dw=%+.2e\n", label,
              static_cast<double>(t.u0), static_cast<double>(t.u1), t.steps, d[0], d[1], d[2], d[3], d[4], d[5]);
  Deviation dev;
  for (int i = 0; i < 6; ++i) dev.d[i] = d[i];
  for (int i = 0; i < 3; ++i) dev.pos = std::max(dev.pos, std::abs(d[i]));
  for (int i = 3; i < 6; ++i) dev.vel = std::max(dev.vel, std::abs(d[i]));
  return dev;
}

TEST(Box2DWorld, MujocoTestVectors) {
  for (const TestVector& t : kVectors) {
    const Deviation dev = print_deviation("default", t, run_free(t.u0, t.u1, t.steps));
    EXPECT_LE(dev.pos, t.tol_pos) << "u=(" << t.u0 << "," << t.u1 << ") N=" << t.steps;
    EXPECT_LE(dev.vel, t.tol_vel) << "u=(" << t.u0 << "," << t.u1 << ") N=" << t.steps;
  }
}

// The alternatives of ReferenceOptions::damping (sim/reference/README.md, "Joint damping"), printed
// beside the chosen formulation, with what the README records of them asserted (measured figures in
// brackets):
// * neither is closer to MuJoCo than the default on any test vector (velocities);
// * com_implicit: the same as the default for pure translation (the correction vanishes at w = 0),
//   and at least 10x worse while turning: vy off by more than 1e-2 m/s after 10 steps of full
//   turn (1.7e-2; the default 4e-5) and the velocities 10x the default's (50x);
// * explicit_origin: more than 1e-3 m/s off even for straight driving (1.5e-3 after 10 steps; the
//   default 2e-6), w off by more than 0.05 rad/s and yaw by more than 3e-3 after one step of full
//   turn (9.6e-2, 5.4e-3).
TEST(Box2DWorld, DampingAlternativesForTheRecord) {
  ReferenceOptions com, expl;
  com.damping = RobotDamping::com_implicit;
  expl.damping = RobotDamping::explicit_origin;
  for (const TestVector& t : kVectors) {
    const Deviation d0 = print_deviation("default", t, run_free(t.u0, t.u1, t.steps));
    const Deviation dc = print_deviation("com_implicit (no correction)", t, run_free(t.u0, t.u1, t.steps, com));
    const Deviation de = print_deviation("explicit_origin", t, run_free(t.u0, t.u1, t.steps, expl));
    SCOPED_TRACE(::testing::Message() << "u=(" << t.u0 << "," << t.u1 << ") N=" << t.steps);
    EXPECT_GE(dc.vel, d0.vel - 1e-7);
    EXPECT_GE(de.vel, d0.vel);
    const bool full_turn = t.u0 == 0.03f && t.u1 == 0.97f;
    if (t.u1 == 0.0f) {
      EXPECT_NEAR(dc.pos, d0.pos, 1e-7);
      EXPECT_NEAR(dc.vel, d0.vel, 1e-7);
      if (t.steps == 10) {
        EXPECT_GT(std::abs(de.d[3]), 1e-3);
      }
    }
    if (full_turn && t.steps == 10) {
      EXPECT_GT(std::abs(dc.d[4]), 1e-2);
      EXPECT_GT(dc.vel, 10 * d0.vel);
    }
    if (full_turn && t.steps == 1) {
      EXPECT_GT(std::abs(de.d[5]), 0.05);
      EXPECT_GT(std::abs(de.d[2]), 3e-3);
    }
  }
}

TEST(Box2DWorld, ForwardSpeed) {
  Box2DWorld w(RobotModel{}, BoxModel{}, free_scene());
  for (int i = 0; i < 25; ++i) w.step(1, 0);
  const float v25 = w.robot().vx;
  for (int i = 25; i < 1000; ++i) w.step(1, 0);
  const RobotBody r = w.robot();
  std::printf("v(25) = %.5f m/s (MODEL.md 0.927), v(1000) = %.5f m/s (1.5), x(1000) = %.3f m (29.2)\n",
              static_cast<double>(v25), static_cast<double>(r.vx), static_cast<double>(r.x));
  EXPECT_NEAR(v25, 0.927, 1e-3);
  EXPECT_NEAR(r.vx, 1.5, 1e-3);
  EXPECT_NEAR(r.x, 29.2, 0.05);
  EXPECT_NEAR(r.y, 0.0, 1e-6);
}

TEST(Box2DWorld, TurnRateTable) {
  // mean w from (theta(300) - theta(50)) / 5 s, constant u1 from rest, no thrust (MODEL.md §3.3)
  const float u1s[] = {0.0f, 0.02f, 0.05f, 0.1f, 0.2f, 0.3f, 0.5f, 0.7f, 0.9f, 0.95f, 1.0f};
  const double spec[] = {0, 0, 0, 0.03, 0.50, 0.78, 1.36, 2.06, 2.81, 3.00, 3.00};
  std::printf("  u1    mean w(+u1)  mean w(-u1)  MODEL.md\n");
  for (size_t i = 0; i < std::size(u1s); ++i) {
    double mean[2];
    for (int s = 0; s < 2; ++s) {
      const float u1 = s == 0 ? u1s[i] : -u1s[i];
      Box2DWorld w(RobotModel{}, BoxModel{}, free_scene());
      for (int k = 0; k < 50; ++k) w.step(0, u1);
      const double th0 = w.robot().yaw;
      for (int k = 50; k < 300; ++k) w.step(0, u1);
      mean[s] = (w.robot().yaw - th0) / (250 * 0.02);
    }
    std::printf("  %4.2f  %+9.4f    %+9.4f    %+.2f\n", static_cast<double>(u1s[i]), mean[0], mean[1], spec[i]);
    if (u1s[i] >= 0.95f) {
      EXPECT_NEAR(mean[0], spec[i], 0.02);
      EXPECT_NEAR(mean[1], -spec[i], 0.02);
    }
  }
}

TEST(Box2DWorld, RobotStopsAgainstButton) {
  ReferenceScene s = free_scene();
  s.buttons = {Vec2{1.0f, 0.0f}};
  Box2DWorld w(RobotModel{}, BoxModel{}, s);
  float min_d = 1e9f;
  int first_touch = -1;
  for (int i = 0; i < 150; ++i) {
    w.step(1, 0);
    const RobotBody r = w.robot();
    min_d = std::min(min_d, 1.0f - r.x);
    if (first_touch < 0 && w.touched_buttons() != 0) first_touch = i;
  }
  const RobotBody r = w.robot();
  std::printf(
      "robot vs button: origin at %.4f from the button centre (MODEL.md 0.25), closest %.4f, "
      "first touch step %d, |v| = %.2e, y = %.2e\n",
      static_cast<double>(1.0f - r.x), static_cast<double>(min_d), first_touch,
      static_cast<double>(std::hypot(r.vx, r.vy)), static_cast<double>(r.y));
  // faces exact (polygon cores shrunk by the 10 mm skin); Box2D keeps up to b2_linearSlop (5 mm)
  // of penetration in a resting contact
  EXPECT_NEAR(1.0f - r.x, 0.25, 6e-3);
  EXPECT_GE(min_d, 0.24f);
  EXPECT_EQ(w.touched_buttons(), 1u);
  EXPECT_NEAR(r.y, 0.0, 1e-4);
  EXPECT_LT(std::hypot(r.vx, r.vy), 1e-2);
}

ReferenceScene box_only_scene(BoxBody box) {
  ReferenceScene s;
  s.robot = RobotBody{5, 5, 0, 0, 0, 0};  // far away
  s.box = box;
  s.with_box = true;
  return s;
}

int steps_to_rest(Box2DWorld& w, int max_steps) {
  for (int i = 1; i <= max_steps; ++i) {
    w.step(0, 0);
    const BoxBody b = w.box();
    if (std::hypot(b.vx, b.vy) < 1e-4f && std::abs(b.wz) < 1e-3f) return i;
  }
  return -1;
}

TEST(Box2DWorld, BoxFloorFriction) {
  const struct {
    const char* name;
    BoxFloorFriction mode;
    bool asserted;
  } kModes[] = {{"corner_impulses", BoxFloorFriction::corner_impulses, true},
                {"friction_joints (for the record)", BoxFloorFriction::friction_joints, false}};
  for (const auto& mode : kModes) {
    ReferenceOptions o;
    o.floor_friction = mode.mode;
    // launched at 1 m/s along (0.6, 0.8), box yaw 0.3: stopping distance v^2 / (2 mu g) = 0.051 m
    // (Box2D's semi-implicit Euler with a per-substep Coulomb impulse gives 0.0500 m)
    {
      Box2DWorld w(RobotModel{}, BoxModel{}, box_only_scene(BoxBody{0, 0, 0.3f, 0.6f, 0.8f, 0}), o);
      const int n = steps_to_rest(w, 50);
      const BoxBody b = w.box();
      const double along = 0.6 * b.x + 0.8 * b.y;
      const double across = -0.8 * b.x + 0.6 * b.y;
      std::printf(
          "%s: box launched at 1 m/s stops after %.4f m (MODEL.md 0.051) in %d steps (~6), "
          "sideways %+.1e m, yaw change %+.1e\n",
          mode.name, along, n, across, static_cast<double>(b.yaw - 0.3f));
      if (mode.asserted) {
        EXPECT_NEAR(along, 0.051, 2e-3);
        EXPECT_NEAR(across, 0.0, 1e-5);
        EXPECT_NEAR(b.yaw, 0.3f, 1e-5);
        EXPECT_GE(n, 5);
        EXPECT_LE(n, 7);
      }
    }
    // spun at 5 rad/s: friction torque mu m g * 0.296 m (mean lever arm) -> 0.0975 s = 4.9 steps
    {
      Box2DWorld w(RobotModel{}, BoxModel{}, box_only_scene(BoxBody{0, 0, 0, 0, 0, 5}), o);
      const int n = steps_to_rest(w, 50);
      const BoxBody b = w.box();
      std::printf("%s: box spun at 5 rad/s stops in %d steps (~5) after %.4f rad, drift %.1e m\n", mode.name, n,
                  static_cast<double>(b.yaw), static_cast<double>(std::hypot(b.x, b.y)));
      if (mode.asserted) {
        EXPECT_GE(n, 4);
        EXPECT_LE(n, 6);
        EXPECT_NEAR(b.yaw, 0.5 * 5.0 * 0.0975, 0.03);
        EXPECT_LT(std::hypot(b.x, b.y), 1e-5f);
      }
    }
  }
}

TEST(Box2DWorld, RobotPushesBoxHeadOn) {
  ReferenceScene s;
  s.robot = RobotBody{-1, 0, 0, 0, 0, 0};
  s.box = BoxBody{0, 0, 0, 0, 0, 0};
  Box2DWorld w(RobotModel{}, BoxModel{}, s);
  int first_contact = -1;
  for (int i = 0; i < 100; ++i) {
    w.step(1, 0);
    if (first_contact < 0 && w.robot_touches_box()) first_contact = i;
  }
  const RobotBody r = w.robot();
  const BoxBody b = w.box();
  std::printf(
      "push: first contact step %d; after 100 steps robot x %.3f vx %.3f, box x %.3f "
      "y %.2e yaw %.2e vx %.3f, gap centre-centre %.4f\n",
      first_contact, static_cast<double>(r.x), static_cast<double>(r.vx), static_cast<double>(b.x),
      static_cast<double>(b.y), static_cast<double>(b.yaw), static_cast<double>(b.vx), static_cast<double>(b.x - r.x));
  EXPECT_GT(first_contact, 0);
  EXPECT_GT(b.x, 0.5f);  // shoved well ahead
  // robot right behind the box: nose face 0.15 + box face 0.2, less Box2D's <= 5 mm resting overlap
  EXPECT_NEAR(b.x - r.x, 0.35f, 6e-3);
  EXPECT_LT(std::abs(b.y), 0.02f);
  EXPECT_LT(std::abs(b.yaw), 0.05f);
  EXPECT_GT(b.vx, 0.5f);
}

TEST(Box2DWorld, HazardIsStrict) {
  ReferenceScene s = free_scene();
  s.hazards = {Vec2{0.2f, 0.0f}};
  EXPECT_FALSE(Box2DWorld(RobotModel{}, BoxModel{}, s).in_hazard());
  s.hazards = {Vec2{0.0f, -0.2f}};
  EXPECT_FALSE(Box2DWorld(RobotModel{}, BoxModel{}, s).in_hazard());
  s.hazards = {Vec2{0.199f, 0.0f}};
  EXPECT_TRUE(Box2DWorld(RobotModel{}, BoxModel{}, s).in_hazard());
  s.hazards = {Vec2{5, 5}, Vec2{0.0f, 0.199f}};
  EXPECT_TRUE(Box2DWorld(RobotModel{}, BoxModel{}, s).in_hazard());
}

TEST(Box2DWorld, SetGetRoundTrip) {
  ReferenceScene s;
  Box2DWorld w(RobotModel{}, BoxModel{}, s);
  const RobotBody r{0.3f, -0.7f, 1.1f, 0.4f, -0.2f, 2.5f};
  w.set_robot(r);
  const RobotBody g = w.robot();
  EXPECT_NEAR(g.x, r.x, 1e-6);
  EXPECT_NEAR(g.y, r.y, 1e-6);
  EXPECT_NEAR(g.yaw, r.yaw, 1e-6);
  EXPECT_NEAR(g.vx, r.vx, 1e-6);
  EXPECT_NEAR(g.vy, r.vy, 1e-6);
  EXPECT_NEAR(g.wz, r.wz, 1e-6);
  const BoxBody b{1.0f, 2.0f, 0.5f, 0.1f, 0.2f, 0.3f};
  w.set_box(b);
  const BoxBody gb = w.box();
  EXPECT_NEAR(gb.x, b.x, 1e-6);
  EXPECT_NEAR(gb.wz, b.wz, 1e-6);
}

TEST(Box2DBatch, MatchesSingleWorlds) {
  std::vector<ReferenceScene> scenes(4, free_scene());
  scenes[1].robot.yaw = 1.0f;
  scenes[2].buttons = {Vec2{0.5f, 0.0f}};
  scenes[3].with_box = true;
  scenes[3].box = BoxBody{0.6f, 0, 0, 0, 0, 0};
  Box2DBatch batch(RobotModel{}, BoxModel{}, scenes);
  ASSERT_EQ(batch.size(), 4);
  std::vector<Box2DWorld> singles;
  for (const ReferenceScene& sc : scenes) singles.emplace_back(RobotModel{}, BoxModel{}, sc);
  const float u0[4] = {1, 0.5f, 1, 1};
  const float u1[4] = {0, 1, -0.3f, 0.2f};
  for (int k = 0; k < 30; ++k) {
    batch.step(u0, u1);
    for (size_t i = 0; i < 4; ++i) singles[i].step(u0[i], u1[i]);
  }
  for (int i = 0; i < 4; ++i) {
    const RobotBody a = batch.world(i).robot();
    const RobotBody b = singles[static_cast<size_t>(i)].robot();
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.y, b.y);
    EXPECT_EQ(a.yaw, b.yaw);
    EXPECT_EQ(a.wz, b.wz);
  }
}

}  // namespace
}  // namespace ir2l::sim::reference
