// 2-D contacts of the Point robot, the box and the buttons (MODEL.md §3.4): the robot is a circle
// (r 0.1 at the body origin) plus the nose square (half 0.05 at body (0.1, 0)); the box is the union
// of five squares (central half 0.2, corner columns half 0.1 at (±0.2, ±0.2)) rotated by its yaw;
// buttons are static circles. Resolved once per substep after the free integration:
// velocity-level impulses (restitution 0, Coulomb friction mu = 1), then positional correction.
// Scalar code per world; the batch step calls it only for worlds whose broad-phase test fires.
#pragma once

#include <cstdint>

#include "common/hd.h"
#include "sim/robot_model.h"
#include "sim/task_params.h"

namespace ir2l::sim {

// the robot in generalized coordinates of its body origin (MODEL.md §3.2)
struct RobotBody {
  float x, y, yaw, vx, vy, wz;
};
// the box about its centre (= its centre of mass)
struct BoxBody {
  float x, y, yaw, vx, vy, wz;
};

struct ContactResult {
  float dvx = 0, dvy = 0, dwz = 0;  // robot velocity change from contact impulses this substep
  uint32_t touched_buttons = 0;     // bit b: robot in contact with button b
  bool robot_box = false;           // robot in contact with the box
};

// penetration tolerance kept by the positional correction; contacts within it count as touching
inline constexpr float kContactSlopM = 1e-3f;

// Broad phase: can the robot, the box and the buttons touch within the next substep? Conservative.
bool contacts_possible(const RobotBody& robot, const BoxBody& box, const Vec2* buttons, int num_buttons,
                       float button_radius_m);

// Resolves every robot-box, robot-button and box-button contact of one substep of length h_s.
// Updates the velocities (impulses) and positions (positional correction) of robot and box;
// *result (may be null) is overwritten with this substep's robot velocity change and touches.
void resolve_contacts(const RobotModel& robot_model, const BoxModel& box_model, RobotBody& robot, BoxBody& box,
                      const Vec2* buttons, int num_buttons, float button_radius_m, float h_s, ContactResult* result);

// Coulomb floor friction on the box (normal m g / 20 at its 20 footprint corners), one substep,
// followed by the semi-implicit Euler position update of the box.
void step_box(const BoxModel& box_model, float gravity_m_s2, BoxBody& box, float h_s);

// true when the box is at rest (no integration needed)
IR2L_HD inline bool box_at_rest(const BoxBody& box) { return box.vx == 0 && box.vy == 0 && box.wz == 0; }

// ---- narrow phase, exposed for tests and diagnostics -------------------------------------------
// which bodies one contact point joins; the normal points from the first-named body to the second
enum class ContactPair : uint8_t { robot_box, robot_button, box_button };
struct ContactPoint {
  ContactPair pair;
  int button;    // button index for robot_button / box_button, else -1
  float px, py;  // world contact point (midway between the two surfaces)
  float nx, ny;  // unit normal, first body -> second body
  float depth;   // penetration (> 0) or gap (< 0, at most kContactSlopM)
};
// most contact points one substep keeps (extra ones are dropped)
inline constexpr int kMaxContacts = 64;

// Every contact point with separation <= kContactSlopM (the set resolve_contacts acts on); writes
// at most max_out, returns how many it wrote.
int collect_contacts(const RobotModel& robot_model, const BoxModel& box_model, const RobotBody& robot,
                     const BoxBody& box, const Vec2* buttons, int num_buttons, float button_radius_m, ContactPoint* out,
                     int max_out);

// contacts_possible with explicit models (the overload above uses the default RobotModel/BoxModel)
bool contacts_possible(const RobotModel& robot_model, const BoxModel& box_model, const RobotBody& robot,
                       const BoxBody& box, const Vec2* buttons, int num_buttons, float button_radius_m);

// "button pressed" (MODEL.md §3.4): the robot circle or nose square within kContactSlopM of the button
bool robot_touches_button(const RobotModel& robot_model, const RobotBody& robot, Vec2 button, float button_radius_m);

}  // namespace ir2l::sim
