// The simulator's model and state as the GPU sees them: TaskParams without std::vector
// (DeviceTaskParams: the placement lists as fixed arrays), WorldState as raw device pointers
// (DeviceWorldState), and SimOps<DeviceTaskParams>, which points the shared rules
// (sim/task_rules_impl.h, sim/layout_impl.h, the contact headers) at their device copies and records
// a failed layout in a device flag instead of throwing. Only the CUDA translation units include this.
#pragma once

#include <cstddef>
#include <cstdint>

#include "common/hd.h"
#include "sim/box_floor_friction.h"
#include "sim/contact_solver.h"
#include "sim/layout_impl.h"
#include "sim/narrow_phase.h"
#include "sim/sim_ops.h"
#include "sim/task_params.h"
#include "sim/world_fields.h"
#include "sim/world_state.h"

namespace ir2l::sim::cuda {

inline constexpr int kMaxLocations = kMaxHazards;  // fixed centres per group (index < 32 is all a group uses)
inline constexpr int kMaxRects = 16;               // candidate rectangles per group

struct DevicePlacement {
  Vec2 locations[kMaxLocations];
  int num_locations = 0;
  Rect placements[kMaxRects];
  int num_placements = 0;
  float keepout_m = 0;
};

// TaskParams' fields under the same names (the shared rules read them by name), plus the failure flags
struct DeviceTaskParams {
  Task task = Task::goal;
  int num_steps = 0;
  Rect placements_extents;
  DevicePlacement robot;
  bool robot_yaw_fixed = false;
  float robot_yaw_rad = 0;
  DevicePlacement goal, box, buttons, hazards;
  int buttons_num = 0, hazards_num = 0, button_goal_idx = -1;
  float goal_size_m = 0, hazards_size_m = 0, buttons_size_m = 0;
  float reward_distance = 0, reward_goal = 0, reward_box_dist = 0, reward_box_goal = 0, reward_clip = 0;
  float push_gate_m = 0;
  int buttons_resampling_delay = 0, goal_resample_tries = 0, layout_tries = 0, placement_tries = 0;
  int lidar_num_bins = 0;
  float goal_lidar_max_m = 0, hazard_lidar_max_m = 0;
  bool lidar_alias = true;
  RobotModel robot_model;
  BoxModel box_model;
  TaskQuirks quirks;
  int* failures = nullptr;  // device int: bit (1 << LayoutFailure) set by any world whose layout failed
};

// The world arrays of CudaBatchEnv as raw device pointers (WorldState's names and indexing, one per
// row of world_fields.h).
struct DeviceWorldState {
  int num_worlds = 0, stride = 0, num_buttons = 0, num_hazards = 0;
#define IR2L_DEVICE_ARRAY(T, name, kind, member) T* name = nullptr;
  IR2L_WORLD_FIELDS(IR2L_DEVICE_ARRAY)
#undef IR2L_DEVICE_ARRAY

  IR2L_HD size_t button_index(int b, int w) const { return WorldState::object_index(b, w, num_buttons); }
  IR2L_HD size_t hazard_index(int k, int w) const { return WorldState::object_index(k, w, num_hazards); }
};

}  // namespace ir2l::sim::cuda

namespace ir2l::sim {

template <>
struct SimOps<cuda::DeviceTaskParams> {
  using P = cuda::DeviceTaskParams;
  using PL = cuda::DevicePlacement;
  IR2L_HD static int num_locations(const PL& pl) { return pl.num_locations; }
  IR2L_HD static Vec2 location(const PL& pl, int i) { return pl.locations[i]; }
  IR2L_HD static int num_rects(const PL& pl) { return pl.num_placements; }
  IR2L_HD static const Rect& rect(const PL& pl, int i) { return pl.placements[i]; }

  IR2L_HD static void layout_failed(const P& p, LayoutFailure f) {
#if defined(__CUDA_ARCH__)
    atomicOr(p.failures, 1 << static_cast<int>(f));
#else
    *p.failures |= 1 << static_cast<int>(f);
#endif
  }

  IR2L_HD static void sample_layout(const P& p, CounterRng& rng, World& w) { hd::sample_layout(p, rng, w); }
  IR2L_HD static bool respawn_goal(const P& p, CounterRng& rng, World& w) { return hd::respawn_goal(p, rng, w); }
  IR2L_HD static int draw_goal_button(const P& p, CounterRng& rng, int previous) {
    return hd::draw_goal_button(p, rng, previous);
  }
  IR2L_HD static Vec2 goal_position(const P& p, const World& w) { return hd::goal_position(p, w); }

  IR2L_HD static bool contacts_possible(const RobotBody& robot, const BoxBody& box, const Vec2* buttons,
                                        int num_buttons, float button_radius_m) {
    return hd::contacts_possible(RobotModel{}, BoxModel{}, robot, box, buttons, num_buttons, button_radius_m);
  }
  IR2L_HD static void resolve_contacts(const RobotModel& rm, const BoxModel& bm, RobotBody& robot, BoxBody& box,
                                       const Vec2* buttons, int num_buttons, float button_radius_m, float h_s,
                                       ContactResult* result) {
    hd::resolve_contacts(rm, bm, robot, box, buttons, num_buttons, button_radius_m, h_s, result);
  }
  IR2L_HD static void step_box(const BoxModel& bm, float gravity_m_s2, BoxBody& box, float h_s) {
    hd::step_box(bm, gravity_m_s2, box, h_s);
  }
  IR2L_HD static bool robot_touches_button(const RobotModel& rm, const RobotBody& robot, Vec2 button, float radius_m) {
    return hd::robot_touches_button(rm, robot, button, radius_m);
  }
};

}  // namespace ir2l::sim
