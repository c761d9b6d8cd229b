// N worlds of one task stepped together. The caller owns the output buffers; step() allocates
// nothing. Observations are feature-major (obs[f * stride + w]), the layout the first dense layer
// reads as X[D][N].
//
// Auto-reset: a world whose episode ends at this step (step count reaches num_steps, or a goal
// re-spawn fails) is reset in the same call. Its `done` flag is 1, `obs` holds the first observation
// of the new episode and `terminal_obs` (if given) holds the last observation of the old one, for
// bootstrapping. reward and cost belong to the old episode's last transition.
#pragma once

#include <cstdint>

#include "sim/observation_layout.h"
#include "sim/task_params.h"
#include "sim/world_state.h"

namespace ir2l::sim {

enum class StepMode {
  fast,   // SoA blocks, SIMD lanes over worlds (the default)
  plain,  // one world at a time, obviously correct scalar code (the twin)
};

struct StepOutput {
  float* obs = nullptr;           // [kObsDim][stride], required
  float* reward = nullptr;        // [stride] raw env reward r (MODEL.md §1.6), required
  float* cost = nullptr;          // [stride] hazard cost h in {0, 1}, required
  uint8_t* done = nullptr;        // [stride] episode ended at this step, required
  float* terminal_obs = nullptr;  // [kObsDim][stride], optional: written where done
  uint8_t* goal_met = nullptr;    // [stride], optional: goal / button / box-goal event this step
};

struct BatchEnvOptions {
  int num_threads = 0;  // 0: OpenMP default
  StepMode mode = StepMode::fast;
  // world w of this batch is world first_world + w of the seeded population: its layouts and goal
  // re-spawns are those of that world in a batch of more worlds with the same seed (the Python
  // single-world env is world i of a vector env this way)
  int first_world = 0;
};

class BatchEnv {
 public:
  BatchEnv(const TaskParams& params, int num_worlds, uint64_t seed, BatchEnvOptions options = {});

  int num_worlds() const { return state_.num_worlds; }
  int stride() const { return state_.stride; }
  const TaskParams& params() const { return params_; }
  const WorldState& state() const { return state_; }
  uint64_t seed() const { return seed_; }
  StepMode mode() const { return options_.mode; }
  void set_mode(StepMode mode) { options_.mode = mode; }

  // resets every world to episode 0 and writes the first observations
  void reset(float* obs);
  // actions: [2][stride] (u0 thrust, u1 turn), clipped to [-1, 1] inside
  void step(const float* actions, const StepOutput& out);
  // starts episode `episode` of world w alone (the layout of (seed, first_world + w, episode)), as an
  // auto-reset would; call observe() after
  void reset_world(int w, uint32_t episode);

  // scene setup (replay): overrides the sampled layout of one world; call observe() after
  void set_robot_pose(int world, float x, float y, float yaw);
  void set_box_pose(int world, float x, float y, float yaw);
  // writes the current observation of every world (no state change)
  void observe(float* obs) const;

 private:
  void step_plain(const float* actions, const StepOutput& out);
  void step_fast(const float* actions, const StepOutput& out);

  TaskParams params_;
  WorldState state_;
  uint64_t seed_;
  BatchEnvOptions options_;
};

}  // namespace ir2l::sim
