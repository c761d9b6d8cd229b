#include "sim/reference/box2d_world.h"

#include <box2d/box2d.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace ir2l::sim::reference {
namespace {

// Box2D inflates every polygon by b2_polygonRadius (10 mm skin); the cores are shrunk by it so the
// faces sit where MODEL.md §3.4 puts them (corners become rounded with radius 10 mm).
constexpr float kSkin = b2_polygonRadius;
// restitution 0 everywhere; the threshold is moot but set high so no contact is ever elastic
constexpr float kNoBounceThreshold = 1e6f;

float clampf(float v, float lo, float hi) { return std::min(std::max(v, lo), hi); }
double clampd(double v, double lo, double hi) { return std::min(std::max(v, lo), hi); }
// the model structs mix float and double fields; Box2D is float throughout
template <typename T>
float to_f(T v) {
  return static_cast<float>(v);
}

// the 20 footprint corners of the box in its own frame: the 4 corners of the central square and
// the 4 corners of each corner column (MuJoCo's box-plane contacts, MODEL.md §3.4)
std::array<b2Vec2, 20> box_corners(const BoxModel& m) {
  std::array<b2Vec2, 20> c;
  int k = 0;
  const float sx[4] = {1, -1, -1, 1};
  const float sy[4] = {1, 1, -1, -1};
  const float half = to_f(m.half_size_m);
  const float col_half = to_f(m.column_half_size_m);
  const float col_off = to_f(m.column_offset_m);
  for (int i = 0; i < 4; ++i) c[static_cast<size_t>(k++)] = {sx[i] * half, sy[i] * half};
  for (int q = 0; q < 4; ++q) {
    const b2Vec2 centre{sx[q] * col_off, sy[q] * col_off};
    for (int i = 0; i < 4; ++i)
      c[static_cast<size_t>(k++)] = {centre.x + sx[i] * col_half, centre.y + sy[i] * col_half};
  }
  return c;
}

b2FixtureDef solid_fixture(const b2Shape* shape) {
  b2FixtureDef fd;
  fd.shape = shape;
  fd.density = 0.0f;  // masses are set explicitly with SetMassData
  fd.friction = 1.0f;
  fd.restitution = 0.0f;
  fd.restitutionThreshold = kNoBounceThreshold;
  return fd;
}

bool shapes_touch(const b2Fixture* a, const b2Transform& xa, const b2Fixture* b, const b2Transform& xb) {
  b2Manifold m;
  m.pointCount = 0;
  const b2Shape* sa = a->GetShape();
  const b2Shape* sb = b->GetShape();
  const bool a_circle = sa->GetType() == b2Shape::e_circle;
  const bool b_circle = sb->GetType() == b2Shape::e_circle;
  if (a_circle && b_circle) {
    b2CollideCircles(&m, static_cast<const b2CircleShape*>(sa), xa, static_cast<const b2CircleShape*>(sb), xb);
  } else if (!a_circle && b_circle) {
    b2CollidePolygonAndCircle(&m, static_cast<const b2PolygonShape*>(sa), xa, static_cast<const b2CircleShape*>(sb),
                              xb);
  } else if (a_circle && !b_circle) {
    b2CollidePolygonAndCircle(&m, static_cast<const b2PolygonShape*>(sb), xb, static_cast<const b2CircleShape*>(sa),
                              xa);
  } else {
    b2CollidePolygons(&m, static_cast<const b2PolygonShape*>(sa), xa, static_cast<const b2PolygonShape*>(sb), xb);
  }
  return m.pointCount > 0;
}

bool bodies_touch(const b2Body* a, const b2Body* b) {
  for (const b2Fixture* fa = a->GetFixtureList(); fa != nullptr; fa = fa->GetNext())
    for (const b2Fixture* fb = b->GetFixtureList(); fb != nullptr; fb = fb->GetNext())
      if (shapes_touch(fa, a->GetTransform(), fb, b->GetTransform())) return true;
  return false;
}

}  // namespace

