// The Safety-Gym Point worlds on Box2D 2.4.1 (MODEL.md §1.2, §3): an independent physics twin of the
// fast batch simulator, for tests and throughput comparisons only. One b2World per world, gravity
// zero (planar top view). The robot's free dynamics follow MuJoCo's Euler integrator with implicit
// joint damping as closely as Box2D's COM-based semi-implicit Euler allows (see README.md for the
// damping formulation and its measured deviations from the MuJoCo test vectors of MODEL.md §3.3);
// contacts are Box2D's (sequential impulses, restitution 0, friction 1, linear slop 5 mm).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "sim/contacts.h"
#include "sim/robot_model.h"
#include "sim/task_params.h"

class b2World;
class b2Body;
class b2Fixture;

namespace ir2l::sim::reference {

struct ReferenceScene {
  RobotBody robot{0, 0, 0, 0, 0, 0};
  BoxBody box{0, 0, 0, 0, 0, 0};
  std::vector<Vec2> buttons;  // at most 32 (touched_buttons is a bit mask)
  float button_radius_m = 0.1f;
  std::vector<Vec2> hazards;
  float hazard_radius_m = 0.2f;
  bool with_box = true;
};

// How the robot's joint damping (slides 0.01 N s/m on the ORIGIN's velocity, hinge 0.005 N m s) is
// put into Box2D, which integrates the COM velocity.
enum class RobotDamping {
  // default: Box2D's implicit linear/angular damping (b/m on the COM velocity, d/I_com on w) plus
  // an explicit force and torque for the origin-vs-COM difference (the off-diagonal terms of the
  // damping matrix in COM coordinates)
  com_implicit_origin_corrected,
  // Box2D's implicit damping only (damps the COM velocity instead of the origin's)
  com_implicit,
  // everything explicit: force -b v_origin at the origin, couple -d w (unstable-ish: h d / I = 0.38)
  explicit_origin,
};

// How the box's Coulomb floor friction (mu m g / 20 at each of the 20 footprint corners) is applied.
enum class BoxFloorFriction {
  // default: before each Box2D step, projected Gauss-Seidel on the 20 corner impulses (each
  // disk-clamped to mu m g h / 20, opposite to its corner's slip; brings the box exactly to rest),
  // applied as a force and torque through the step
  corner_impulses,
  // 20 b2FrictionJoints (box to a static ground body, anchor at each corner, max force
  // mu m g / 20, max torque 0), solved by Box2D together with the contacts. Box2D clamps the
  // impulse along K^-1 * slip, not along the slip: a sliding box brakes 4-7 % too weakly and
  // drifts sideways (README.md), hence not the default
  friction_joints,
};

struct ReferenceOptions {
  RobotDamping damping = RobotDamping::com_implicit_origin_corrected;
  BoxFloorFriction floor_friction = BoxFloorFriction::corner_impulses;
  int velocity_iterations = 8;
  int position_iterations = 3;
  int corner_friction_iterations = 20;  // corner_impulses only
};

class Box2DWorld {
 public:
  Box2DWorld(const RobotModel& robot_model, const BoxModel& box_model, const ReferenceScene& scene,
             const ReferenceOptions& options = {});
  ~Box2DWorld();
  Box2DWorld(Box2DWorld&&) noexcept;
  Box2DWorld& operator=(Box2DWorld&&) noexcept;
  Box2DWorld(const Box2DWorld&) = delete;
  Box2DWorld& operator=(const Box2DWorld&) = delete;

  // one env step: u clipped to [-1, 1], then robot_model.substeps Box2D steps of substep_s
  void step(float u0, float u1);

  // body ORIGIN pose (sphere centre, not the COM) and origin velocity, world frame
  RobotBody robot() const;
  // box centre (= its COM) pose and velocity; zeros when the scene has no box
  BoxBody box() const;
  // some hazard centre at distance < hazard_radius from the robot origin (strict, MODEL.md §1.5)
  bool in_hazard() const;
  // bit b: the robot (circle or nose) touches button b, by Box2D's contact test (manifold with at
  // least one point) evaluated at the current pose
  uint32_t touched_buttons() const;
  // true when the robot touches the box (same test as touched_buttons)
  bool robot_touches_box() const;

  void set_robot(const RobotBody& robot);
  void set_box(const BoxBody& box);

  const ReferenceScene& scene() const { return scene_; }

 private:
  void apply_robot_forces(float u0, float u1);
  void apply_corner_friction();

  RobotModel robot_model_;
  BoxModel box_model_;
  ReferenceScene scene_;
  ReferenceOptions options_;
  std::unique_ptr<b2World> world_;
  b2Body* robot_ = nullptr;
  b2Fixture* robot_circle_ = nullptr;
  b2Fixture* robot_nose_ = nullptr;
  b2Body* box_ = nullptr;
  std::vector<b2Body*> buttons_;
};

// Many independent worlds stepped together (throughput benchmarks); OpenMP over worlds when the
// translation unit is compiled with OpenMP.
class Box2DBatch {
 public:
  Box2DBatch(const RobotModel& robot_model, const BoxModel& box_model, std::vector<ReferenceScene> scenes,
             const ReferenceOptions& options = {});
  // u0[i], u1[i]: controls of world i
  void step(const float* u0, const float* u1);
  int size() const { return static_cast<int>(worlds_.size()); }
  const Box2DWorld& world(int i) const { return worlds_[static_cast<size_t>(i)]; }
  Box2DWorld& world(int i) { return worlds_[static_cast<size_t>(i)]; }

 private:
  std::vector<Box2DWorld> worlds_;
};

}  // namespace ir2l::sim::reference
