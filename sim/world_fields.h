// The world state's field table: every array of WorldState, written once. WorldState declares its
// arrays from it and walks it for resize and hash (world_state.h/.cc), load_world / store_world copy
// a World in and out by it (world_impl.h), the fast step prefetches by it (batch_step_fast.cc) and
// the CUDA backend declares, allocates and copies its device arrays by it (sim/cuda/). A new field
// is one row here plus its World member (world.h) and the rules that use it.
//
// IR2L_WORLD_FIELDS(X) expands X(T, name, kind, member) once per array, in WorldState's order:
//   T       the element type
//   name    the array in WorldState and DeviceWorldState
//   kind    a FieldKind: step (one per world, read by every step), event (one per world, read only
//           by the rare per-world events: episode start, goal re-spawn), button / hazard (one per
//           object and world, at WorldState::button_index / hazard_index)
//   member  the World member it holds; for objects indexed by k (buttons[k].x)
#pragma once

#include <cstdint>

#include "common/hd.h"

namespace ir2l::sim {

enum class FieldKind { step, event, button, hazard };

// one element per object and world (button, hazard), not one per world
IR2L_HD constexpr bool is_object(FieldKind kind) { return kind == FieldKind::button || kind == FieldKind::hazard; }

}  // namespace ir2l::sim

// clang-format off
#define IR2L_WORLD_FIELDS(X)                                                                            \
  /* robot: body origin pose and generalized velocities in the world frame (MODEL.md §3.2), in       */ \
  /* double: the chattering yaw servo amplifies float round-off past the MuJoCo test vectors' 1e-5   */ \
  X(double, x, step, x)                                                                                 \
  X(double, y, step, y)                                                                                 \
  X(double, yaw, step, yaw)                                                                             \
  X(double, vx, step, vx)                                                                               \
  X(double, vy, step, vy)                                                                               \
  X(double, wz, step, wz)                                                                               \
  /* body-frame acceleration of the origin after the step (accelerometer, MODEL.md §3.2)             */ \
  X(float, acc_fwd, step, acc_fwd)                                                                      \
  X(float, acc_left, step, acc_left)                                                                    \
  /* box: centre pose and velocities                                                                 */ \
  X(float, box_x, step, box.x)                                                                          \
  X(float, box_y, step, box.y)                                                                          \
  X(float, box_yaw, step, box.yaw)                                                                      \
  X(float, box_vx, step, box.vx)                                                                        \
  X(float, box_vy, step, box.vy)                                                                        \
  X(float, box_wz, step, box.wz)                                                                        \
  /* goal centre; buttons and hazards block-interleaved (one block's objects contiguous, so the      */ \
  /* batch step streams them): element (object k, world w) at object_index(k, w, count)              */ \
  X(float, goal_x, step, goal.x)                                                                        \
  X(float, goal_y, step, goal.y)                                                                        \
  X(float, button_x, button, buttons[k].x)                                                              \
  X(float, button_y, button, buttons[k].y)                                                              \
  X(float, hazard_x, hazard, hazards[k].x)                                                              \
  X(float, hazard_y, hazard, hazards[k].y)                                                              \
  /* reward bookkeeping                                                                              */ \
  X(float, last_dist_goal, step, last_dist_goal)                                                        \
  X(float, last_dist_box, step, last_dist_box)                                                          \
  X(float, last_box_goal, step, last_box_goal)                                                          \
  /* integers: index of the correct button, steps left with the buttons lidar blanked, env steps in  */ \
  /* this episode, episode counter of this world (RNG key), layout-stream blocks drawn this episode  */ \
  X(int32_t, goal_button, step, goal_button)                                                            \
  X(int32_t, buttons_timer, step, buttons_timer)                                                        \
  X(int32_t, steps, step, steps)                                                                        \
  X(uint32_t, episode, event, episode)                                                                  \
  X(uint32_t, rng_draws, event, rng_draws)
// clang-format on
