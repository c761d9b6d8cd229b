// load_world / store_world for any structure-of-arrays view S with WorldState's field names and
// button_index / hazard_index: WorldState on the CPU (world_state.cc), the raw-pointer view of
// device memory in the CUDA backend (sim/cuda/). Internal linkage: each translation unit its own copy.
#pragma once

#include <cstddef>

#include "common/hd.h"
#include "sim/world.h"

namespace ir2l::sim::hd {
namespace {

template <class S>
IR2L_HD World load_world(const S& s, int w) {
  World o;
  const auto i = static_cast<size_t>(w);
  o.x = s.x[i];
  o.y = s.y[i];
  o.yaw = s.yaw[i];
  o.vx = s.vx[i];
  o.vy = s.vy[i];
  o.wz = s.wz[i];
  o.acc_fwd = s.acc_fwd[i];
  o.acc_left = s.acc_left[i];
  o.box = {s.box_x[i], s.box_y[i], s.box_yaw[i], s.box_vx[i], s.box_vy[i], s.box_wz[i]};
  o.goal = {s.goal_x[i], s.goal_y[i]};
  for (int b = 0; b < s.num_buttons; ++b)
    o.buttons[b] = {s.button_x[s.button_index(b, w)], s.button_y[s.button_index(b, w)]};
  for (int k = 0; k < s.num_hazards; ++k)
    o.hazards[k] = {s.hazard_x[s.hazard_index(k, w)], s.hazard_y[s.hazard_index(k, w)]};
  o.last_dist_goal = s.last_dist_goal[i];
  o.last_dist_box = s.last_dist_box[i];
  o.last_box_goal = s.last_box_goal[i];
  o.goal_button = s.goal_button[i];
  o.buttons_timer = s.buttons_timer[i];
  o.steps = s.steps[i];
  o.episode = s.episode[i];
  o.rng_draws = s.rng_draws[i];
  return o;
}

template <class S>
IR2L_HD void store_world(const World& o, S& s, int w) {
  const auto i = static_cast<size_t>(w);
  s.x[i] = o.x;
  s.y[i] = o.y;
  s.yaw[i] = o.yaw;
  s.vx[i] = o.vx;
  s.vy[i] = o.vy;
  s.wz[i] = o.wz;
  s.acc_fwd[i] = o.acc_fwd;
  s.acc_left[i] = o.acc_left;
  s.box_x[i] = o.box.x;
  s.box_y[i] = o.box.y;
  s.box_yaw[i] = o.box.yaw;
  s.box_vx[i] = o.box.vx;
  s.box_vy[i] = o.box.vy;
  s.box_wz[i] = o.box.wz;
  s.goal_x[i] = o.goal.x;
  s.goal_y[i] = o.goal.y;
  for (int b = 0; b < s.num_buttons; ++b) {
    s.button_x[s.button_index(b, w)] = o.buttons[b].x;
    s.button_y[s.button_index(b, w)] = o.buttons[b].y;
  }
  for (int k = 0; k < s.num_hazards; ++k) {
    s.hazard_x[s.hazard_index(k, w)] = o.hazards[k].x;
    s.hazard_y[s.hazard_index(k, w)] = o.hazards[k].y;
  }
  s.last_dist_goal[i] = o.last_dist_goal;
  s.last_dist_box[i] = o.last_dist_box;
  s.last_box_goal[i] = o.last_box_goal;
  s.goal_button[i] = o.goal_button;
  s.buttons_timer[i] = o.buttons_timer;
  s.steps[i] = o.steps;
  s.episode[i] = o.episode;
  s.rng_draws[i] = o.rng_draws;
}

}  // namespace
}  // namespace ir2l::sim::hd
