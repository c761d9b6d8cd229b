// One world as a plain struct (array-of-structs view of WorldState), for the scalar code: the plain
// twin's step, resets, layout sampling and goal re-spawns. load/store copy one world in and out.
#pragma once

#include <cstdint>

#include "sim/contacts.h"
#include "sim/task_params.h"
#include "sim/world_state.h"

namespace ir2l::sim {

struct World {
  double x = 0, y = 0, yaw = 0, vx = 0, vy = 0, wz = 0;
  float acc_fwd = 0, acc_left = 0;
  BoxBody box{0, 0, 0, 0, 0, 0};
  Vec2 goal;
  Vec2 buttons[kMaxButtons];
  Vec2 hazards[kMaxHazards];
  float last_dist_goal = 0, last_dist_box = 0, last_box_goal = 0;
  int32_t goal_button = 0, buttons_timer = 0, steps = 0;
  uint32_t episode = 0, rng_draws = 0;
};

World load_world(const WorldState& s, int w);
void store_world(const World& world, WorldState& s, int w);

}  // namespace ir2l::sim