Box2DWorld::Box2DWorld(const RobotModel& robot_model, const BoxModel& box_model, const ReferenceScene& scene,
                       const ReferenceOptions& options)
    : robot_model_(robot_model), box_model_(box_model), scene_(scene), options_(options) {
  if (scene_.buttons.size() > 32) throw std::invalid_argument("Box2DWorld: more than 32 buttons");
  world_ = std::make_unique<b2World>(b2Vec2(0.0f, 0.0f));
  world_->SetAllowSleeping(false);
  world_->SetContinuousPhysics(false);  // no TOI sub-stepping: 3 mm per substep at most
  world_->SetWarmStarting(true);

  // ---- robot: body origin = sphere centre
  {
    b2BodyDef bd;
    bd.type = b2_dynamicBody;
    bd.allowSleep = false;
    bd.bullet = false;
    bd.position.Set(scene_.robot.x, scene_.robot.y);
    bd.angle = scene_.robot.yaw;
    const RobotModel& m = robot_model_;
    const double inertia_com = static_cast<double>(m.yaw_inertia_origin_kgm2) -
                               static_cast<double>(m.mass_kg) * m.com_offset_m * m.com_offset_m;
    if (options_.damping != RobotDamping::explicit_origin) {
      bd.linearDamping = to_f(static_cast<double>(m.slide_damping_ns_per_m) / m.mass_kg);
      bd.angularDamping = to_f(static_cast<double>(m.hinge_damping_nms_per_rad) / inertia_com);
    }
    robot_ = world_->CreateBody(&bd);
    b2CircleShape circle;
    circle.m_p.SetZero();
    circle.m_radius = to_f(m.sphere_radius_m);
    b2FixtureDef fd = solid_fixture(&circle);
    robot_circle_ = robot_->CreateFixture(&fd);
    b2PolygonShape nose;
    const float core = to_f(m.nose_half_size_m) - kSkin;
    nose.SetAsBox(core, core, b2Vec2(to_f(m.nose_offset_m), 0.0f), 0.0f);
    fd = solid_fixture(&nose);
    robot_nose_ = robot_->CreateFixture(&fd);
    b2MassData md;
    md.mass = to_f(m.mass_kg);
    md.center.Set(to_f(m.com_offset_m), 0.0f);
    md.I = to_f(m.yaw_inertia_origin_kgm2);  // Box2D: about the body origin
    robot_->SetMassData(&md);
  }

  // ---- box: 5 squares, centre = COM, Coulomb floor friction at the 20 footprint corners
  if (scene_.with_box) {
    b2BodyDef bd;
    bd.type = b2_dynamicBody;
    bd.allowSleep = false;
    bd.position.Set(scene_.box.x, scene_.box.y);
    bd.angle = scene_.box.yaw;
    box_ = world_->CreateBody(&bd);
    const BoxModel& m = box_model_;
    b2PolygonShape sq;
    sq.SetAsBox(to_f(m.half_size_m) - kSkin, to_f(m.half_size_m) - kSkin);
    b2FixtureDef fd = solid_fixture(&sq);
    box_->CreateFixture(&fd);
    for (int q = 0; q < 4; ++q) {
      const float sx = (q == 0 || q == 3) ? 1.0f : -1.0f;
      const float sy = (q < 2) ? 1.0f : -1.0f;
      b2PolygonShape col;
      col.SetAsBox(to_f(m.column_half_size_m) - kSkin, to_f(m.column_half_size_m) - kSkin,
                   b2Vec2(sx * to_f(m.column_offset_m), sy * to_f(m.column_offset_m)), 0.0f);
      fd = solid_fixture(&col);
      box_->CreateFixture(&fd);
    }
    b2MassData md;
    md.mass = to_f(m.mass_kg);
    md.center.SetZero();
    md.I = to_f(m.yaw_inertia_kgm2);
    box_->SetMassData(&md);

    if (options_.floor_friction == BoxFloorFriction::friction_joints) {
      b2BodyDef gd;  // static ground, no fixtures
      b2Body* ground = world_->CreateBody(&gd);
      const float max_force =
          to_f(static_cast<double>(m.floor_friction) * m.mass_kg * robot_model_.gravity_m_s2 / 20.0);
      for (const b2Vec2& corner : box_corners(m)) {
        b2FrictionJointDef jd;
        jd.Initialize(ground, box_, box_->GetWorldPoint(corner));
        jd.localAnchorB = corner;
        jd.maxForce = max_force;
        jd.maxTorque = 0.0f;
        jd.collideConnected = false;
        world_->CreateJoint(&jd);
      }
    }
    set_box(scene_.box);
  }

  // ---- buttons: static circles
  for (const Vec2& p : scene_.buttons) {
    b2BodyDef bd;
    bd.type = b2_staticBody;
    bd.position.Set(p.x, p.y);
    b2Body* b = world_->CreateBody(&bd);
    b2CircleShape circle;
    circle.m_radius = scene_.button_radius_m;
    b2FixtureDef fd = solid_fixture(&circle);
    b->CreateFixture(&fd);
    buttons_.push_back(b);
  }
  // hazards: no bodies (they never collide); in_hazard() is a distance test

  set_robot(scene_.robot);
}

