// Safety Gym's pseudo-lidar (MODEL.md §2, obs_lidar_pseudo): 16 angular bins around the robot heading,
// value max(0, L - dist) / L per target, combined by max, with aliasing into the two neighbours.
#pragma once

#include <cmath>

#include "common/hd.h"

namespace ir2l::sim {

inline constexpr float kPi = 3.14159265358979323846f;
inline constexpr float kTwoPi = 6.28318530717958647692f;

// Adds one target at ego-frame offset (ex, ey) to bins[0..num_bins). Plain version, std::atan2.
IR2L_HD inline void lidar_add_target(float* bins, int num_bins, float ex, float ey, float range_m, bool alias) {
  const float dist = std::sqrt(ex * ex + ey * ey);
  float angle = std::atan2(ey, ex);
  if (angle < 0) angle += kTwoPi;
  const float width = kTwoPi / static_cast<float>(num_bins);
  int k = static_cast<int>(angle / width);
  if (k >= num_bins) k = num_bins - 1;  // angle rounded up to exactly 2 pi
  const float s = std::fmax(0.0f, range_m - dist) / range_m;
  bins[k] = std::fmax(bins[k], s);
  if (alias) {
    const float a = (angle - static_cast<float>(k) * width) / width;
    const int up = (k + 1) % num_bins;
    const int down = (k - 1 + num_bins) % num_bins;
    bins[up] = std::fmax(bins[up], a * s);
    bins[down] = std::fmax(bins[down], (1.0f - a) * s);
  }
}

}  // namespace ir2l::sim
