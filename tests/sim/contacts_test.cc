// Contacts of the Point robot, the box and the buttons (sim/contacts.h, MODEL.md §3.4): box floor
// friction against the measured MuJoCo figures, robot-button stops, robot pushing the box,
// momentum conservation of the impulses, the broad phase's conservativeness.
#include "sim/contacts.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "sim/robot_dynamics.h"
#include "sim/task_params.h"
#include "sim/task_rules.h"

namespace ir2l::sim {
namespace {

constexpr float kH = 0.002f;
constexpr int kSubsteps = 10;
constexpr float kG = 9.81f;
constexpr float kButtonR = 0.1f;

// The production substep, in the batch step's order (sim/task_rules.h step_physics): the free robot
// by sim/robot_dynamics.h's robot_substep on the double state sim::World keeps, then the contact
// pass contact_substep (the moving box's floor friction and integration, then the contacts when the
// robot is near the box or a button or the box moves; its float corrections added to the double
// state). The scene's buttons and models are those of the World below.
struct World {
  RobotModel rm;
  BoxModel bm;
  double x = 0, y = 0, yaw = 0, vx = 0, vy = 0, wz = 0;  // the robot
  BoxBody box{100, 100, 0, 0, 0, 0};
  Vec2 buttons[4];
  int num_buttons = 0;
  uint32_t touched = 0;  // OR over the last env step
  bool robot_box = false;

