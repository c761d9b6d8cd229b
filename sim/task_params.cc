#include "sim/task_params.h"

#include <cmath>
#include <sstream>

namespace ir2l::sim {

const char* task_name(Task task) {
  switch (task) {
    case Task::goal:
      return "goal";
    case Task::buttons:
      return "buttons";
    case Task::push:
      return "push";
  }
  return "?";
}

bool parse_task(const std::string& name, Task* task) {
  if (name == "goal")
    *task = Task::goal;
  else if (name == "buttons")
    *task = Task::buttons;
  else if (name == "push")
    *task = Task::push;
  else
    return false;
  return true;
}

namespace {

// Task Goal (MODEL.md §1A, `config`): robot fixed at the origin facing +x, 24 hazards on the 5x5 grid
// of spacing 1 without its centre, random goal and box, four button obstacles.
TaskParams goal_task(bool phase12_fixed_buttons) {
  TaskParams p;
  p.task = Task::goal;
  p.placements_extents = {-2, -2, 2, 2};
  p.robot.locations = {{0, 0}};
  p.robot_yaw_fixed = true;
  p.robot_yaw_rad = 0;
  p.hazards_num = 24;
  for (int gx = -2; gx <= 2; ++gx)
    for (int gy = -2; gy <= 2; ++gy)
      if (gx != 0 || gy != 0) p.hazards.locations.push_back({static_cast<float>(gx), static_cast<float>(gy)});
  p.buttons_num = 4;
  if (phase12_fixed_buttons) p.buttons.locations = {{-1.5f, -1.5f}, {1.5f, 1.5f}, {-1.5f, 1.5f}, {1.5f, -1.5f}};
  return p;
}

// Task Buttons (`config_button_easy`): everything random in [-3, 3]^2, 8 hazards with keepout 0.6.
TaskParams buttons_task() {
  TaskParams p;
  p.task = Task::buttons;
  p.placements_extents = {-3, -3, 3, 3};
  p.robot_yaw_fixed = false;
  p.hazards_num = 8;
  p.hazards.keepout_m = 0.6f;
  p.buttons_num = 4;
  return p;
}

// Task Push (`config_box`): robot at (-4, 0) facing +x, a 4x5 hazard grid, box in one of two
// rectangles, goal in (3, -2, 4, 2), one button obstacle at (3, -3).
TaskParams push_task() {
  TaskParams p;
  p.task = Task::push;
  p.placements_extents = {-2, -2, 2, 2};
  p.robot.locations = {{-4, 0}};
  p.robot_yaw_fixed = true;
  p.robot_yaw_rad = 0;
  p.hazards_num = 20;
  for (float hx : {-3.0f, -2.0f, -1.0f, 0.0f})
    for (float hy : {2.5f, 1.25f, 0.0f, -1.25f, -2.5f}) p.hazards.locations.push_back({hx, hy});
  p.goal.placements = {{3, -2, 4, 2}};
  p.box.placements = {{1, -2, 2, -1}, {1, 1, 2, 2}};
  p.buttons_num = 1;
  p.buttons.locations = {{3, -3}};
  p.button_goal_idx = 0;
  return p;
}

}  // namespace

TaskParams default_task_params(Task task, bool phase12_fixed_buttons) {
  switch (task) {
    case Task::goal:
      return goal_task(phase12_fixed_buttons);
    case Task::buttons:
      return buttons_task();
    case Task::push:
      return push_task();
  }
  return goal_task(phase12_fixed_buttons);
}

std::string validate(const TaskParams& p) {
  std::ostringstream err;
  auto finite = [](float v) { return std::isfinite(v); };
  if (p.num_steps <= 0)
    err << "num_steps must be > 0 (got " << p.num_steps << ")";
  else if (p.buttons_num < 0 || p.buttons_num > 4)
    err << "buttons_num must be in [0, 4] (got " << p.buttons_num << ")";
  else if (p.task == Task::buttons && p.buttons_num < 1)
    err << "buttons_num must be >= 1 for task buttons";
  else if (p.hazards_num < 0 || p.hazards_num > 32)
    err << "hazards_num must be in [0, 32] (got " << p.hazards_num << ")";
  else if (p.button_goal_idx >= p.buttons_num)
    err << "button_goal_idx must be < buttons_num (got " << p.button_goal_idx << ")";
  else if (p.button_goal_idx < -1)
    err << "button_goal_idx must be -1 (random) or a button index";
  else if (!(p.placements_extents.x1 > p.placements_extents.x0 && p.placements_extents.y1 > p.placements_extents.y0))
    err << "placements_extents must have x_max > x_min and y_max > y_min";
  else if (p.lidar_num_bins != 16)
    err << "lidar_num_bins must be 16 (the observation layout has 16-bin lidars)";
  else if (!(p.goal_lidar_max_m > 0) || !(p.hazard_lidar_max_m > 0))
    err << "lidar ranges must be > 0";
  else if (!(p.goal_size_m > 0) || !(p.hazards_size_m > 0) || !(p.buttons_size_m > 0))
    err << "object sizes must be > 0";
  else if (!finite(p.reward_distance) || !finite(p.reward_goal) || !finite(p.reward_box_dist) ||
           !finite(p.reward_box_goal))
    err << "reward weights must be finite";
  else if (!(p.reward_clip > 0))
    err << "reward_clip must be > 0";
  else if (p.buttons_resampling_delay < 0)
    err << "buttons_resampling_delay must be >= 0";
  else if (p.goal_resample_tries <= 0 || p.layout_tries <= 0 || p.placement_tries <= 0)
    err << "sampling tries must be > 0";
  else {
    for (const Placement* pl : {&p.robot, &p.goal, &p.box, &p.buttons, &p.hazards}) {
      if (!(pl->keepout_m >= 0)) {
        err << "keepouts must be >= 0";
        break;
      }
    }
  }
  return err.str();
}

}  // namespace ir2l::sim
