// One world driven open loop by a list of actions (`ir2l replay`, README.md): the plain twin's
// scalar rules with the controls in double, as MuJoCo's ctrl. Row 0 is the state right after the
// reset (reward and cost 0), then one row per env step.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "sim/observation_layout.h"
#include "sim/task_params.h"

namespace ir2l::sim {

struct Pose {
  float x = 0, y = 0, yaw = 0;
};

struct ReplayRow {
  int step = 0;
  double x, y, yaw, vx, vy, wz;
  float box_x, box_y, box_yaw;
  float reward = 0, cost = 0;
  std::array<float, kObsDim> obs;
};

struct ReplayOptions {
  uint64_t seed = 0;
  std::optional<Pose> robot;  // overrides the sampled robot pose
  std::optional<Pose> box;    // overrides the sampled box pose
};

// Runs the actions; the episode does not auto-reset (steps past num_steps continue the episode).
std::vector<ReplayRow> replay(const TaskParams& params, const std::vector<std::array<double, 2>>& actions,
                              const ReplayOptions& options);

}  // namespace ir2l::sim
