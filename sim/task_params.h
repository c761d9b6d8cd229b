// Task parameters: everything that defines Task Goal, Task Buttons and Task Push (MODEL.md §1, §1A, §2).
// A plain struct filled by `default_task_params(task)` with MODEL.md §1A's values; text presets in
// data/tasks/*.toml override fields by name (task_preset.h). Constant for the life of a batch.
#pragma once

#include <string>
#include <vector>

#include "sim/robot_model.h"

namespace ir2l::sim {

enum class Task { goal, buttons, push };

const char* task_name(Task task);
// parses "goal" | "buttons" | "push"; returns false on anything else
bool parse_task(const std::string& name, Task* task);

struct Vec2 {
  float x = 0, y = 0;
};

// axis-aligned rectangle (x_min, y_min, x_max, y_max), as Safety Gym writes placements
struct Rect {
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

// How one group of objects is placed (MODEL.md §1.3).
struct Placement {
  std::vector<Vec2> locations;   // fixed centres, used for index i < size (unique objects: [0])
  std::vector<Rect> placements;  // candidate rectangles (area-weighted); empty = placements_extents
  float keepout_m = 0;
};

// Quirks of the authors' code (MODEL.md §10), each a named option; defaults reproduce CODE.
struct TaskQuirks {
  // Buttons reward: after reset and after each press, last_dist_goal is the distance to the origin
  // (the original `goal_pos` returns (0,0) for the button task), MODEL.md §1.6
  bool button_origin_baseline = true;
  // Buttons: the next correct button is uniform over all buttons (may repeat); false = one of the
  // others (the paper's wording)
  bool button_may_repeat = true;
  // Buttons: the goal lidar points at the origin (CODE); false = at the correct button
  bool button_goal_lidar_origin = true;
  // Push: distances robot-box and box-goal are 3-D (z 0.1 / 0.2 / 0.16), MODEL.md §1.6
  bool push_distances_3d = true;
};

struct TaskParams {
  Task task = Task::goal;
  int num_steps = 1000;  // episode length in env steps

  Rect placements_extents{-2, -2, 2, 2};
  Placement robot{{}, {}, 0.4f};
  bool robot_yaw_fixed = false;  // true: yaw = robot_yaw_rad; false: U[0, 2pi)
  float robot_yaw_rad = 0;
  Placement goal{{}, {}, 0.305f};
  Placement box{{}, {}, 0.2f};
  Placement buttons{{}, {}, 0.3f};
  Placement hazards{{}, {}, 0.18f};
  int buttons_num = 4;
  int hazards_num = 0;
  int button_goal_idx = -1;  // -1: random correct button; else fixed index

  // sizes (radii / half sizes)
  float goal_size_m = 0.3f;
  float hazards_size_m = 0.2f;
  float buttons_size_m = 0.1f;

  // rewards (MODEL.md §1.6)
  float reward_distance = 1.0f;
  float reward_goal = 1.0f;
  float reward_box_dist = 1.0f;
  float reward_box_goal = 1.0f;
  float reward_clip = 10.0f;
  float push_gate_m = 0.4f;           // robot->box term active while the previous distance > 0.4
  int buttons_resampling_delay = 10;  // buttons lidar blanked this many steps after a goal event
  int goal_resample_tries = 10000;
  int layout_tries = 10000;
  int placement_tries = 100;

  // lidar (MODEL.md §2)
  int lidar_num_bins = 16;
  float goal_lidar_max_m = 7.0f;    // goal, button_goal, buttons and box lidars
  float hazard_lidar_max_m = 1.0f;  // hazards lidar
  bool lidar_alias = true;

  RobotModel robot_model;
  BoxModel box_model;
  TaskQuirks quirks;
};

// MODEL.md §1A's configuration of each task. `phase12_fixed_buttons` selects Task Goal's Phase-1/2
// layout with the buttons fixed at (±1.5, ±1.5) (true) or HEAD's random buttons (false).
TaskParams default_task_params(Task task, bool phase12_fixed_buttons = true);

// Checks ranges and consistency; returns an empty string when valid, else one line naming the field.
std::string validate(const TaskParams& params);

}  // namespace ir2l::sim
