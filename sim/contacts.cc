// 2-D contacts of the Point robot, the box and the buttons (MODEL.md §3.4). See contacts.h; the
// bodies, shared with the CUDA backend, are in narrow_phase.h (contact points, broad phase),
// contact_solver.h (resolve_contacts) and box_floor_friction.h (step_box); this file is their
// one CPU translation unit.
#include "sim/contacts.h"

#include <cmath>

#include "sim/box_floor_friction.h"
#include "sim/contact_solver.h"
#include "sim/narrow_phase.h"

namespace ir2l::sim {

int collect_contacts(const RobotModel& robot_model, const BoxModel& box_model, const RobotBody& robot,
                     const BoxBody& box, const Vec2* buttons, int num_buttons, float button_radius_m, ContactPoint* out,
                     int max_out) {
  return hd::collect_impl(robot_model, box_model, robot, std::cos(robot.yaw), std::sin(robot.yaw), box, buttons,
                          num_buttons, button_radius_m, out, max_out);
}

bool contacts_possible(const RobotModel& robot_model, const BoxModel& box_model, const RobotBody& robot,
                       const BoxBody& box, const Vec2* buttons, int num_buttons, float button_radius_m) {
  return hd::contacts_possible(robot_model, box_model, robot, box, buttons, num_buttons, button_radius_m);
}

bool contacts_possible(const RobotBody& robot, const BoxBody& box, const Vec2* buttons, int num_buttons,
                       float button_radius_m) {
  return contacts_possible(RobotModel{}, BoxModel{}, robot, box, buttons, num_buttons, button_radius_m);
}

void resolve_contacts(const RobotModel& robot_model, const BoxModel& box_model, RobotBody& robot, BoxBody& box,
                      const Vec2* buttons, int num_buttons, float button_radius_m, float h_s, ContactResult* result) {
  hd::resolve_contacts(robot_model, box_model, robot, box, buttons, num_buttons, button_radius_m, h_s, result);
}

void step_box(const BoxModel& box_model, float gravity_m_s2, BoxBody& box, float h_s) {
  hd::step_box(box_model, gravity_m_s2, box, h_s);
}

bool robot_touches_button(const RobotModel& robot_model, const RobotBody& robot, Vec2 button, float button_radius_m) {
  return hd::robot_touches_button(robot_model, robot, button, button_radius_m);
}

}  // namespace ir2l::sim