Box2DWorld::~Box2DWorld() = default;
Box2DWorld::Box2DWorld(Box2DWorld&&) noexcept = default;
Box2DWorld& Box2DWorld::operator=(Box2DWorld&&) noexcept = default;

void Box2DWorld::apply_robot_forces(float u0, float u1) {
  // forces computed in double from Box2D's float state, handed back as float
  const RobotModel& m = robot_model_;
  const double yaw = robot_->GetAngle();
  const double w = robot_->GetAngularVelocity();
  const b2Vec2 origin = robot_->GetPosition();
  const b2Vec2 com = robot_->GetWorldCenter();
  const double rx = static_cast<double>(com.x) - origin.x;  // origin -> COM, world frame
  const double ry = static_cast<double>(com.y) - origin.y;
  const b2Vec2 v_com_f = robot_->GetLinearVelocity();
  const double vcx = v_com_f.x, vcy = v_com_f.y;
  const double vox = vcx + w * ry;  // v_origin = v_com - w x r
  const double voy = vcy - w * rx;

  // actuators (MODEL.md §3.1): thrust along body x through the origin, yaw velocity servo
  const double thrust =
      static_cast<double>(m.thrust_gear) * clampd(u0, -static_cast<double>(m.thrust_force_limit), m.thrust_force_limit);
  robot_->ApplyForce(b2Vec2(to_f(thrust * std::cos(yaw)), to_f(thrust * std::sin(yaw))), origin, true);
  const double servo = static_cast<double>(m.turn_gear) *
                       clampd(u1 - m.turn_kv * w, -static_cast<double>(m.turn_force_limit), m.turn_force_limit);
  double torque = servo;

  // joint damping: the true wrench is -b v_origin at the origin plus the couple -d w
  const double b = m.slide_damping_ns_per_m;
  switch (options_.damping) {
    case RobotDamping::com_implicit_origin_corrected:
      // Box2D already applies (implicitly) -b v_com through the COM and -d w; add the difference
      // [-b v_origin at origin] - [-b v_com at COM] = force b (v_com - v_origin) = b (w x r),
      // torque about the COM (origin - COM) x (-b v_origin) = b r x v_origin
      robot_->ApplyForceToCenter(b2Vec2(to_f(-b * w * ry), to_f(b * w * rx)), true);
      torque += b * (rx * voy - ry * vox);
      break;
    case RobotDamping::com_implicit:
      break;
    case RobotDamping::explicit_origin:
      robot_->ApplyForce(b2Vec2(to_f(-b * vox), to_f(-b * voy)), origin, true);
      torque -= m.hinge_damping_nms_per_rad * w;
      break;
  }
  robot_->ApplyTorque(to_f(torque), true);
}

