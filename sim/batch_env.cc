#include "sim/batch_env.h"

#include <omp.h>

#include <stdexcept>
#include <string>

#include "sim/task_rules.h"
#include "sim/world.h"

namespace ir2l::sim {

BatchEnv::BatchEnv(const TaskParams& params, int num_worlds, uint64_t seed, BatchEnvOptions options)
    : params_(params), seed_(seed), options_(options) {
  if (num_worlds <= 0)
    throw std::invalid_argument("number of worlds must be > 0 (got " + std::to_string(num_worlds) + ")");
  if (std::string err = validate(params); !err.empty()) throw std::invalid_argument("task parameters: " + err);
  if (options.first_world < 0 || options.first_world > INT32_MAX - num_worlds)
    throw std::invalid_argument("first world index out of range (got " + std::to_string(options.first_world) + ")");
  state_.resize(num_worlds, round_up(num_worlds, kBlock), params.buttons_num, params.hazards_num);
}

void BatchEnv::reset_world(int w, uint32_t episode) {
  if (w < 0 || w >= state_.num_worlds)
    throw std::out_of_range("BatchEnv::reset_world: world " + std::to_string(w) + " out of range");
  World world;
  sim::reset_world(params_, seed_, options_.first_world + w, episode, world);
  store_world(world, state_, w);
}

void BatchEnv::reset(float* obs) {
  const int n = state_.num_worlds;
  const int threads = options_.num_threads > 0 ? options_.num_threads : omp_get_max_threads();
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int w = 0; w < n; ++w) reset_world(w, 0);
  // padding lanes mirror world 0 so that block code sees valid numbers there
  for (int w = n; w < state_.stride; ++w) store_world(load_world(state_, 0), state_, w);
  if (obs) observe(obs);
}

void BatchEnv::observe(float* obs) const {
  const int n = state_.num_worlds;
  const auto stride = static_cast<size_t>(state_.stride);
  const int threads = options_.num_threads > 0 ? options_.num_threads : omp_get_max_threads();
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int w = 0; w < n; ++w) {
    float o[kObsDim];
    observe_world(params_, load_world(state_, w), o);
    for (int f = 0; f < kObsDim; ++f) obs[static_cast<size_t>(f) * stride + static_cast<size_t>(w)] = o[f];
  }
}

void BatchEnv::set_robot_pose(int w, float x, float y, float yaw) {
  World world = load_world(state_, w);
  world.x = x;
  world.y = y;
  world.yaw = yaw;
  world.vx = world.vy = world.wz = 0;
  reset_reward_baselines(params_, world);
  store_world(world, state_, w);
}

void BatchEnv::set_box_pose(int w, float x, float y, float yaw) {
  World world = load_world(state_, w);
  world.box = {x, y, yaw, 0, 0, 0};
  reset_reward_baselines(params_, world);
  store_world(world, state_, w);
}

void BatchEnv::step(const float* actions, const StepOutput& out) {
  if (!actions || !out.obs || !out.reward || !out.cost || !out.done)
    throw std::invalid_argument("BatchEnv::step: actions, obs, reward, cost and done are required");
  if (options_.mode == StepMode::plain)
    step_plain(actions, out);
  else
    step_fast(actions, out);
}

// The plain twin: one world at a time through the scalar rules of task_rules.h.
void BatchEnv::step_plain(const float* actions, const StepOutput& out) {
  const int n = state_.num_worlds;
  const auto stride = static_cast<size_t>(state_.stride);
  const int threads = options_.num_threads > 0 ? options_.num_threads : omp_get_max_threads();
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int w = 0; w < n; ++w) {
    const auto i = static_cast<size_t>(w);
    World world = load_world(state_, w);
    const StepResult r = step_world(params_, seed_, options_.first_world + w, world, actions[i], actions[stride + i]);
    float o[kObsDim];
    observe_world(params_, world, o);
    if (r.done) {
      if (out.terminal_obs)
        for (int f = 0; f < kObsDim; ++f) out.terminal_obs[static_cast<size_t>(f) * stride + i] = o[f];
      sim::reset_world(params_, seed_, options_.first_world + w, world.episode + 1, world);
      observe_world(params_, world, o);
    }
    for (int f = 0; f < kObsDim; ++f) out.obs[static_cast<size_t>(f) * stride + i] = o[f];
    out.reward[i] = r.reward;
    out.cost[i] = r.cost;
    out.done[i] = r.done ? 1 : 0;
    if (out.goal_met) out.goal_met[i] = r.goal_met ? 1 : 0;
    store_world(world, state_, w);
  }
}

}  // namespace ir2l::sim
