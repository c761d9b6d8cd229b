#include "sim/replay.h"

#include "sim/task_rules.h"

namespace ir2l::sim {
namespace {

ReplayRow row_of(const TaskParams& params, const World& w, int step, float reward, float cost) {
  ReplayRow r;
  r.step = step;
  r.x = w.x;
  r.y = w.y;
  r.yaw = w.yaw;
  r.vx = w.vx;
  r.vy = w.vy;
  r.wz = w.wz;
  r.box_x = w.box.x;
  r.box_y = w.box.y;
  r.box_yaw = w.box.yaw;
  r.reward = reward;
  r.cost = cost;
  observe_world(params, w, r.obs.data());
  return r;
}

}  // namespace

std::vector<ReplayRow> replay(const TaskParams& params, const std::vector<std::array<double, 2>>& actions,
                              const ReplayOptions& options) {
  World w;
  reset_world(params, options.seed, 0, 0, w);
  if (options.robot) {
    w.x = options.robot->x;
    w.y = options.robot->y;
    w.yaw = options.robot->yaw;
  }
  if (options.box) w.box = {options.box->x, options.box->y, options.box->yaw, 0, 0, 0};
  reset_reward_baselines(params, w);
  std::vector<ReplayRow> rows;
  rows.reserve(actions.size() + 1);
  rows.push_back(row_of(params, w, 0, 0, 0));
  for (size_t t = 0; t < actions.size(); ++t) {
    const StepResult r = step_world(params, options.seed, 0, w, actions[t][0], actions[t][1]);
    rows.push_back(row_of(params, w, static_cast<int>(t + 1), r.reward, r.cost));
  }
  return rows;
}

}  // namespace ir2l::sim