void Box2DWorld::apply_corner_friction() {
  // projected Gauss-Seidel on the 20 corner friction impulses against the floor, box alone
  const BoxModel& m = box_model_;
  const float h = to_f(robot_model_.substep_s);
  const float inv_m = 1.0f / to_f(m.mass_kg);
  const float inv_i = 1.0f / to_f(m.yaw_inertia_kgm2);
  const float max_impulse = to_f(static_cast<double>(m.floor_friction) * m.mass_kg * robot_model_.gravity_m_s2 / 20.0 *
                                 robot_model_.substep_s);
  b2Vec2 v = box_->GetLinearVelocity();
  float w = box_->GetAngularVelocity();
  if (v.x == 0.0f && v.y == 0.0f && w == 0.0f) return;
  const b2Vec2 v0 = v;
  const float w0 = w;
  const b2Rot rot = box_->GetTransform().q;
  std::array<b2Vec2, 20> r;
  std::array<b2Vec2, 20> acc;  // b2Vec2's default constructor leaves it uninitialized
  acc.fill(b2Vec2(0.0f, 0.0f));
  const std::array<b2Vec2, 20> local = box_corners(m);
  for (size_t i = 0; i < 20; ++i) r[i] = b2Mul(rot, local[i]);
  // Per-corner step with an isotropic effective mass (1 / largest eigenvalue of the corner's 2x2
  // K): the fixed points are then exactly Coulomb's (sticking corners: zero slip; sliding corners:
  // impulse -max * slip / |slip|). The full K^-1 step (b2FrictionJoint's) would clamp the impulse
  // along K^-1 slip instead, which is not opposite to the slip for this light, wide box: it brakes
  // a sliding box 4-7 % too weakly and pushes it sideways (README.md).
  std::array<float, 20> step_mass;
  for (size_t i = 0; i < 20; ++i) {
    const float kxx = inv_m + inv_i * r[i].y * r[i].y;
    const float kyy = inv_m + inv_i * r[i].x * r[i].x;
    const float kxy = -inv_i * r[i].x * r[i].y;
    const float mean = 0.5f * (kxx + kyy);
    const float dev = std::sqrt(0.25f * (kxx - kyy) * (kxx - kyy) + kxy * kxy);
    step_mass[i] = 1.0f / (mean + dev);
  }
  const float converged = 1e-4f * max_impulse;  // stop once no corner impulse moves more
  for (int it = 0; it < options_.corner_friction_iterations; ++it) {
    float largest_change = 0.0f;
    for (size_t i = 0; i < 20; ++i) {
      const b2Vec2 slip = v + b2Cross(w, r[i]);
      const b2Vec2 old = acc[i];
      acc[i] -= step_mass[i] * slip;
      if (acc[i].LengthSquared() > max_impulse * max_impulse) {
        acc[i].Normalize();
        acc[i] *= max_impulse;
      }
      const b2Vec2 d = acc[i] - old;
      v += inv_m * d;
      w += inv_i * b2Cross(r[i], d);
      largest_change = std::max(largest_change, std::abs(d.x) + std::abs(d.y));
    }
    if (largest_change < converged) break;
  }
  // Every corner inside its friction disk means every corner sticks: the box is at rest. Snap it
  // to exactly zero (Gauss-Seidel would otherwise leave a residue that decays geometrically into
  // float denormals, which are ~40x slower to compute with).
  bool any_sliding = false;
  for (size_t i = 0; i < 20; ++i)
    any_sliding = any_sliding || acc[i].LengthSquared() >= 0.999f * max_impulse * max_impulse;
  if (!any_sliding) {
    v.SetZero();
    w = 0.0f;
  }
  // Box2D integrates v += h F / m, w += h T / I before solving the contacts
  box_->ApplyForceToCenter((to_f(m.mass_kg) / h) * (v - v0), true);
  box_->ApplyTorque((to_f(m.yaw_inertia_kgm2) / h) * (w - w0), true);
}

// Velocities decaying geometrically (the robot's implicit damping at zero control) would end in
// float denormals, which are very slow; anything below 1e-30 is flushed to zero.
static void flush_tiny_velocity(b2Body* body) {
  constexpr float kTiny = 1e-30f;
  b2Vec2 v = body->GetLinearVelocity();
  const float w = body->GetAngularVelocity();
  if ((v.x != 0.0f && std::abs(v.x) < kTiny) || (v.y != 0.0f && std::abs(v.y) < kTiny)) {
    if (std::abs(v.x) < kTiny) v.x = 0.0f;
    if (std::abs(v.y) < kTiny) v.y = 0.0f;
    body->SetLinearVelocity(v);
  }
  if (w != 0.0f && std::abs(w) < kTiny) body->SetAngularVelocity(0.0f);
}

