// Hand-built worlds and small helpers shared by the task-rule and lidar tests (task_rules_test.cc,
// task_rules_objects_test.cc, lidar_test.cc).
#pragma once

#include <cmath>
#include <cstdint>

#include "sim/task_params.h"
#include "sim/world.h"

namespace ir2l::sim::test {

constexpr uint64_t kSeed = 12345;

// A world whose every object is far away from the origin (no contact, no lidar return, no cost);
// tests then move the objects they care about.
inline World far_world() {
  World w;
  w.box = {50.0f, 50.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  w.goal = {60.0f, -60.0f};
  for (int b = 0; b < kMaxButtons; ++b) w.buttons[b] = {-70.0f - 3.0f * static_cast<float>(b), 70.0f};
  for (int k = 0; k < kMaxHazards; ++k) w.hazards[k] = {-80.0f - 3.0f * static_cast<float>(k), -80.0f};
  return w;
}

// the hazards of the task's fixed grid (Goal, Push) copied into the world
inline void put_grid_hazards(const TaskParams& p, World& w) {
  for (int k = 0; k < p.hazards_num; ++k) w.hazards[k] = p.hazards.locations[static_cast<size_t>(k)];
}

inline float rx(const World& w) { return static_cast<float>(w.x); }
inline float ry(const World& w) { return static_cast<float>(w.y); }

inline double d3(double ax, double ay, double az, double bx, double by, double bz) {
  return std::sqrt((ax - bx) * (ax - bx) + (ay - by) * (ay - by) + (az - bz) * (az - bz));
}

}  // namespace ir2l::sim::test
