// The scene of a recorded rollout, for drawing an episode (analysis/plot_trajectory.py): per
// transition the box pose, the goal position and the correct button at the time of
// `observations`; per recorded episode its hazards and buttons (fixed within an episode); the
// object sizes as attributes. It mirrors the rows RolloutWriter records (worlds 0..num_worlds-1 in
// step-major order; with max_episodes a world stops after that many episodes), collects them in
// memory and adds them as the group `scene` to the finished rollout file (docs/HDF5.md). The
// rollout's own datasets are not touched.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/task_params.h"
#include "sim/world_state.h"

namespace ir2l::io {

class SceneRecorder {
 public:
  SceneRecorder(const sim::TaskParams& task, int num_worlds, int max_episodes);

  // the state right after the reset (before the first step)
  void begin(const sim::WorldState& state);
  // after each batch step: its done flags [stride] and the state after it
  void record(const std::uint8_t* done, const sim::WorldState& state);
  // adds the group `scene` to a closed rollout file; throws H5Error naming it
  void write(const std::string& path) const;

  std::int64_t rows() const { return static_cast<std::int64_t>(goal_button_.size()); }
  std::int64_t episodes() const { return static_cast<std::int64_t>(episode_id_.size()); }

 private:
  void start_episode(const sim::WorldState& state, int w);
  void capture(const sim::WorldState& state);  // the per-world scene of `state` into prev_

  sim::TaskParams task_;
  int m_, max_episodes_;
  std::vector<int> completed_;
  std::vector<std::uint32_t> episode_local_;
  // the scene at the time of the next row's observation, per world: box x, y, yaw, goal x, y
  std::vector<float> prev_;
  std::vector<std::int32_t> prev_button_;
  // per transition
  std::vector<float> box_pose_, goal_;
  std::vector<std::int32_t> goal_button_;
  // per episode
  std::vector<std::int64_t> episode_id_;
  std::vector<float> hazards_, buttons_;
};

}  // namespace ir2l::io
