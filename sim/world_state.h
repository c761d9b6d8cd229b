// Mutable state of N worlds, structure-of-arrays: one contiguous array per field, padded to
// `stride` (a multiple of the SIMD block), the MuJoCo model/data split with TaskParams as the model.
#pragma once

#include <cstdint>
#include <vector>

#include "common/aligned.h"
#include "common/hd.h"

namespace ir2l::sim {

// lanes per SIMD block; every world array is padded to a multiple of it
inline constexpr int kBlock = 16;
inline constexpr int kMaxButtons = 4;
inline constexpr int kMaxHazards = 32;

struct WorldState {
  int num_worlds = 0;
  int stride = 0;  // padded length of every per-world array
  int num_buttons = 0;
  int num_hazards = 0;

  // robot: body origin pose and generalized velocities in the world frame (MODEL.md §3.2), in double:
  // the chattering yaw servo amplifies float round-off past the MuJoCo test vectors' 1e-5
  AlignedVector<double> x, y, yaw, vx, vy, wz;
  // body-frame acceleration of the origin after the step (accelerometer, MODEL.md §3.2)
  AlignedVector<float> acc_fwd, acc_left;
  // box: centre pose and velocities
  AlignedVector<float> box_x, box_y, box_yaw, box_vx, box_vy, box_wz;
  // goal centre; buttons and hazards block-interleaved (one block's objects contiguous, so the
  // batch step streams them): element (object k, world w) at object_index(k, w, count)
  AlignedVector<float> goal_x, goal_y;
  AlignedVector<float> button_x, button_y;
  AlignedVector<float> hazard_x, hazard_y;
  // reward bookkeeping
  AlignedVector<float> last_dist_goal, last_dist_box, last_box_goal;
  // integers
  AlignedVector<int32_t> goal_button;    // index of the correct button
  AlignedVector<int32_t> buttons_timer;  // steps left with the buttons lidar blanked
  AlignedVector<int32_t> steps;          // env steps in this episode
  AlignedVector<uint32_t> episode;       // episode counter of this world (RNG key)
  AlignedVector<uint32_t> rng_draws;     // layout-stream blocks consumed this episode

  IR2L_HD static size_t object_index(int k, int w, int count) {
    return (static_cast<size_t>(w / kBlock) * static_cast<size_t>(count) + static_cast<size_t>(k)) * kBlock +
           static_cast<size_t>(w % kBlock);
  }
  size_t button_index(int b, int w) const { return object_index(b, w, num_buttons); }
  size_t hazard_index(int k, int w) const { return object_index(k, w, num_hazards); }

  void resize(int worlds, int padded, int buttons, int hazards);
  // FNV-1a over every field's bytes for the first num_worlds worlds (determinism tests)
  uint64_t hash() const;
};

}  // namespace ir2l::sim
