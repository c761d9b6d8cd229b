// The plain twin's rules: thin wrappers over task_rules_impl.h (the same bodies the CUDA backend
// runs), instantiated for TaskParams.
#include "sim/task_rules.h"

#include "sim/task_rules_impl.h"

namespace ir2l::sim {

CounterRng layout_rng(uint64_t seed, int world_index, const World& world) {
  return hd::layout_rng(seed, world_index, world);
}

void reset_world(const TaskParams& p, uint64_t seed, int world_index, uint32_t episode, World& w) {
  hd::reset_world(p, seed, world_index, episode, w);
}

void reset_reward_baselines(const TaskParams& p, World& w) { hd::reset_reward_baselines(p, w); }

bool contact_pass_needed(const TaskParams& p, float rx, float ry, const BoxBody& box, const Vec2* buttons) {
  return hd::contact_pass_needed(p, rx, ry, box, buttons);
}

void contact_substep(const TaskParams& p, double& x, double& y, double& yaw, double& vx, double& vy, double& wz,
                     BoxBody& box, const Vec2* buttons, ContactResult* contact) {
  hd::contact_substep(p, x, y, yaw, vx, vy, wz, box, buttons, contact);
}

void step_physics(const TaskParams& p, World& w, double u0, double u1) { hd::step_physics(p, w, u0, u1); }

float dense_reward(const TaskParams& p, World& w) { return hd::dense_reward(p, w); }

float hazard_cost(const TaskParams& p, const World& w) { return hd::hazard_cost(p, w); }

bool goal_met(const TaskParams& p, const World& w) { return hd::goal_met(p, w); }

bool on_goal_met(const TaskParams& p, uint64_t seed, int world_index, World& w) {
  return hd::on_goal_met(p, seed, world_index, w);
}

StepResult step_world(const TaskParams& p, uint64_t seed, int world_index, World& w, double u0, double u1) {
  return hd::step_world(p, seed, world_index, w, u0, u1);
}

void observe_world(const TaskParams& p, const World& w, float* obs) { hd::observe_world(p, w, obs); }

}  // namespace ir2l::sim
