// The scalar rules of one world: reset, one env step (physics, reward, cost, goal events, episode
// end) and the observation (MODEL.md §1.4-§2). This is the plain twin; the batch step reproduces it
// block-wise and calls into it for the rare events (goal met, reset). The bodies are in
// task_rules_impl.h, which the CUDA backend compiles for the GPU.
#pragma once

#include <cmath>
#include <cstdint>

#include "common/hd.h"
#include "common/philox.h"
#include "sim/observation_layout.h"
#include "sim/task_params.h"
#include "sim/world.h"

namespace ir2l::sim {

struct StepResult {
  float reward = 0;  // raw env reward r, dense (clipped) + goal bonus
  float cost = 0;    // h in {0, 1}
  bool goal_met = false;
  bool done = false;  // episode over (num_steps reached or goal re-spawn failed)
};

// the layout stream of (seed, world, episode), positioned after the draws already made
CounterRng layout_rng(uint64_t seed, int world_index, const World& world);

// new episode `episode` for world `world_index`: layout, correct button, reward baselines, counters
void reset_world(const TaskParams& params, uint64_t seed, int world_index, uint32_t episode, World& world);

// the 10 physics substeps of one env step with controls (u0, u1) (clipped to [-1, 1])
void step_physics(const TaskParams& params, World& world, double u0, double u1);

// Contact pass of one substep, after the free robot integration: the moving box's floor friction
// and integration, then contacts when the robot is near the box or a button or the box moves.
// A box at rest far from the robot is asleep. Writes the robot's contact velocity change.
// robot reach 0.1581 (nose corner), box reach 0.4243 (column corner), button radius 0.1, plus the
// contact slop and 0.01 m of motion within one substep (1.5 m/s * 2 ms = 0.003 m)
inline constexpr float kRobotNearBoxM = 0.6f;
template <class P>  // TaskParams, or the CUDA backend's device parameters
IR2L_HD inline float robot_near_button_m(const P& p) {
  return 0.17f + p.buttons_size_m;
}
void contact_substep(const TaskParams& params, double& x, double& y, double& yaw, double& vx, double& vy, double& wz,
                     BoxBody& box, const Vec2* buttons, ContactResult* contact);
// whether contact_substep can change anything (the batch step's per-lane test)
bool contact_pass_needed(const TaskParams& params, float rx, float ry, const BoxBody& box, const Vec2* buttons);

// dense reward from the new state; updates the last-distance bookkeeping (MODEL.md §1.6), clipped
float dense_reward(const TaskParams& params, World& world);
// hazard cost h (MODEL.md §1.5)
float hazard_cost(const TaskParams& params, const World& world);
bool goal_met(const TaskParams& params, const World& world);
// after a goal event: bonus bookkeeping, timer, goal / button re-draw; false if the re-spawn failed
bool on_goal_met(const TaskParams& params, uint64_t seed, int world_index, World& world);

// one complete env step of MODEL.md §1.4 (without the auto-reset)
StepResult step_world(const TaskParams& params, uint64_t seed, int world_index, World& world, double u0, double u1);

// recomputes the reward baselines (last distances) from the current positions, as a reset does;
// for scenes set up by hand (replay --robot / --box)
void reset_reward_baselines(const TaskParams& params, World& world);

// the 92-float observation of MODEL.md §2
void observe_world(const TaskParams& params, const World& world, float* obs);

// XY distance helpers
IR2L_HD inline float dist_xy(float ax, float ay, float bx, float by) {
  const float dx = ax - bx, dy = ay - by;
  return std::sqrt(dx * dx + dy * dy);
}

}  // namespace ir2l::sim
