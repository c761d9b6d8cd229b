// SimOps<P>: what the shared rules (layout_impl.h, task_rules_impl.h) need from their parameter type
// P beyond plain fields: access to the placement lists, the report of a failed layout, and the calls
// into contacts and layout. For the CPU's TaskParams these are the std::vector lists, exceptions and
// the public functions of contacts.cc / layout.cc (so the CPU keeps its call graph); the CUDA
// backend specializes it for its device parameters (sim/cuda/device_params.h).
#pragma once

#include <cstddef>
#include <string>

#include "common/philox.h"
#include "sim/contacts.h"
#include "sim/layout.h"
#include "sim/task_params.h"
#include "sim/world.h"

namespace ir2l::sim {

enum class LayoutFailure : int { none = 0, empty_placement = 1, no_layout = 2 };

template <class P>
struct SimOps;

template <>
struct SimOps<TaskParams> {
  static int num_locations(const Placement& pl) { return static_cast<int>(pl.locations.size()); }
  static Vec2 location(const Placement& pl, int i) { return pl.locations[static_cast<size_t>(i)]; }
  static int num_rects(const Placement& pl) { return static_cast<int>(pl.placements.size()); }
  static const Rect& rect(const Placement& pl, int i) { return pl.placements[static_cast<size_t>(i)]; }

  [[noreturn]] static void layout_failed(const TaskParams& p, LayoutFailure f) {
    if (f == LayoutFailure::empty_placement)
      throw LayoutError("every placement rectangle is empty after shrinking by the keepout");
    throw LayoutError("no valid layout after " + std::to_string(p.layout_tries) +
                      " tries: the keepouts do not fit the placement areas");
  }

  static void sample_layout(const TaskParams& p, CounterRng& rng, World& w) { sim::sample_layout(p, rng, w); }
  static bool respawn_goal(const TaskParams& p, CounterRng& rng, World& w) { return sim::respawn_goal(p, rng, w); }
  static int draw_goal_button(const TaskParams& p, CounterRng& rng, int previous) {
    return sim::draw_goal_button(p, rng, previous);
  }
  static Vec2 goal_position(const TaskParams& p, const World& w) { return sim::goal_position(p, w); }

  static bool contacts_possible(const RobotBody& robot, const BoxBody& box, const Vec2* buttons, int num_buttons,
                                float button_radius_m) {
    return sim::contacts_possible(robot, box, buttons, num_buttons, button_radius_m);
  }
  static void resolve_contacts(const RobotModel& rm, const BoxModel& bm, RobotBody& robot, BoxBody& box,
                               const Vec2* buttons, int num_buttons, float button_radius_m, float h_s,
                               ContactResult* result) {
    sim::resolve_contacts(rm, bm, robot, box, buttons, num_buttons, button_radius_m, h_s, result);
  }
  static void step_box(const BoxModel& bm, float gravity_m_s2, BoxBody& box, float h_s) {
    sim::step_box(bm, gravity_m_s2, box, h_s);
  }
  static bool robot_touches_button(const RobotModel& rm, const RobotBody& robot, Vec2 button, float radius_m) {
    return sim::robot_touches_button(rm, robot, button, radius_m);
  }
};

}  // namespace ir2l::sim
