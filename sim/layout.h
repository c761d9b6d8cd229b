// Layout sampling with keepout rejection (MODEL.md §1.3), the goal re-spawn (§1.7) and the choice of
// the correct button. All draws come from the world's layout stream (seed, world, episode).
#pragma once

#include <stdexcept>

#include "common/philox.h"
#include "sim/task_params.h"
#include "sim/world.h"

namespace ir2l::sim {

struct LayoutError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Places robot, goal, box, buttons and hazards (in that order) into `world`, sets the robot and box
// yaw, zeroes velocities. Throws LayoutError after params.layout_tries rejected layouts.
void sample_layout(const TaskParams& params, CounterRng& rng, World& world);

// Draws a new goal centre away from the current robot, box, buttons and hazards; false after
// params.goal_resample_tries failures (the episode then ends, MODEL.md §1.1).
bool respawn_goal(const TaskParams& params, CounterRng& rng, World& world);

// The correct button after a reset or a goal event.
int draw_goal_button(const TaskParams& params, CounterRng& rng, int previous);

// The point the goal lidar and the goal / button distance refer to (MODEL.md §2: the origin in Task
// Buttons under the quirk, the correct button without it).
Vec2 goal_position(const TaskParams& params, const World& world);

}  // namespace ir2l::sim