  RobotBody robot() const {
    return {static_cast<float>(x),  static_cast<float>(y),  static_cast<float>(yaw),
            static_cast<float>(vx), static_cast<float>(vy), static_cast<float>(wz)};
  }
  void set_robot(const RobotBody& r) {
    x = r.x;
    y = r.y;
    yaw = r.yaw;
    vx = r.vx;
    vy = r.vy;
    wz = r.wz;
  }
  TaskParams params() const {
    static const TaskParams base = default_task_params(Task::push);
    TaskParams p = base;
    p.robot_model = rm;
    p.box_model = bm;
    p.buttons_num = num_buttons;
    p.buttons_size_m = kButtonR;
    return p;
  }
  void substep(float u0, float u1) {
    robot_substep(robot_system(rm, true), rm.substep_s, robot_control(rm, u0, u1), std::cos(yaw), std::sin(yaw), x, y,
                  yaw, vx, vy, wz);
    ContactResult res;
    contact_substep(params(), x, y, yaw, vx, vy, wz, box, buttons, &res);
    touched |= res.touched_buttons;
    robot_box = robot_box || res.robot_box;
  }
  void env_step(float u0, float u1) {
    touched = 0;
    robot_box = false;
    for (int k = 0; k < kSubsteps; ++k) substep(u0, u1);
  }
  float max_depth() const {
    ContactPoint pts[kMaxContacts];
    const int n = collect_contacts(rm, bm, robot(), box, buttons, num_buttons, kButtonR, pts, kMaxContacts);
    float d = -1.0f;
    for (int i = 0; i < n; ++i) d = std::max(d, pts[i].depth);
    return d;
  }
};

float hypotf2(float x, float y) { return std::sqrt(x * x + y * y); }

// ---- the production integrator against MODEL.md §3.3's MuJoCo vectors ---------------------------

TEST(ContactsTestRobot, FreeSubstepMatchesMujocoVectors) {
  World w;
  for (int s = 0; s < 10; ++s) w.env_step(1.0f, 0.0f);
  // the vectors have 6 decimals (rounding 5e-7); measured deviations 1e-7 .. 5e-7
  EXPECT_NEAR(w.robot().x, 0.051445f, 1e-6f);
  EXPECT_NEAR(w.robot().vx, 0.479023f, 1e-6f);
  std::printf("[ measured ] (1, 0), 10 steps: dx %.2e, dvx %.2e\n", w.robot().x - 0.051445, w.robot().vx - 0.479023);
  World t;
  t.env_step(0.03f, 0.97f);
  std::printf("[ measured ] (0.03, 0.97), 1 step: dx %.2e, dy %.2e, dyaw %.2e, dwz %.2e\n", t.robot().x - 0.000393,
              t.robot().y + 0.000842, t.robot().yaw - 0.044727, t.robot().wz - 2.876125);
  EXPECT_NEAR(t.robot().x, 0.000393f, 1e-6f);
  EXPECT_NEAR(t.robot().y, -0.000842f, 1e-6f);
  EXPECT_NEAR(t.robot().yaw, 0.044727f, 1e-6f);
  EXPECT_NEAR(t.robot().wz, 2.876125f, 1e-6f);
}

// ---- box floor friction ---------------------------------------------------------------------------

// MuJoCo: a box launched at 1 m/s stops after 0.051 m (v^2 / 2 mu g) in ~6 env steps.
// Tolerance: distance ±10 %, stop within 5..7 env steps; no spurious turn or side drift.
TEST(ContactsTestBox, SlideStopsLikeMujoco) {
  const BoxModel bm;
  for (float yaw : {0.0f, 0.3f, 1.1f, -2.5f}) {
    for (float dir : {0.0f, 0.7f, 2.0f}) {
      BoxBody box{0.5f, -0.25f, yaw, std::cos(dir), std::sin(dir), 0};
      int substeps = 0;
      while (!box_at_rest(box) && substeps < 10000) {
        step_box(bm, kG, box, kH);
        ++substeps;
      }
      const float dx = box.x - 0.5f, dy = box.y + 0.25f;
      const float along = dx * std::cos(dir) + dy * std::sin(dir);
      const float across = -dx * std::sin(dir) + dy * std::cos(dir);
      const int env_steps = (substeps + kSubsteps - 1) / kSubsteps;
      EXPECT_NEAR(along, 0.051f, 0.0051f) << "yaw " << yaw << " dir " << dir;
      EXPECT_LT(std::fabs(across), 1e-3f);
      EXPECT_LT(std::fabs(box.yaw - yaw), 2e-3f);
      EXPECT_GE(env_steps, 5);
      EXPECT_LE(env_steps, 7);
      if (yaw == 0.0f && dir == 0.0f) {
        std::printf("[ measured ] slide 1 m/s: %.4f m in %d substeps (%d env steps)\n", along, substeps, env_steps);
      }
    }
  }
}

// MuJoCo: a box spun at 5 rad/s stops in ~5 env steps (friction torque mu m g x 0.296 m).
// Tolerance: 4..6 env steps; the centre stays put.
TEST(ContactsTestBox, SpinStopsLikeMujoco) {
  const BoxModel bm;
  for (float w0 : {5.0f, -5.0f}) {
    BoxBody box{0.0f, 0.0f, 0.4f, 0, 0, w0};
    int substeps = 0;
    while (!box_at_rest(box) && substeps < 10000) {
      step_box(bm, kG, box, kH);
      ++substeps;
    }
    const int env_steps = (substeps + kSubsteps - 1) / kSubsteps;
    EXPECT_GE(env_steps, 4);
    EXPECT_LE(env_steps, 6);
    EXPECT_LT(hypotf2(box.x, box.y), 1e-4f);
    std::printf("[ measured ] spin %.0f rad/s: turned %.4f rad, %d substeps (%d env steps)\n", w0, box.yaw - 0.4f,
                substeps, env_steps);
  }
}

TEST(ContactsTestBox, ComesExactlyToRestAndSleeps) {
  const BoxModel bm;
  BoxBody box{0.1f, 0.2f, 0.3f, 0.3f, -0.2f, 2.0f};
  int substeps = 0;
  while (!box_at_rest(box) && substeps < 1000) {
    step_box(bm, kG, box, kH);
    ++substeps;
  }
  ASSERT_TRUE(box_at_rest(box));
  EXPECT_LT(substeps, 200);
  const BoxBody before = box;
  for (int k = 0; k < 100; ++k) step_box(bm, kG, box, kH);
  EXPECT_EQ(std::memcmp(&before, &box, sizeof box), 0);
}

// a slow push below the friction limit does not move the box after the substep it was given
TEST(ContactsTestBox, SmallVelocityIsStoppedInOneSubstep) {
  const BoxModel bm;
  BoxBody box{0, 0, 0.2f, 0.008f, 0.004f, 0.03f};  // within one substep of friction (mu g h = 0.0196 m/s)
  step_box(bm, kG, box, kH);
  EXPECT_TRUE(box_at_rest(box));
}

// ---- robot against buttons ------------------------------------------------------------------------

// MuJoCo: the nose hits first, the robot centre stops 0.25 from the button centre.
TEST(ContactsTestButton, HeadOnStopsAtTheNose) {
  World w;
  w.buttons[0] = Vec2{0.8f, 0.0f};
  w.num_buttons = 1;
  float min_dist = 1e9f, max_speed = 0;
  bool touched = false;
  for (int s = 0; s < 150; ++s) {
    w.env_step(1.0f, 0.0f);
    min_dist = std::min(min_dist, w.buttons[0].x - w.robot().x);
    max_speed = std::max(max_speed, w.robot().vx);
    touched = touched || (w.touched & 1u);
  }
  const float dist = w.buttons[0].x - w.robot().x;
  std::printf("[ measured ] head-on: final centre distance %.5f, min %.5f, impact speed <= %.3f\n", dist, min_dist,
              max_speed);
  EXPECT_NEAR(dist, 0.25f, 0.002f);
  EXPECT_GT(min_dist, 0.25f - 2.0f * kContactSlopM);
  EXPECT_TRUE(touched);
  EXPECT_TRUE(robot_touches_button(w.rm, w.robot(), w.buttons[0], kButtonR));
  EXPECT_NEAR(w.robot().y, 0.0f, 1e-4f);
  EXPECT_LT(std::fabs(w.robot().vx), 1e-3f);  // resting against it while thrusting
}

// backing into a button: the circle hits, the centre stops 0.2 from the button centre
TEST(ContactsTestButton, CircleStopsAtTwoRadii) {
  World w;
  w.buttons[0] = Vec2{-0.8f, 0.0f};
  w.num_buttons = 1;
  float min_dist = 1e9f;
  for (int s = 0; s < 150; ++s) {
    w.env_step(-1.0f, 0.0f);
    min_dist = std::min(min_dist, w.robot().x - w.buttons[0].x);
  }
  const float dist = w.robot().x - w.buttons[0].x;
  std::printf("[ measured ] backing: final centre distance %.5f, min %.5f\n", dist, min_dist);
  EXPECT_NEAR(dist, 0.2f, 0.002f);
  EXPECT_GT(min_dist, 0.2f - 2.0f * kContactSlopM);
  EXPECT_TRUE(w.touched & 1u);
}

// drifting sideways (the robot is a hovercraft) into a button
TEST(ContactsTestButton, SideDriftStopsAtTwoRadii) {
  World w;
  w.vy = 1.2;
  w.buttons[0] = Vec2{0.0f, 0.45f};
  w.num_buttons = 1;
  float min_dist = 1e9f;
  bool touched = false;
  for (int s = 0; s < 100; ++s) {
    w.env_step(0.0f, 0.0f);
    const float d = hypotf2(w.buttons[0].x - w.robot().x, w.buttons[0].y - w.robot().y);
    min_dist = std::min(min_dist, d);
    touched = touched || (w.touched & 1u);
  }
  std::printf("[ measured ] side drift: min centre distance %.5f\n", min_dist);
  EXPECT_NEAR(min_dist, 0.2f, 0.002f);
  EXPECT_TRUE(touched);
  // never through: the impact's impulse (through the origin, not the COM) starts the yaw servo's
  // chatter (MODEL.md §3.3), so the robot wiggles against the button and slowly slides off sideways
  EXPECT_LT(w.robot().y, w.buttons[0].y - 0.19f);
}

TEST(ContactsTestButton, TouchQueryMatchesContacts) {
  const RobotModel rm;
  const BoxModel bm;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> pos(-0.4f, 0.4f), ang(-3.14159f, 3.14159f);
  int touches = 0;
  for (int k = 0; k < 20000; ++k) {
    const RobotBody r{pos(rng), pos(rng), ang(rng), 0, 0, 0};
    const BoxBody b{50, 50, 0, 0, 0, 0};
    const Vec2 btn{0, 0};
    ContactPoint pts[kMaxContacts];
    const int n = collect_contacts(rm, bm, r, b, &btn, 1, kButtonR, pts, kMaxContacts);
    const bool touching = robot_touches_button(rm, r, btn, kButtonR);
    EXPECT_EQ(touching, n > 0);
    touches += touching;
    // the circle part alone: centre distance <= 0.2 (+ slop) is always a touch
    if (hypotf2(r.x, r.y) <= 0.2f) {
      EXPECT_TRUE(touching);
    }
  }
  EXPECT_GT(touches, 1000);
}

// ---- robot against the box ------------------------------------------------------------------------

TEST(ContactsTestBox, RobotPushesBoxHeadOn) {
  World w;
  w.box = BoxBody{0.6f, 0.0f, 0.0f, 0, 0, 0};
  float max_depth = -1, max_box_speed = 0;
  bool contact = false;
  for (int s = 0; s < 100; ++s) {
    w.touched = 0;
    for (int k = 0; k < kSubsteps; ++k) {
      w.substep(1.0f, 0.0f);
      max_depth = std::max(max_depth, w.max_depth());
    }
    contact = contact || w.robot_box;
    max_box_speed = std::max(max_box_speed, w.box.vx);
    const float gap = w.box.x - w.robot().x;
    EXPECT_GT(gap, 0.3f);  // the box stays ahead
    EXPECT_LT(gap, 0.6f);
  }
  std::printf(
      "[ measured ] push: box x %.3f y %.4f yaw %.4f, robot x %.3f vx %.3f, box vx %.3f, "
      "max depth %.5f\n",
      w.box.x, w.box.y, w.box.yaw, w.robot().x, w.robot().vx, w.box.vx, max_depth);
  EXPECT_TRUE(contact);
  EXPECT_GT(w.box.x, 1.5f);  // 2 s of full thrust: the box is shoved well ahead
  EXPECT_LT(std::fabs(w.box.y), 0.05f);
  EXPECT_LT(std::fabs(w.box.yaw), 0.2f);
  EXPECT_LT(max_depth, 3e-3f);  // no interpenetration beyond a few mm
  EXPECT_GT(w.robot().vx, 1.0f);
}

// MuJoCo: a push 0.15 m off-centre spins the box away within ~50 steps
TEST(ContactsTestBox, OffCentrePushSpinsTheBox) {
  World w;
  w.box = BoxBody{0.6f, 0.15f, 0.0f, 0, 0, 0};
  for (int s = 0; s < 50; ++s) w.env_step(1.0f, 0.0f);
  std::printf("[ measured ] off-centre push: box (%.3f, %.3f) yaw %.3f after 50 steps\n", w.box.x, w.box.y, w.box.yaw);
  EXPECT_GT(std::fabs(w.box.yaw), 0.3f);
}

void momentum(const RobotModel& rm, const BoxModel& bm, const RobotBody& r, const BoxBody& b, double out[3]) {
  const double m = static_cast<double>(rm.mass_kg), mc = m * static_cast<double>(rm.com_offset_m);
  const double s = std::sin(static_cast<double>(r.yaw)), co = std::cos(static_cast<double>(r.yaw));
  const double w = static_cast<double>(r.wz);
  // generalized momentum M v of the robot about its origin
  const double px = m * r.vx - mc * s * w, py = m * r.vy + mc * co * w;
  const double lo = -mc * s * r.vx + mc * co * r.vy + static_cast<double>(rm.yaw_inertia_origin_kgm2) * w;
  const double mb = static_cast<double>(bm.mass_kg);
  out[0] = px + mb * b.vx;
  out[1] = py + mb * b.vy;
  // angular momentum about the world origin
  out[2] = lo + (r.x * py - r.y * px) + static_cast<double>(bm.yaw_inertia_kgm2) * b.wz +
           mb * (b.x * static_cast<double>(b.vy) - b.y * static_cast<double>(b.vx));
}

// robot-box impulses are internal: linear and angular momentum are conserved (no floor friction:
// step_box is not called; the contact friction mu = 1 is internal too)
TEST(ContactsTestBox, ImpulsesConserveMomentum) {
  const RobotModel rm;
  const BoxModel bm;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  int tested = 0;
  for (int k = 0; k < 2000 && tested < 300; ++k) {
    const float ang = 3.14159f * u(rng);
    const float boxyaw = 3.14159f * u(rng);
    // robot near the box's outer boundary, moving towards the box
    const float dist = 0.35f + 0.2f * u(rng);
    RobotBody r{0.3f + dist * std::cos(ang),           -0.2f + dist * std::sin(ang),          3.14159f * u(rng),
                -1.2f * std::cos(ang) + 0.3f * u(rng), -1.2f * std::sin(ang) + 0.3f * u(rng), 3.0f * u(rng)};
    BoxBody b{0.3f, -0.2f, boxyaw, 0.2f * u(rng), 0.2f * u(rng), u(rng)};
    ContactPoint pts[kMaxContacts];
    if (collect_contacts(rm, bm, r, b, nullptr, 0, kButtonR, pts, kMaxContacts) == 0) continue;
    double before[3], after[3];
    momentum(rm, bm, r, b, before);
    ContactResult res;
    resolve_contacts(rm, bm, r, b, nullptr, 0, kButtonR, kH, &res);
    ASSERT_TRUE(res.robot_box);
    momentum(rm, bm, r, b, after);
    // linear momentum (angular momentum about a fixed point also changes with the positional
    // correction; the next test checks it where there is none)
    const double scale = std::fabs(before[0]) + std::fabs(before[1]);
    EXPECT_NEAR(after[0], before[0], 1e-4 * scale + 1e-9);
    EXPECT_NEAR(after[1], before[1], 1e-4 * scale + 1e-9);
    ++tested;
  }
  EXPECT_GT(tested, 100);
}

// angular momentum about the world origin is conserved by the impulses alone (positions fixed:
// contacts within the slop get impulses but no positional correction)
TEST(ContactsTestBox, ImpulsesConserveAngularMomentum) {
  const RobotModel rm;
  const BoxModel bm;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  int tested = 0;
  for (int k = 0; k < 20000 && tested < 200; ++k) {
    const float ang = 3.14159f * u(rng);
    const float dist = 0.3f + 0.2f * u(rng);
    RobotBody r{0.3f + dist * std::cos(ang), -0.2f + dist * std::sin(ang), 3.14159f * u(rng),
                -1.2f * std::cos(ang),       -1.2f * std::sin(ang),        3.0f * u(rng)};
    BoxBody b{0.3f, -0.2f, 3.14159f * u(rng), 0, 0, 0};
    ContactPoint pts[kMaxContacts];
    const int n = collect_contacts(rm, bm, r, b, nullptr, 0, kButtonR, pts, kMaxContacts);
    if (n == 0) continue;
    bool shallow = true;
    for (int i = 0; i < n; ++i) shallow = shallow && pts[i].depth <= kContactSlopM;
    if (!shallow) continue;
    double before[3], after[3];
    momentum(rm, bm, r, b, before);
    const RobotBody r0 = r;
    const BoxBody b0 = b;
    resolve_contacts(rm, bm, r, b, nullptr, 0, kButtonR, kH, nullptr);
    ASSERT_EQ(r.x, r0.x);
    ASSERT_EQ(b.x, b0.x);
    momentum(rm, bm, r, b, after);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(after[i], before[i], 2e-4 * (std::fabs(before[0]) + std::fabs(before[1])) + 1e-9);
    }
    ++tested;
  }
  EXPECT_GT(tested, 50);
}

// ---- no contact, broad phase ----------------------------------------------------------------------

TEST(ContactsTest, NoContactChangesNothing) {
  const RobotModel rm;
  const BoxModel bm;
  RobotBody r{0.1f, 0.2f, 0.5f, 0.7f, -0.3f, 2.0f};
  BoxBody b{1.5f, 0.2f, 0.3f, 0.1f, 0.2f, 0.3f};
  const Vec2 buttons[2] = {{-1.0f, 0.0f}, {0.0f, 1.0f}};
  const RobotBody r0 = r;
  const BoxBody b0 = b;
  ContactResult res;
  res.dvx = 5;
  res.touched_buttons = 3;
  res.robot_box = true;
  EXPECT_FALSE(contacts_possible(rm, bm, r, b, buttons, 2, kButtonR));
  EXPECT_FALSE(contacts_possible(r, b, buttons, 2, kButtonR));
  resolve_contacts(rm, bm, r, b, buttons, 2, kButtonR, kH, &res);
  EXPECT_EQ(std::memcmp(&r, &r0, sizeof r), 0);
  EXPECT_EQ(std::memcmp(&b, &b0, sizeof b), 0);
  EXPECT_EQ(res.dvx, 0.0f);
  EXPECT_EQ(res.dvy, 0.0f);
  EXPECT_EQ(res.dwz, 0.0f);
  EXPECT_EQ(res.touched_buttons, 0u);
  EXPECT_FALSE(res.robot_box);
}

// the broad phase at the start of a substep never misses a contact at the end of it (bodies moved
// by up to 1 cm and 0.02 rad each)
TEST(ContactsTest, BroadPhaseIsConservative) {
  const RobotModel rm;
  const BoxModel bm;
  std::mt19937 rng(12345);
  std::uniform_real_distribution<float> pos(-1.0f, 1.0f), ang(-3.14159f, 3.14159f), jit(-1.0f, 1.0f);
  int with_contact = 0, possible = 0;
  constexpr int kSamples = 200000;
  for (int k = 0; k < kSamples; ++k) {
    RobotBody r{pos(rng), pos(rng), ang(rng), 0, 0, 0};
    BoxBody b{pos(rng), pos(rng), ang(rng), 0, 0, 0};
    Vec2 buttons[4];
    for (Vec2& v : buttons) v = Vec2{pos(rng), pos(rng)};
    const bool maybe = contacts_possible(rm, bm, r, b, buttons, 4, kButtonR);
    EXPECT_EQ(maybe, contacts_possible(r, b, buttons, 4, kButtonR));
    possible += maybe;
    const float d = 0.01f / std::sqrt(2.0f);
    r.x += d * jit(rng);
    r.y += d * jit(rng);
    r.yaw += 0.02f * jit(rng);
    b.x += d * jit(rng);
    b.y += d * jit(rng);
    b.yaw += 0.02f * jit(rng);
    ContactPoint pts[kMaxContacts];
    const int n = collect_contacts(rm, bm, r, b, buttons, 4, kButtonR, pts, kMaxContacts);
    if (n > 0) {
      ++with_contact;
      ASSERT_TRUE(maybe) << "missed contact at sample " << k;
    }
  }
  std::printf("[ measured ] broad phase: %d of %d samples possible, %d with contacts\n", possible, kSamples,
              with_contact);
  EXPECT_GT(with_contact, 10000);
}

// ---- narrow-phase sanity --------------------------------------------------------------------------

// normals point from the first body to the second and the depth matches the geometry
TEST(ContactsTest, NarrowPhaseGeometry) {
  const RobotModel rm;
  const BoxModel bm;
  // robot at the box's notch face (box frame x = -0.2), nose flat, 2 mm penetration
  const BoxBody b{0.0f, 0.0f, 0.0f, 0, 0, 0};
  RobotBody r{-0.2f - 0.15f + 0.002f, 0.0f, 0.0f, 0, 0, 0};
  ContactPoint pts[kMaxContacts];
  int n = collect_contacts(rm, bm, r, b, nullptr, 0, kButtonR, pts, kMaxContacts);
  ASSERT_EQ(n, 2);  // the nose face: two clipped corners
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(pts[i].pair, ContactPair::robot_box);
    EXPECT_NEAR(pts[i].nx, 1.0f, 1e-5f);
    EXPECT_NEAR(pts[i].ny, 0.0f, 1e-5f);
    EXPECT_NEAR(pts[i].depth, 0.002f, 1e-5f);
  }
  // robot circle against a column's outer face (box frame x = -0.3, y = 0.2)
  r = RobotBody{-0.4f + 0.001f, 0.2f, 3.14159265f, 0, 0, 0};
  n = collect_contacts(rm, bm, r, b, nullptr, 0, kButtonR, pts, kMaxContacts);
  ASSERT_EQ(n, 1);
  EXPECT_NEAR(pts[0].nx, 1.0f, 1e-5f);
  EXPECT_NEAR(pts[0].depth, 0.001f, 1e-5f);
  // box column against a button, rotated box
  const BoxBody b2{0.0f, 0.0f, 0.785398f, 0, 0, 0};
  const float corner = 0.3f * std::sqrt(2.0f);  // the column's outer corner, on the +y axis
  const Vec2 btn{0.0f, corner + 0.1f - 0.003f};
  n = collect_contacts(rm, bm, RobotBody{5, 5, 0, 0, 0, 0}, b2, &btn, 1, kButtonR, pts, kMaxContacts);
  ASSERT_GE(n, 1);
  EXPECT_EQ(pts[0].pair, ContactPair::box_button);
  EXPECT_NEAR(pts[0].ny, 1.0f, 1e-4f);
  EXPECT_NEAR(pts[0].depth, 0.003f, 1e-4f);
}