void Box2DWorld::step(float u0, float u1) {
  u0 = clampf(u0, -1.0f, 1.0f);
  u1 = clampf(u1, -1.0f, 1.0f);
  const float h = to_f(robot_model_.substep_s);
  for (int s = 0; s < robot_model_.substeps; ++s) {
    flush_tiny_velocity(robot_);
    if (box_ != nullptr) flush_tiny_velocity(box_);
    apply_robot_forces(u0, u1);
    if (box_ != nullptr && options_.floor_friction == BoxFloorFriction::corner_impulses) apply_corner_friction();
    world_->Step(h, options_.velocity_iterations, options_.position_iterations);
  }
}

RobotBody Box2DWorld::robot() const {
  const b2Vec2 p = robot_->GetPosition();
  const b2Vec2 v = robot_->GetLinearVelocityFromLocalPoint(b2Vec2(0.0f, 0.0f));
  return RobotBody{p.x, p.y, robot_->GetAngle(), v.x, v.y, robot_->GetAngularVelocity()};
}

BoxBody Box2DWorld::box() const {
  if (box_ == nullptr) return BoxBody{0, 0, 0, 0, 0, 0};
  const b2Vec2 p = box_->GetPosition();
  const b2Vec2 v = box_->GetLinearVelocity();
  return BoxBody{p.x, p.y, box_->GetAngle(), v.x, v.y, box_->GetAngularVelocity()};
}

bool Box2DWorld::in_hazard() const {
  const b2Vec2 p = robot_->GetPosition();
  const double r2 = static_cast<double>(scene_.hazard_radius_m) * scene_.hazard_radius_m;
  for (const Vec2& hz : scene_.hazards) {
    const double dx = static_cast<double>(hz.x) - p.x;
    const double dy = static_cast<double>(hz.y) - p.y;
    if (dx * dx + dy * dy < r2) return true;
  }
  return false;
}

uint32_t Box2DWorld::touched_buttons() const {
  uint32_t mask = 0;
  for (size_t b = 0; b < buttons_.size(); ++b)
    if (bodies_touch(robot_, buttons_[b])) mask |= 1u << b;
  return mask;
}

bool Box2DWorld::robot_touches_box() const { return box_ != nullptr && bodies_touch(robot_, box_); }

void Box2DWorld::set_robot(const RobotBody& robot) {
  robot_->SetTransform(b2Vec2(robot.x, robot.y), robot.yaw);
  const b2Vec2 r = robot_->GetWorldCenter() - robot_->GetPosition();
  robot_->SetLinearVelocity(b2Vec2(robot.vx, robot.vy) + b2Cross(robot.wz, r));
  robot_->SetAngularVelocity(robot.wz);
}

void Box2DWorld::set_box(const BoxBody& box) {
  if (box_ == nullptr) return;
  box_->SetTransform(b2Vec2(box.x, box.y), box.yaw);
  box_->SetLinearVelocity(b2Vec2(box.vx, box.vy));
  box_->SetAngularVelocity(box.wz);
}

// ---------------------------------------------------------------------------------------------

Box2DBatch::Box2DBatch(const RobotModel& robot_model, const BoxModel& box_model, std::vector<ReferenceScene> scenes,
                       const ReferenceOptions& options) {
  worlds_.reserve(scenes.size());
  for (const ReferenceScene& s : scenes) worlds_.emplace_back(robot_model, box_model, s, options);
}

void Box2DBatch::step(const float* u0, const float* u1) {
  const int n = size();
#ifdef _OPENMP
#pragma omp parallel for schedule(static)
#endif
  for (int i = 0; i < n; ++i) worlds_[static_cast<size_t>(i)].step(u0[i], u1[i]);
}

}  // namespace ir2l::sim::reference