// a box sliding into a button stops against it without passing through
TEST(ContactsTestBox, BoxStopsAgainstButton) {
  World w;
  w.set_robot({-3, -3, 0, 0, 0, 0});
  w.box = BoxBody{0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f};
  w.buttons[0] = Vec2{0.3f + 0.1f + 0.015f, 0.2f};  // 15 mm ahead of the +x column's face
  w.num_buttons = 1;
  float max_depth = -1;
  for (int k = 0; k < 200; ++k) {
    w.substep(0.0f, 0.0f);
    max_depth = std::max(max_depth, w.max_depth());
  }
  EXPECT_TRUE(box_at_rest(w.box));
  EXPECT_LT(max_depth, 2.0f * kContactSlopM);
  // the off-centre hit turns the box a little (about 0.02 rad) while it stops
  EXPECT_GT(w.box.x, 0.01f);
  EXPECT_LT(w.box.x, 0.03f);
}

}  // namespace
}  // namespace ir2l::sim

namespace ir2l::sim {
namespace {

// the robot shoves the box into a button that fits the box's notch: the robot-box-button chain
// (mass ratio 40, static button) comes to rest without interpenetration. "At rest" on average: the
// pinned chain chatters substep by substep (the robot's vx within about -0.02 .. +0.005 m/s, the box
// rocking about its contact with vy ~ 0.03 m/s, with the box friction of 77e37d1 as with the
// exact one), so one sample of vx says little; its mean over the last 10 env steps and its range do.
// Measured (2026-12-18): mean vx -1.9e-4 m/s, max |vx| 0.0174 m/s, depth 0.9 mm; asserted with a
// margin of about 2.5 on the mean and 1.4 on the chatter, which a chain that does not settle exceeds.
TEST(ContactsTest, BoxPinnedAgainstButton) {
  World w;
  w.box = BoxBody{0.6f, 0.0f, 0.0f, 0, 0, 0};
  w.buttons[0] = Vec2{1.0f, 0.0f};  // the box advances 0.1 into a snug fit
  w.num_buttons = 1;
  float max_depth = -1, max_speed = 0, x90 = 0;
  for (int s = 0; s < 100; ++s) {
    if (s == 90) x90 = w.robot().x;
    if (s < 90) {
      w.env_step(1.0f, 0.0f);
    } else {
      for (int k = 0; k < kSubsteps; ++k) {
        w.substep(1.0f, 0.0f);
        max_speed = std::max(max_speed, std::fabs(w.robot().vx));
      }
    }
    max_depth = std::max(max_depth, w.max_depth());
  }
  const float mean_vx = (w.robot().x - x90) / (10.0f * kSubsteps * kH);
  std::printf(
      "[ measured ] pinned: box x %.4f, robot x %.4f, last 10 steps: mean vx %.5f, max |vx| %.4f, max depth %.5f\n",
      w.box.x, w.robot().x, mean_vx, max_speed, max_depth);
  EXPECT_NEAR(w.box.x, 0.7f, 3e-3f);
  EXPECT_LT(max_depth, 2.0f * kContactSlopM);
  EXPECT_LT(std::fabs(mean_vx), 5e-4f);
  EXPECT_LT(max_speed, 0.025f);
  EXPECT_NEAR(w.box.x - w.robot().x, 0.35f, 3e-3f);  // the nose against the notch face
}

// random pushes, turns and pins against buttons: no NaN, no blow-up, penetration stays small
TEST(ContactsTest, RandomScenesStayBounded) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  float worst_depth = -1, worst_box_speed = 0, worst_robot_speed = 0;
  for (int scene = 0; scene < 40; ++scene) {
    World w;
    w.set_robot({0, 0, 3.14159f * u(rng), 0, 0, 0});
    const float ang = 3.14159f * u(rng);
    w.box = BoxBody{0.6f * std::cos(ang), 0.6f * std::sin(ang), 3.14159f * u(rng), 0, 0, 0};
    w.num_buttons = 4;
    for (int b = 0; b < 4; ++b) {
      // no button overlapping the box at the start: the box's reach (column corner 0.4243) plus the
      // button radius, 5 mm to spare. (The layout sampler's keep-outs, box 0.2 + button 0.3, would
      // allow 2 cm of overlap, which no shipped task can draw: Push's one button is at (3, -3), its box
      // at least 1 m away. A box at rest is asleep until the robot comes near, so an overlap drawn
      // at the start would stay until then.)
      do {
        const float ba = ang + 0.6f * u(rng);
        const float bd = 1.0f + 0.3f * u(rng);
        w.buttons[b] = Vec2{bd * std::cos(ba), bd * std::sin(ba)};
      } while (hypotf2(w.buttons[b].x - w.box.x, w.buttons[b].y - w.box.y) < 0.53f);
    }
    for (int s = 0; s < 150; ++s) {
      // steer roughly towards the box, with noise
      const float dx = w.box.x - w.robot().x, dy = w.box.y - w.robot().y;
      float err = std::atan2(dy, dx) - w.robot().yaw;
      err = std::atan2(std::sin(err), std::cos(err));
      const float u1 = std::clamp(2.0f * err + 0.3f * u(rng), -1.0f, 1.0f);
      w.env_step(1.0f, u1);
      worst_depth = std::max(worst_depth, w.max_depth());
      worst_box_speed = std::max(worst_box_speed, hypotf2(w.box.vx, w.box.vy));
      worst_robot_speed = std::max(worst_robot_speed, hypotf2(w.robot().vx, w.robot().vy));
      ASSERT_TRUE(std::isfinite(w.box.x) && std::isfinite(w.robot().x) && std::isfinite(w.box.wz));
    }
  }
  std::printf("[ measured ] random scenes: max depth %.5f, max box speed %.3f, max robot speed %.3f\n", worst_depth,
              worst_box_speed, worst_robot_speed);
  EXPECT_LT(worst_depth, 2.5e-3f);  // measured 1.0e-3 (2026-12-18)
  EXPECT_LT(worst_robot_speed, 1.6f);
  EXPECT_LT(worst_box_speed, 4.0f);
}

}  // namespace
}  // namespace ir2l::sim
